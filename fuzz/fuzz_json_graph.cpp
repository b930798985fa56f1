// libFuzzer target: fungraph graph JSON (networkx node-link).
#include "fuzz_common.h"
#include "fungraph/io/graph_json.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto path = fungraph::fuzz::WriteInput(data, size, "graph.json");
  return fungraph::fuzz::Expect([&] { fungraph::io::ReadSceneGraph(path); });
}
