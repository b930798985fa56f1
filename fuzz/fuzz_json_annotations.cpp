// libFuzzer target: SceneFun3D annotations JSON (one visit or a list of visits).
#include "fuzz_common.h"
#include "fungraph/io/scenefun3d_json.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto path = fungraph::fuzz::WriteInput(data, size, "annotations.json");
  return fungraph::fuzz::Expect([&] { fungraph::io::ReadAnnotationsFile(path); });
}
