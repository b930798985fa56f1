// libFuzzer target: SceneFun3D descriptions JSON and the task queries read from it.
#include "fuzz_common.h"
#include "fungraph/io/scenefun3d_json.h"
#include "fungraph/query/grounding_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto path = fungraph::fuzz::WriteInput(data, size, "descriptions.json");
  fungraph::fuzz::Expect([&] { fungraph::io::ReadDescriptionsFile(path); });
  return fungraph::fuzz::Expect([&] { fungraph::query::ReadTaskQueries(path, "900001"); });
}
