// The builder's point-set stages against their Open3D equivalents, in the same run, one thread:
// voxel downsampling, DBSCAN, radius and statistical outlier removal on clouds shaped like lifted
// segments (depth pixels back-projected row by row from a slanted, bumpy surface ~90 m from the
// origin, as a laser scan's frame puts them).
//
//   build/bin/bench_point_ops --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
//
// Clouds:
//   object:  a 1.4 x 1.0 m patch at ~2.3 mm spacing (the stride-2 pixels of a hires cabinet), ~266
//   000
//            points; voxelised at 1 cm, then DBSCAN at 5 cm, min 10 (the lifting of an object);
//   element: a 12 x 8 cm patch at 0.6 mm spacing (every pixel of a close-up handle), ~27 000
//            points, plus 2 % stray points; DBSCAN at 2 cm, min 10, radius outliers (1 cm, 5) and
//            statistical outliers (k 20, ratio 2, the builder's defaults).
// Before timing, the program checks that both sides agree where they must: the same number of
// DBSCAN clusters and noise points, the same points kept by both outlier filters (exit 1
// otherwise).
// Voxel counts differ a little by design: Open3D's voxels start at the cloud's minimum corner,
// fungraph's at its first point.

#include <benchmark/benchmark.h>
#include <open3d/geometry/PointCloud.h>
#include <tbb/global_control.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <tuple>
#include <vector>

#include "fungraph/core/random.h"
#include "fungraph/graph/point_ops.h"

namespace {

using fungraph::graph::Points;

constexpr double kVoxelM = 0.01;
constexpr double kObjectEpsM = 0.05, kElementEpsM = 0.02;
constexpr size_t kMinPoints = 10;
constexpr double kOutlierRadiusM = 0.01;
constexpr size_t kOutlierNeighbours = 5;
constexpr size_t kStatisticalNeighbours = 20;
constexpr double kStatisticalStdRatio = 2.0;

// Row-major samples of a slanted surface with small bumps, `step_m` apart.
Points Patch(double width_m, double height_m, double step_m, double stray_fraction, uint64_t seed) {
  fungraph::Rng rng(seed);
  Points out;
  const int cols = static_cast<int>(width_m / step_m), rows = static_cast<int>(height_m / step_m);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      const double x = c * step_m, z = r * step_m;
      Eigen::Vector3d p(90 + x, 0.3 * z + 0.004 * std::sin(20 * x) + rng.Uniform(-0.001, 0.001),
                        1 + z);
      if (rng.Uniform(0, 1) < stray_fraction)
        p +=
            Eigen::Vector3d(rng.Uniform(-0.2, 0.2), rng.Uniform(-0.2, 0.2), rng.Uniform(-0.2, 0.2));
      out.push_back(p);
    }
  return out;
}

const Points& ObjectCloud() {
  static const Points p = Patch(1.4, 1.0, 0.0023, 0.0, 1);
  return p;
}
const Points& ObjectVoxels() {
  static const Points p = fungraph::graph::VoxelDownsample(ObjectCloud(), kVoxelM);
  return p;
}
const Points& ElementCloud() {
  static const Points p = Patch(0.12, 0.08, 0.0006, 0.02, 2);
  return p;
}

tbb::global_control OneThread() {
  return tbb::global_control(tbb::global_control::max_allowed_parallelism, 1);
}

void BM_VoxelDownsample(benchmark::State& state) {
  const auto one = OneThread();
  for (auto _ : state)
    benchmark::DoNotOptimize(fungraph::graph::VoxelDownsample(ObjectCloud(), kVoxelM));
}

void BM_VoxelDownsample_Open3d(benchmark::State& state) {
  const open3d::geometry::PointCloud cloud(ObjectCloud());
  for (auto _ : state) benchmark::DoNotOptimize(cloud.VoxelDownSample(kVoxelM));
}

void BM_DbscanObject(benchmark::State& state) {
  const auto one = OneThread();
  for (auto _ : state)
    benchmark::DoNotOptimize(
        fungraph::graph::DbscanLabels(ObjectVoxels(), kObjectEpsM, kMinPoints));
}

void BM_DbscanObject_Open3d(benchmark::State& state) {
  const open3d::geometry::PointCloud cloud(ObjectVoxels());
  for (auto _ : state) benchmark::DoNotOptimize(cloud.ClusterDBSCAN(kObjectEpsM, kMinPoints));
}

void BM_DbscanElement(benchmark::State& state) {
  const auto one = OneThread();
  for (auto _ : state)
    benchmark::DoNotOptimize(
        fungraph::graph::DbscanLabels(ElementCloud(), kElementEpsM, kMinPoints));
}

void BM_DbscanElement_Open3d(benchmark::State& state) {
  const open3d::geometry::PointCloud cloud(ElementCloud());
  for (auto _ : state) benchmark::DoNotOptimize(cloud.ClusterDBSCAN(kElementEpsM, kMinPoints));
}

void BM_RadiusOutliers(benchmark::State& state) {
  const auto one = OneThread();
  for (auto _ : state)
    benchmark::DoNotOptimize(
        fungraph::graph::RemoveRadiusOutliers(ElementCloud(), kOutlierRadiusM, kOutlierNeighbours));
}

// Open3D counts the point itself among its neighbours: nb_points = fungraph's + 1.
void BM_RadiusOutliers_Open3d(benchmark::State& state) {
  const open3d::geometry::PointCloud cloud(ElementCloud());
  for (auto _ : state)
    benchmark::DoNotOptimize(
        cloud.RemoveRadiusOutliers(static_cast<size_t>(kOutlierNeighbours + 1), kOutlierRadiusM));
}

void BM_StatisticalOutliers(benchmark::State& state) {
  const auto one = OneThread();
  for (auto _ : state)
    benchmark::DoNotOptimize(fungraph::graph::RemoveStatisticalOutliers(
        ElementCloud(), kStatisticalNeighbours, kStatisticalStdRatio));
}

void BM_StatisticalOutliers_Open3d(benchmark::State& state) {
  const open3d::geometry::PointCloud cloud(ElementCloud());
  for (auto _ : state)
    benchmark::DoNotOptimize(
        cloud.RemoveStatisticalOutliers(kStatisticalNeighbours, kStatisticalStdRatio));
}

BENCHMARK(BM_VoxelDownsample)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_VoxelDownsample_Open3d)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_DbscanObject)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_DbscanObject_Open3d)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_DbscanElement)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_DbscanElement_Open3d)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RadiusOutliers)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RadiusOutliers_Open3d)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_StatisticalOutliers)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_StatisticalOutliers_Open3d)->Unit(benchmark::kMillisecond);

// Clusters and noise points of a labelling (-1 = noise).
std::pair<int, size_t> ClustersAndNoise(const std::vector<int>& labels) {
  int clusters = 0;
  size_t noise = 0;
  for (int l : labels) {
    clusters = std::max(clusters, l + 1);
    noise += l < 0;
  }
  return {clusters, noise};
}

// Both sides must agree before their times mean anything.
bool Agree() {
  bool ok = true;
  const auto check_dbscan = [&](const char* name, const Points& pts, double eps) {
    const auto ours = ClustersAndNoise(fungraph::graph::DbscanLabels(pts, eps, kMinPoints));
    const auto theirs =
        ClustersAndNoise(open3d::geometry::PointCloud(pts).ClusterDBSCAN(eps, kMinPoints));
    std::printf("  %s DBSCAN (%zu points): %d clusters, %zu noise; Open3D %d, %zu\n", name,
                pts.size(), ours.first, ours.second, theirs.first, theirs.second);
    ok = ok && ours == theirs;
  };
  check_dbscan("object", ObjectVoxels(), kObjectEpsM);
  check_dbscan("element", ElementCloud(), kElementEpsM);
  const auto check_filter = [&](const char* name, const Points& kept,
                                const std::vector<size_t>& o3d_kept) {
    std::vector<size_t> o3d_sorted(o3d_kept.begin(), o3d_kept.end());
    std::sort(o3d_sorted.begin(), o3d_sorted.end());
    Points theirs;
    for (size_t i : o3d_sorted) theirs.push_back(ElementCloud()[i]);
    std::printf("  %s outliers: %zu of %zu kept; Open3D %zu\n", name, kept.size(),
                ElementCloud().size(), theirs.size());
    ok = ok && kept == theirs;
  };
  const open3d::geometry::PointCloud element(ElementCloud());
  check_filter(
      "radius",
      fungraph::graph::RemoveRadiusOutliers(ElementCloud(), kOutlierRadiusM, kOutlierNeighbours),
      std::get<1>(element.RemoveRadiusOutliers(kOutlierNeighbours + 1, kOutlierRadiusM)));
  check_filter(
      "statistical",
      fungraph::graph::RemoveStatisticalOutliers(ElementCloud(), kStatisticalNeighbours,
                                                 kStatisticalStdRatio),
      std::get<1>(element.RemoveStatisticalOutliers(kStatisticalNeighbours, kStatisticalStdRatio)));
  const size_t o3d_voxels =
      open3d::geometry::PointCloud(ObjectCloud()).VoxelDownSample(kVoxelM)->points_.size();
  std::printf("  voxels (%zu points): %zu; Open3D %zu (other grid origin)\n", ObjectCloud().size(),
              ObjectVoxels().size(), o3d_voxels);
  return ok;
}

}  // namespace

int main(int argc, char** argv) {
  // Open3D runs its loops with OpenMP, which reads its thread count at load time: one thread, as
  // fungraph's side, by starting again with OMP_NUM_THREADS=1 unless the caller chose.
  if (!std::getenv("OMP_NUM_THREADS")) {
    setenv("OMP_NUM_THREADS", "1", 1);
    execv("/proc/self/exe", argv);
  }
  benchmark::Initialize(&argc, argv);
  if (!Agree()) {
    std::fprintf(stderr, "bench_point_ops: fungraph and Open3D disagree; times not comparable\n");
    return 1;
  }
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
