#pragma once
// Shared by the libFuzzer targets. A fungraph::Error is the documented answer to bad input (a
// clear message and exit code 2..6); any other exception escaping a reader is a bug (the tools
// would print "internal error" and exit 1), so it is left to escape and libFuzzer reports it as
// a crash, like ASan and UBSan findings.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

#include "fungraph/core/error.h"

namespace fungraph::fuzz {

inline std::string_view AsText(const uint8_t* data, size_t size) {
  return {reinterpret_cast<const char*>(data), size};
}

// A folder of this process for readers that take paths (created on first use).
const std::filesystem::path& ScratchDir();
// Writes the bytes to ScratchDir()/name and returns that path.
std::filesystem::path WriteInput(const uint8_t* data, size_t size, const std::string& name);

// Runs `read`, accepting fungraph::Error only.
template <typename Read>
int Expect(Read&& read) {
  try {
    read();
  } catch (const fungraph::Error&) {
  }
  return 0;
}

}  // namespace fungraph::fuzz
