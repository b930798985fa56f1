// PLY reading speed: fungraph::io::ReadPly against open3d::io::ReadPointCloud on the same file in
// the same run. The files are written once: 5 M points (FUNGRAPH_BENCH_PLY_POINTS overrides),
// binary little endian, float xyz + uchar rgb as real Faro scans, and a double-xyz variant (what
// fungraph's writer produces). After the runs a table gives points/s and the speed ratio.
//
//   build-io/bin/bench_ply [--benchmark_filter=...]

#include <benchmark/benchmark.h>
#include <open3d/geometry/PointCloud.h>
#include <open3d/io/PointCloudIO.h>
#include <tbb/global_control.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>

#include "fungraph/core/random.h"
#include "fungraph/io/ply.h"

namespace {
namespace fs = std::filesystem;

size_t PointCount() {
  if (const char* env = std::getenv("FUNGRAPH_BENCH_PLY_POINTS"))
    return std::strtoull(env, nullptr, 10);
  return 5'000'000;
}

fs::path BenchDir() {
  static const fs::path dir =
      fs::temp_directory_path() / ("fungraph_bench_ply_" + std::to_string(getpid()));
  return dir;
}

fungraph::PointCloud SyntheticScan(size_t n) {
  fungraph::PointCloud cloud;
  cloud.positions.resize(n);
  cloud.colors_rgb.resize(n);
  fungraph::Rng rng(1);
  for (size_t i = 0; i < n; ++i) {
    // A room ~90 m from the origin, like the Faro frame of a real scene.
    cloud.positions[i] = {rng.Uniform(-5, 5), rng.Uniform(-5, 5), rng.Uniform(89.2, 94.4)};
    const uint64_t c = rng.NextU64();
    cloud.colors_rgb[i] = {static_cast<uint8_t>(c), static_cast<uint8_t>(c >> 8),
                           static_cast<uint8_t>(c >> 16)};
  }
  return cloud;
}

// Float xyz + uchar rgb, the layout of the Faro scans (fungraph's writer always writes double).
void WriteFloatPly(const fs::path& path, const fungraph::PointCloud& cloud) {
  std::ofstream out(path, std::ios::binary);
  out << "ply\nformat binary_little_endian 1.0\nelement vertex " << cloud.size()
      << "\nproperty float x\nproperty float y\nproperty float z\nproperty uchar red\n"
         "property uchar green\nproperty uchar blue\nend_header\n";
  std::vector<char> row(15);
  for (size_t i = 0; i < cloud.size(); ++i) {
    const float xyz[3] = {static_cast<float>(cloud.positions[i].x()),
                          static_cast<float>(cloud.positions[i].y()),
                          static_cast<float>(cloud.positions[i].z())};
    std::memcpy(row.data(), xyz, 12);
    std::memcpy(row.data() + 12, cloud.colors_rgb[i].data(), 3);
    out.write(row.data(), 15);
  }
}

const fs::path& FilePath(bool double_xyz) {
  static const fs::path float_path = BenchDir() / "scan_float.ply";
  static const fs::path double_path = BenchDir() / "scan_double.ply";
  static bool written = false;
  if (!written) {
    fs::create_directories(BenchDir());
    const auto cloud = SyntheticScan(PointCount());
    WriteFloatPly(float_path, cloud);
    fungraph::io::WritePly(double_path, cloud);
    written = true;
  }
  return double_xyz ? double_path : float_path;
}

void BM_FungraphReadPly(benchmark::State& state) {
  const fs::path& path = FilePath(state.range(0) != 0);
  std::unique_ptr<tbb::global_control> limit;
  if (state.range(1) == 1)
    limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, 1);
  size_t points = 0;
  for (auto _ : state) {
    const auto cloud = fungraph::io::ReadPly(path);
    points = cloud.size();
    benchmark::DoNotOptimize(cloud.positions.data());
  }
  if (points != PointCount()) state.SkipWithError("wrong point count");
  state.counters["points_per_s"] = benchmark::Counter(
      static_cast<double>(points), benchmark::Counter::kIsIterationInvariantRate);
}

void BM_Open3dReadPointCloud(benchmark::State& state) {
  const fs::path& path = FilePath(state.range(0) != 0);
  size_t points = 0;
  for (auto _ : state) {
    open3d::geometry::PointCloud cloud;
    if (!open3d::io::ReadPointCloud(path.string(), cloud))
      state.SkipWithError("Open3D failed to read");
    points = cloud.points_.size();
    benchmark::DoNotOptimize(cloud.points_.data());
  }
  if (points != PointCount()) state.SkipWithError("wrong point count");
  state.counters["points_per_s"] = benchmark::Counter(
      static_cast<double>(points), benchmark::Counter::kIsIterationInvariantRate);
}

// Args: {double_xyz, threads (0 = all)}.
BENCHMARK(BM_FungraphReadPly)
    ->ArgNames({"double_xyz", "one_thread"})
    ->Args({0, 0})
    ->Args({0, 1})
    ->Args({1, 0})
    ->Args({1, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_Open3dReadPointCloud)
    ->ArgNames({"double_xyz"})
    ->Arg(0)
    ->Arg(1)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// Console output plus a summary of the ratios at the end.
class RatioReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const auto& run : runs)
      if (!run.error_occurred && run.run_type == Run::RT_Iteration)
        seconds_[run.benchmark_name()] = run.GetAdjustedRealTime() / 1e3;  // ms -> s
    ConsoleReporter::ReportRuns(runs);
  }
  void Summary() const {
    const double n = static_cast<double>(PointCount());
    std::printf("\nPLY read of %.0f points (binary little endian), same files, same run:\n", n);
    for (const char* variant : {"0", "1"}) {
      const std::string o3d =
          std::string("BM_Open3dReadPointCloud/double_xyz:") + variant + "/real_time";
      const auto o = seconds_.find(o3d);
      if (o == seconds_.end()) continue;
      std::printf("  %s xyz: Open3D %.3f s (%.1f M points/s)\n",
                  variant[0] == '1' ? "double" : "float", o->second, n / o->second / 1e6);
      for (const char* one : {"0", "1"}) {
        const std::string ours = std::string("BM_FungraphReadPly/double_xyz:") + variant +
                                 "/one_thread:" + one + "/real_time";
        const auto f = seconds_.find(ours);
        if (f == seconds_.end()) continue;
        std::printf("    fungraph %-11s %.3f s (%.1f M points/s): %.1fx faster than Open3D\n",
                    one[0] == '1' ? "(1 thread):" : "(TBB):", f->second, n / f->second / 1e6,
                    o->second / f->second);
      }
    }
  }

 private:
  std::map<std::string, double> seconds_;
};

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  RatioReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  reporter.Summary();
  std::error_code ec;
  fs::remove_all(BenchDir(), ec);
  benchmark::Shutdown();
  return 0;
}
