// libFuzzer target: RLE masks: the canonical decoder and the numpy-compatible (official) one.
#include "fuzz_common.h"
#include <string>

#include "fungraph/io/rle.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  // The first byte picks the vertex count, so short and long scans are both exercised.
  if (size == 0) return 0;
  const size_t vertex_count = size_t{data[0]} * 37;
  const auto text = fungraph::fuzz::AsText(data + 1, size - 1);
  fungraph::fuzz::Expect([&] { fungraph::io::DecodeRle(text, vertex_count, "fuzz.txt"); });
  fungraph::fuzz::Expect([&] { fungraph::io::DecodeRleIndices(text, vertex_count, "fuzz.txt"); });
  return fungraph::fuzz::Expect([&] {
    fungraph::io::RleLeniencies notes;
    fungraph::io::DecodeRleIndicesNumpy(text, vertex_count, "fuzz.txt", &notes);
  });
}
