#include "fuzz_common.h"

#include <unistd.h>

#include <fstream>

#include "fungraph/core/logging.h"

namespace fungraph::fuzz {

const std::filesystem::path& ScratchDir() {
  static const std::filesystem::path dir = [] {
    const char* tmp = std::getenv("TMPDIR");
    std::filesystem::path d = std::filesystem::path(tmp && *tmp ? tmp : "/tmp") /
                              ("fungraph-fuzz-" + std::to_string(getpid()));
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir;
}

std::filesystem::path WriteInput(const uint8_t* data, size_t size, const std::string& name) {
  const auto path = ScratchDir() / name;
  std::ofstream(path, std::ios::binary | std::ios::trunc)
      .write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  return path;
}

}  // namespace fungraph::fuzz

// Readers warn through the logger; silence it so the fuzzer's own output stays readable and fast.
extern "C" int LLVMFuzzerInitialize(int*, char***) {
  fungraph::SetLogLevel(fungraph::LogLevel::kQuiet);
  return 0;
}
