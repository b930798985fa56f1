// libFuzzer target: ARKit .pincam intrinsics.
#include "fuzz_common.h"
#include <sstream>
#include <string>

#include "fungraph/io/camera_files.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::istringstream in{std::string(fungraph::fuzz::AsText(data, size))};
  return fungraph::fuzz::Expect([&] { fungraph::io::ReadPincam(in, "fuzz.pincam"); });
}
