#pragma once
// Helpers for the io tests: run a reader and check the error kind and that the message names
// the file and the offending value.

#include <gtest/gtest.h>

#include <functional>
#include <initializer_list>
#include <string>

#include "fungraph/core/error.h"

namespace fungraph::testing {

// Expects `f` to throw fungraph::Error of `kind` whose message contains every string in `parts`.
inline void ExpectError(const std::function<void()>& f, ErrorKind kind,
                        std::initializer_list<std::string> parts) {
  try {
    f();
    ADD_FAILURE() << "expected a fungraph::Error";
  } catch (const Error& e) {
    EXPECT_EQ(static_cast<int>(e.kind()), static_cast<int>(kind)) << e.what();
    const std::string message = e.what();
    for (const auto& part : parts)
      EXPECT_NE(message.find(part), std::string::npos)
          << "message '" << message << "' does not mention '" << part << "'";
  }
}

}  // namespace fungraph::testing
