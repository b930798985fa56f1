// libFuzzer target: the PLY reader (point clouds and meshes, ascii and binary).
#include "fuzz_common.h"
#include <sstream>
#include <string>

#include "fungraph/io/ply.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(fungraph::fuzz::AsText(data, size));
  fungraph::fuzz::Expect([&] {
    std::istringstream in(text);
    fungraph::io::ReadPly(in, "fuzz.ply");
  });
  return fungraph::fuzz::Expect([&] {
    std::istringstream in(text);
    fungraph::io::ReadPlyMesh(in, "fuzz.ply");
  });
}
