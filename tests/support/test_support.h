#pragma once
// Helpers shared by all test executables: a fresh temporary folder per test and the location of
// the real third-party files in ../shared (tests skip with a message when they are absent).

#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <utility>

#include "fungraph/core/error.h"

namespace fungraph::testing {

// A new empty folder under the system temp dir, removed when the object dies.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

// ../shared/data/<name> (or $FUNGRAPH_SHARED_DIR/data/<name>); empty path if absent.
std::filesystem::path SharedDataDir(const std::string& name);
std::filesystem::path SharedModelDir(const std::string& name);
std::filesystem::path SourceDir();  // repository root
std::filesystem::path BinaryDir();  // build folder (bin/ holds the apps)

void WriteText(const std::filesystem::path& path, const std::string& text);

// The fungraph::Error that `f` throws; when it throws none, a test failure and a stand-in Error.
template <class F>
Error CatchError(F&& f) {
  try {
    std::forward<F>(f)();
  } catch (const Error& e) {
    return e;
  }
  ADD_FAILURE() << "expected a fungraph::Error";
  return Error(ErrorKind::kBadInput, "", "none");
}
std::string ReadText(const std::filesystem::path& path);

}  // namespace fungraph::testing

// Skips the current test when a ../shared folder is missing, saying which and why.
#define FUNGRAPH_REQUIRE_SHARED(path_expr, what)                                       \
  do {                                                                                 \
    if ((path_expr).empty())                                                           \
      GTEST_SKIP() << "skipped: " << what                                              \
                   << " not found (needs ../shared/ beside the repository, as in CI)"; \
  } while (0)
