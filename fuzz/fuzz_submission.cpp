// libFuzzer target: submission prediction lists (`<unit>.txt`: mask path, class id, confidence)
// read as the official scripts do and strictly, for Task 1 and Task 2. The input is the list; the
// masks it may name (predicted_masks/a.txt, b.txt) exist, so the reader gets past the paths.
#include <fstream>

#include "fuzz_common.h"
#include "fungraph/eval/submission_io.h"

namespace {

const std::filesystem::path& SubmissionDir() {
  static const std::filesystem::path dir = [] {
    const auto d = fungraph::fuzz::ScratchDir() / "submission";
    std::filesystem::create_directories(d / "predicted_masks");
    std::ofstream(d / "predicted_masks" / "a.txt") << "1 5 20 3\n";
    std::ofstream(d / "predicted_masks" / "b.txt") << "0 0\n";
    return d;
  }();
  return dir;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace fungraph::eval;
  const auto& dir = SubmissionDir();
  std::ofstream(dir / "unit.txt", std::ios::binary | std::ios::trunc)
      .write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  for (const GtEncoding encoding : {GtEncoding::kTask1, GtEncoding::kTask2})
    for (const bool strict : {false, true})
      fungraph::fuzz::Expect([&] {
        ReadPredictionFile(dir, "unit", encoding, /*vertex_count=*/100, ReadOptions{strict});
      });
  return 0;
}
