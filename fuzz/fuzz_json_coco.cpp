// libFuzzer target: COCO datasets and COCO detection results.
#include "fuzz_common.h"
#include "fungraph/io/coco.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto path = fungraph::fuzz::WriteInput(data, size, "coco.json");
  fungraph::fuzz::Expect([&] { fungraph::io::ReadCoco(path); });
  return fungraph::fuzz::Expect([&] { fungraph::io::ReadCocoResults(path); });
}
