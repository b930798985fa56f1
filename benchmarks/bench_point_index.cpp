// Can one point index serve both users? fungraph has two uniform grids: graph::PointGrid (hash map
// of cells, queries within one cell of radius; the builder's merge tests, DBSCAN, outlier filters)
// and eval::ScanIndex (sorted cell keys over a copy of the positions; k nearest scan vertices
// within 5 mm, paper Sec. IV). Each job is timed with its own index and with the other one doing
// the same work, in the same run; the summary prints the ratios against the 5 % bar of issue 14.
//
//   build/bin/bench_point_index [--benchmark_repetitions=5]
//
// Jobs (synthetic points on the walls, floor and furniture planes of a room ~90 m from the
// origin, like a Faro scan's frame):
//   eval:  a scan of FUNGRAPH_BENCH_SCAN_POINTS points (default 1 M, ~5 mm spacing), 50 000
//          predicted points within 3 mm of it, 8 nearest within 5 mm (ties by index).
//   graph: Overlap of one 20 000-point node against another at 2 cm: build the grid of the
//          other node, then one any-neighbour test per point (what merge tests do per pair).
// Single-threaded (a tbb::global_control of 1), so the figures compare the indexes, not TBB, and
// the ratios use CPU time, which a machine shared with other jobs disturbs less than wall time.

#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <vector>

#include "fungraph/core/random.h"
#include "fungraph/eval/scan_association.h"
#include "fungraph/graph/point_ops.h"
#include "point_grid_reference.h"

namespace {

using fungraph::eval::ScanIndex;
using fungraph::graph::PointGrid;
using Points = std::vector<Eigen::Vector3d>;

constexpr double kScanRadiusM = 0.005;
constexpr int kScanNeighbours = 8;
constexpr double kOverlapRadiusM = 0.02;

size_t ScanPointCount() {
  if (const char* env = std::getenv("FUNGRAPH_BENCH_SCAN_POINTS"))
    return std::strtoull(env, nullptr, 10);
  return 1'000'000;
}

// Points on axis-aligned rectangles: a 5 x 4 x 2.6 m room's floor and walls plus a table top.
Points SurfacePoints(size_t n, uint64_t seed, const Eigen::Vector3d& lo,
                     const Eigen::Vector3d& hi) {
  fungraph::Rng rng(seed);
  Points out(n);
  for (size_t i = 0; i < n; ++i) {
    Eigen::Vector3d p(rng.Uniform(lo.x(), hi.x()), rng.Uniform(lo.y(), hi.y()),
                      rng.Uniform(lo.z(), hi.z()));
    switch (rng.Index(4)) {
      case 0:
        p.z() = lo.z();
        break;  // floor
      case 1:
        p.x() = rng.Index(2) ? lo.x() : hi.x();
        break;  // x walls
      case 2:
        p.y() = rng.Index(2) ? lo.y() : hi.y();
        break;  // y walls
      default:
        p.z() = lo.z() + 0.75 * (hi.z() - lo.z());
        break;  // a table top
    }
    out[i] = p;
  }
  return out;
}

const Points& Scan() {
  static const Points scan = SurfacePoints(ScanPointCount(), 1, {88, -2, 0.1}, {93, 2, 2.7});
  return scan;
}

// Predicted points: scan points moved by up to 3 mm per axis.
const Points& Queries() {
  static const Points queries = [] {
    fungraph::Rng rng(2);
    Points out(50'000);
    for (auto& q : out)
      q = Scan()[rng.Index(Scan().size())] + Eigen::Vector3d(rng.Uniform(-0.003, 0.003),
                                                             rng.Uniform(-0.003, 0.003),
                                                             rng.Uniform(-0.003, 0.003));
    return out;
  }();
  return queries;
}

// Two overlapping element-sized nodes (a 40 x 40 x 30 cm patch each, 20 000 points).
const Points& NodeU() {
  static const Points u = SurfacePoints(20'000, 3, {90, 0, 1}, {90.4, 0.4, 1.3});
  return u;
}
const Points& NodeV() {
  static const Points v = SurfacePoints(20'000, 4, {90.1, 0.05, 1}, {90.5, 0.45, 1.3});
  return v;
}

// A lifted segment: a 40 x 30 cm patch sampled like depth pixels (2.5 mm), row by row, as the
// builder's segments and nodes hold their points; `shift_m` moves it along x.
Points ImageOrderPatch(double shift_m, uint64_t seed) {
  fungraph::Rng rng(seed);
  Points out;
  for (int row = 0; row < 120; ++row)
    for (int col = 0; col < 160; ++col)
      out.emplace_back(90 + shift_m + 0.0025 * col, 0.3 + rng.Uniform(-0.002, 0.002),
                       1 + 0.0025 * row);
  return out;
}
const Points& SegmentU() {
  static const Points u = ImageOrderPatch(0, 5);
  return u;
}
const Points& SegmentV() {
  static const Points v = ImageOrderPatch(0.05, 6);
  return v;
}
constexpr double kDbscanEpsM = 0.01;
constexpr size_t kDbscanMinPoints = 10;

// ScanIndex::Nearest's contract on PointGrid: the k nearest within the radius, ties by index.
void NearestWithPointGrid(const PointGrid& grid, const Points& points, const Eigen::Vector3d& q,
                          int k, double radius_m, std::vector<uint32_t>& candidates,
                          std::vector<std::pair<double, uint32_t>>& found,
                          std::vector<uint32_t>& out) {
  grid.NeighborsUnordered(q, radius_m, candidates);
  found.clear();
  for (uint32_t i : candidates) found.emplace_back((points[i] - q).squaredNorm(), i);
  const size_t keep = std::min(found.size(), static_cast<size_t>(k));
  std::partial_sort(found.begin(), found.begin() + keep, found.end());
  out.clear();
  for (size_t i = 0; i < keep; ++i) out.push_back(found[i].second);
}

tbb::global_control OneThread() {
  return tbb::global_control(tbb::global_control::max_allowed_parallelism, 1);
}

// --- eval's job ---------------------------------------------------------------------------------

void BM_EvalBuild_ScanIndex(benchmark::State& state) {
  const auto one = OneThread();
  for (auto _ : state) {
    const ScanIndex index(Scan(), kScanRadiusM);
    benchmark::DoNotOptimize(index.size());
  }
}

void BM_EvalBuild_PointGrid(benchmark::State& state) {
  const auto one = OneThread();
  for (auto _ : state) {
    const PointGrid grid(Scan(), kScanRadiusM);
    benchmark::DoNotOptimize(grid.empty());
  }
}

void BM_EvalQuery_ScanIndex(benchmark::State& state) {
  const auto one = OneThread();
  const ScanIndex index(Scan(), kScanRadiusM);
  std::vector<uint32_t> nn;
  for (auto _ : state) {
    size_t total = 0;
    for (const auto& q : Queries()) {
      index.Nearest(q, kScanNeighbours, kScanRadiusM, nn);
      total += nn.size();
    }
    benchmark::DoNotOptimize(total);
  }
}

void BM_EvalQuery_PointGrid(benchmark::State& state) {
  const auto one = OneThread();
  const PointGrid grid(Scan(), kScanRadiusM);
  std::vector<uint32_t> candidates, nn;
  std::vector<std::pair<double, uint32_t>> found;
  for (auto _ : state) {
    size_t total = 0;
    for (const auto& q : Queries()) {
      NearestWithPointGrid(grid, Scan(), q, kScanNeighbours, kScanRadiusM, candidates, found, nn);
      total += nn.size();
    }
    benchmark::DoNotOptimize(total);
  }
}

// --- graph's job --------------------------------------------------------------------------------

void BM_GraphOverlap_PointGrid(benchmark::State& state) {
  const auto one = OneThread();
  for (auto _ : state) {
    const PointGrid grid(NodeV(), kOverlapRadiusM);
    size_t hits = 0;
    for (const auto& p : NodeU()) hits += grid.HasNeighbor(p, kOverlapRadiusM);
    benchmark::DoNotOptimize(hits);
  }
}

void BM_GraphOverlap_ScanIndex(benchmark::State& state) {
  const auto one = OneThread();
  std::vector<uint32_t> nn;
  for (auto _ : state) {
    const ScanIndex index(NodeV(), kOverlapRadiusM);
    size_t hits = 0;
    for (const auto& p : NodeU()) {
      index.Nearest(p, 1, kOverlapRadiusM, nn);
      hits += !nn.empty();
    }
    benchmark::DoNotOptimize(hits);
  }
}

// --- graph's grid, now against before (point_grid_reference.h) -----------------------------------
// Overlap of one image-order segment with another (merge tests), and the DBSCAN core test (every
// point counts its neighbours up to min_points).

void BM_GridOverlap(benchmark::State& state) {
  const auto one = OneThread();
  for (auto _ : state) {
    const PointGrid grid(SegmentV(), kOverlapRadiusM);
    benchmark::DoNotOptimize(fungraph::graph::Overlap(SegmentU(), grid, kOverlapRadiusM));
  }
}

void BM_GridOverlap_Previous(benchmark::State& state) {
  const auto one = OneThread();
  for (auto _ : state) {
    const fungraph::graph::reference::PointGrid grid(SegmentV(), kOverlapRadiusM);
    size_t hits = 0;
    for (const auto& p : SegmentU()) hits += grid.HasNeighbor(p, kOverlapRadiusM);
    benchmark::DoNotOptimize(hits);
  }
}

void BM_GridDbscanCore(benchmark::State& state) {
  const auto one = OneThread();
  for (auto _ : state) {
    const PointGrid grid(SegmentU(), kDbscanEpsM);
    PointGrid::Searcher near(grid);
    size_t core = 0;
    for (const auto& p : SegmentU())
      core += near.CountNeighbors(p, kDbscanEpsM, kDbscanMinPoints) >= kDbscanMinPoints;
    benchmark::DoNotOptimize(core);
  }
}

void BM_GridDbscanCore_Previous(benchmark::State& state) {
  const auto one = OneThread();
  for (auto _ : state) {
    const fungraph::graph::reference::PointGrid grid(SegmentU(), kDbscanEpsM);
    size_t core = 0;
    for (const auto& p : SegmentU())
      core += grid.CountNeighbors(p, kDbscanEpsM, kDbscanMinPoints) >= kDbscanMinPoints;
    benchmark::DoNotOptimize(core);
  }
}

BENCHMARK(BM_GridOverlap)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_GridOverlap_Previous)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_GridDbscanCore)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_GridDbscanCore_Previous)->Unit(benchmark::kMillisecond)->UseRealTime();

BENCHMARK(BM_EvalBuild_ScanIndex)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_EvalBuild_PointGrid)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_EvalQuery_ScanIndex)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_EvalQuery_PointGrid)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_GraphOverlap_PointGrid)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_GraphOverlap_ScanIndex)->Unit(benchmark::kMillisecond)->UseRealTime();

// How many queries the two indexes answer differently (the candidate must also give the same
// results: ScanIndex measures distances from its minimum corner, PointGrid from the points).
void PrintAgreement() {
  const ScanIndex index(Scan(), kScanRadiusM);
  const PointGrid grid(Scan(), kScanRadiusM);
  std::vector<uint32_t> a, b, candidates;
  std::vector<std::pair<double, uint32_t>> found;
  size_t differ = 0;
  for (const auto& q : Queries()) {
    index.Nearest(q, kScanNeighbours, kScanRadiusM, a);
    NearestWithPointGrid(grid, Scan(), q, kScanNeighbours, kScanRadiusM, candidates, found, b);
    differ += a != b;
  }
  const ScanIndex node_index(NodeV(), kOverlapRadiusM);
  const PointGrid node_grid(NodeV(), kOverlapRadiusM);
  size_t overlap_differ = 0;
  for (const auto& p : NodeU()) {
    node_index.Nearest(p, 1, kOverlapRadiusM, a);
    overlap_differ += a.empty() == node_grid.HasNeighbor(p, kOverlapRadiusM);
  }
  std::printf("  results that differ: eval %zu of %zu queries, graph %zu of %zu points\n", differ,
              Queries().size(), overlap_differ, NodeU().size());
  // The grid against its previous implementation: every answer must be the same.
  const PointGrid grid_now(SegmentV(), kOverlapRadiusM), core_now(SegmentU(), kDbscanEpsM);
  const fungraph::graph::reference::PointGrid grid_before(SegmentV(), kOverlapRadiusM),
      core_before(SegmentU(), kDbscanEpsM);
  PointGrid::Searcher near(grid_now), near_core(core_now);
  size_t grid_differ = 0;
  for (const auto& p : SegmentU())
    grid_differ +=
        near.HasNeighbor(p, kOverlapRadiusM) != grid_before.HasNeighbor(p, kOverlapRadiusM) ||
        near_core.CountNeighbors(p, kDbscanEpsM, kDbscanMinPoints) !=
            core_before.CountNeighbors(p, kDbscanEpsM, kDbscanMinPoints);
  std::printf("  grid answers that differ from before: %zu of %zu points\n", grid_differ,
              SegmentU().size());
  if (grid_differ) std::exit(1);
}

// Console output plus the ratios (other index / own index; <= 1.05 passes the 5 % bar).
class RatioReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    // With --benchmark_repetitions the median (reported after the repetitions) wins.
    for (const auto& run : runs) {
      if (run.error_occurred) continue;
      if (run.run_type == Run::RT_Iteration || run.aggregate_name == "median")
        seconds_[run.run_name.function_name] = run.GetAdjustedCPUTime() / 1e3;  // ms -> s
    }
    ConsoleReporter::ReportRuns(runs);
  }
  void Summary() const {
    std::printf("\nPoint index, one thread, CPU time, same run (%zu scan points):\n",
                ScanPointCount());
    Ratio("eval build (scan)", "BM_EvalBuild_ScanIndex", "BM_EvalBuild_PointGrid");
    Ratio("eval 8-NN queries", "BM_EvalQuery_ScanIndex", "BM_EvalQuery_PointGrid");
    Ratio("graph overlap", "BM_GraphOverlap_PointGrid", "BM_GraphOverlap_ScanIndex");
    std::printf("PointGrid now against before (before / now; > 1 is faster):\n");
    Speedup("segment overlap", "BM_GridOverlap", "BM_GridOverlap_Previous");
    Speedup("DBSCAN core test", "BM_GridDbscanCore", "BM_GridDbscanCore_Previous");
    PrintAgreement();
  }

 private:
  void Ratio(const char* job, const std::string& own, const std::string& other) const {
    const auto o = seconds_.find(own), c = seconds_.find(other);
    if (o == seconds_.end() || c == seconds_.end()) return;
    std::printf("  %-18s own %-26s %9.3f ms, other %-26s %9.3f ms: ratio %.3f (%s)\n", job,
                own.c_str(), o->second * 1e3, other.c_str(), c->second * 1e3, c->second / o->second,
                c->second / o->second <= 1.05 ? "within 5 %" : "slower");
  }
  void Speedup(const char* job, const std::string& now, const std::string& before) const {
    const auto n = seconds_.find(now), b = seconds_.find(before);
    if (n == seconds_.end() || b == seconds_.end()) return;
    std::printf("  %-18s now %9.3f ms, before %9.3f ms: %.2fx\n", job, n->second * 1e3,
                b->second * 1e3, b->second / n->second);
  }
  std::map<std::string, double> seconds_;
};

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  RatioReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  reporter.Summary();
  benchmark::Shutdown();
  return 0;
}
