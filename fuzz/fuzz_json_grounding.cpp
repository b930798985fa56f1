// libFuzzer target: grounding (answers) JSON written by fungraph-query.
#include "fuzz_common.h"
#include "fungraph/query/grounding_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto path = fungraph::fuzz::WriteInput(data, size, "grounding.json");
  return fungraph::fuzz::Expect([&] { fungraph::query::ReadGroundingFile(path); });
}
