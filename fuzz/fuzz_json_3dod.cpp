// libFuzzer target: ARKitScenes 3dod annotation JSON (object boxes).
#include "fuzz_common.h"
#include "fungraph/io/scenefun3d_json.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto path = fungraph::fuzz::WriteInput(data, size, "3dod_annotation.json");
  return fungraph::fuzz::Expect([&] { fungraph::io::Read3dodAnnotation(path); });
}
