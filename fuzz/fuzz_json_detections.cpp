// libFuzzer target: detections files (JSON lines: a header, then one frame per line, RLE masks).
#include "fuzz_common.h"
#include <sstream>
#include <string>

#include "fungraph/detect/detections_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::istringstream in{std::string(fungraph::fuzz::AsText(data, size))};
  return fungraph::fuzz::Expect([&] { fungraph::detect::ParseDetections(in, "fuzz.jsonl"); });
}
