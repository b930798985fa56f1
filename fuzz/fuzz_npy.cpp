// libFuzzer target: numpy .npy masks and integer vectors.
#include "fuzz_common.h"
#include <sstream>
#include <string>

#include "fungraph/io/npy.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(fungraph::fuzz::AsText(data, size));
  fungraph::fuzz::Expect([&] {
    std::istringstream in(text);
    fungraph::io::ReadNpyMask(in, "fuzz.npy");
  });
  return fungraph::fuzz::Expect([&] {
    std::istringstream in(text);
    fungraph::io::ReadNpyIntVector(in, "fuzz.npy");
  });
}
