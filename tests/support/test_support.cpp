#include "support/test_support.h"

#include <atomic>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <unistd.h>

namespace fungraph::testing {
namespace {

std::filesystem::path SharedRoot() {
  if (const char* env = std::getenv("FUNGRAPH_SHARED_DIR")) return env;
  return FUNGRAPH_SHARED_DIR;
}

std::filesystem::path IfExists(const std::filesystem::path& p) {
  return std::filesystem::exists(p) ? p : std::filesystem::path();
}

}  // namespace

TempDir::TempDir() {
  static std::atomic<int> counter{0};
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string name = info ? std::string(info->test_suite_name()) + "." + info->name() : "test";
  for (char& c : name)
    if (c == '/') c = '_';
  path_ = std::filesystem::temp_directory_path() /
          ("fungraph-" + std::to_string(getpid()) + "-" + std::to_string(counter++) + "-" + name);
  std::filesystem::remove_all(path_);
  std::filesystem::create_directories(path_);
}

TempDir::~TempDir() {
  std::error_code ec;
  if (!std::getenv("FUNGRAPH_KEEP_TEST_DIRS")) std::filesystem::remove_all(path_, ec);
}

std::filesystem::path SharedDataDir(const std::string& name) {
  return IfExists(SharedRoot() / "data" / name);
}
std::filesystem::path SharedModelDir(const std::string& name) {
  return IfExists(SharedRoot() / "models" / name);
}
std::filesystem::path SourceDir() { return FUNGRAPH_SOURCE_DIR; }
std::filesystem::path BinaryDir() { return FUNGRAPH_BINARY_DIR; }

void WriteText(const std::filesystem::path& path, const std::string& text) {
  std::filesystem::create_directories(path.parent_path());
  std::ofstream out(path, std::ios::binary);
  out << text;
}

std::string ReadText(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace fungraph::testing
