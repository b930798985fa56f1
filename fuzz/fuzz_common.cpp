#include "fuzz_common.h"

#include <unistd.h>

#include <cstdio>
#include <fstream>

#include "fungraph/core/logging.h"

namespace fungraph::fuzz {

const std::filesystem::path& ScratchDir() {
  static const std::filesystem::path dir = [] {
    const char* tmp = std::getenv("TMPDIR");
    // The pid at a fixed width: the path's length reaches error messages, and a repeatable pass
    // (--runs/--seed) must see the same bytes on every run.
    char pid[16];
    std::snprintf(pid, sizeof pid, "%010d", static_cast<int>(getpid()));
    std::filesystem::path d =
        std::filesystem::path(tmp && *tmp ? tmp : "/tmp") / ("fungraph-fuzz-" + std::string(pid));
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
