// Decoding a detection's COCO RLE mask while reading a detections file (fungraph-build
// --detector file): the current path (io::CocoRleRuns, CocoRleArea, PaintCocoRle: work in
// proportion to the foreground) against the previous one (fungraph 0a397dd: DecodeCocoRle
// visited every pixel, then the reader counted them and converted them to 0/255, three passes
// over the whole image), in the same run. Masks of a 1920 x 1440 frame: an element (60 x 40 px)
// and an object (700 x 900 px).
//
//   build/bin/bench_mask_decode
//
// Before timing, both paths decode both masks and the program exits 1 if any pixel differs.

#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "fungraph/io/coco.h"

namespace {

constexpr int kWidth = 1920, kHeight = 1440;

std::string MaskRle(int x0, int y0, int w, int h) {
  std::vector<uint8_t> mask(static_cast<size_t>(kWidth) * kHeight, 0);
  for (int y = y0; y < y0 + h; ++y)
    for (int x = x0; x < x0 + w; ++x) mask[static_cast<size_t>(y) * kWidth + x] = 1;
  return fungraph::io::EncodeCocoRle(mask, kWidth, kHeight);
}

const std::string& Rle(int which) {
  static const std::string element = MaskRle(900, 700, 60, 40);
  static const std::string object = MaskRle(400, 300, 700, 900);
  return which == 0 ? element : object;
}

cv::Mat DecodeNow(const std::string& counts) {
  const auto runs = fungraph::io::CocoRleRuns(counts, kWidth, kHeight, "bench");
  if (fungraph::io::CocoRleArea(runs) == 0) std::abort();
  cv::Mat mask = cv::Mat::zeros(kHeight, kWidth, CV_8UC1);
  fungraph::io::PaintCocoRle(runs, kWidth, kHeight, 255, mask.data);
  return mask;
}

// The previous reader: decode every pixel (column-major walk), count, convert.
cv::Mat DecodePrevious(const std::string& counts_text) {
  std::vector<int64_t> counts = fungraph::io::CocoRleRuns(counts_text, kWidth, kHeight, "bench");
  const int64_t total = static_cast<int64_t>(kWidth) * kHeight;
  std::vector<uint8_t> pixels(static_cast<size_t>(total), 0);
  int64_t pos = 0;
  uint8_t value = 0;
  for (int64_t c : counts) {
    for (int64_t i = 0; i < c; ++i, ++pos) {
      if (!value) continue;
      const int64_t x = pos / kHeight, y = pos % kHeight;
      pixels[static_cast<size_t>(y * kWidth + x)] = 1;
    }
    value ^= 1;
  }
  size_t count = 0;
  for (uint8_t p : pixels) count += p != 0;
  if (count == 0) std::abort();
  cv::Mat mask(kHeight, kWidth, CV_8UC1);
  for (size_t i = 0; i < pixels.size(); ++i) mask.data[i] = pixels[i] ? 255 : 0;
  return mask;
}

void BM_MaskDecode(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(DecodeNow(Rle(static_cast<int>(state.range(0)))));
}
void BM_MaskDecode_Previous(benchmark::State& state) {
  for (auto _ : state)
    benchmark::DoNotOptimize(DecodePrevious(Rle(static_cast<int>(state.range(0)))));
}
BENCHMARK(BM_MaskDecode)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_MaskDecode_Previous)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  for (int which = 0; which < 2; ++which)
    if (cv::countNonZero(DecodeNow(Rle(which)) != DecodePrevious(Rle(which))) != 0) {
      std::fprintf(stderr, "mask %d: the two decoders differ\n", which);
      return 1;
    }
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
