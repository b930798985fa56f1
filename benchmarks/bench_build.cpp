// fungraph-build after detection on a realistic synthetic sequence: hires frames (1920x1440 by
// default, FUNGRAPH_BENCH_SIZE=WxH to change), noise-free oracle detections precomputed, so the
// timed part is exactly what follows detection (filters, association, lifting, merging, final
// filters, labels, edges). Baseline in the same run: the same lifting with Open3D's DBSCAN and
// voxel grid instead of fungraph's own grid implementations.
//
//   bench_build --benchmark_counters_tabular=true
// Environment: FUNGRAPH_BENCH_FRAMES (default 40), FUNGRAPH_BENCH_SIZE (default 1920x1440),
// FUNGRAPH_BENCH_PRESET (default tiny). BM_LiftFrames_ArithmeticFloor times only the arithmetic
// that lifting's exact points need, a floor under BM_LiftFrames_Fungraph.
#include <benchmark/benchmark.h>
#include <open3d/geometry/PointCloud.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <memory>

#include "fungraph/core/in_order_pipeline.h"
#include "fungraph/detect/oracle.h"
#include "fungraph/graph/build_io.h"
#include "fungraph/graph/builder.h"
#include "fungraph/io/scenefun3d_scene.h"
#include "fungraph/synth/generate.h"

namespace {

using namespace fungraph;
namespace fs = std::filesystem;

struct Data {
  fs::path root;
  std::vector<Frame> frames;
  std::vector<FrameDetections> detections;
  graph::BuilderOptions options;
  graph::BoxSegmenter segmenter = graph::DepthBoxSegmenter({});
  ~Data() {
    std::error_code ec;
    fs::remove_all(root, ec);
  }
};

const Data& GetData() {
  static std::unique_ptr<Data> data = [] {
    auto d = std::make_unique<Data>();
    d->root = fs::temp_directory_path() / ("fungraph_bench_build_" + std::to_string(::getpid()));
    auto o = synth::SynthOptions::ForPreset(
        std::getenv("FUNGRAPH_BENCH_PRESET") ? std::getenv("FUNGRAPH_BENCH_PRESET") : "tiny");
    o.frames =
        std::getenv("FUNGRAPH_BENCH_FRAMES") ? std::atoi(std::getenv("FUNGRAPH_BENCH_FRAMES")) : 40;
    o.size = std::getenv("FUNGRAPH_BENCH_SIZE") ? std::getenv("FUNGRAPH_BENCH_SIZE") : "1920x1440";
    o.lowres = false;
    o.scan_spacing_m = 0.01;
    const fs::path visit = synth::GenerateScene(o, d->root);
    const io::SceneFun3DScene scene(visit);
    const std::string video = scene.video_ids().at(0);
    const auto sequence = scene.OpenVideo(video);
    const detect::OracleDetector oracle(detect::LoadOracleGroundTruth(visit, video), {},
                                        dataset::ProjectionOptions{});
    d->frames.resize(sequence->size());
    d->detections.resize(sequence->size());
    tbb::parallel_for(size_t{0}, sequence->size(), [&](size_t i) {
      d->frames[i] = sequence->Load(i);
      d->detections[i] = oracle.Detect(d->frames[i], i);
    });
    return d;
  }();
  return *data;
}

// Everything after detection, as BuildSceneGraph runs it: frames lifted in parallel, at most 8
// in flight, and merged in frame order meanwhile.
void BM_BuildAfterDetection(benchmark::State& state) {
  const Data& d = GetData();
  size_t nodes = 0;
  for (auto _ : state) {
    graph::SceneGraphBuilder builder(d.options);
    RunInOrderPipeline(
        d.frames.size(), 8,
        [&](size_t i) {
          return graph::ProcessFrame(d.frames[i], d.detections[i], d.options, d.segmenter);
        },
        [&](const graph::FrameSegments& s) { builder.AddFrame(s); });
    const SceneGraph g = builder.Finish("bench");
    nodes = g.nodes().size();
    benchmark::DoNotOptimize(nodes);
  }
  state.counters["frames_per_s"] = benchmark::Counter(
      static_cast<double>(d.frames.size()) * state.iterations(), benchmark::Counter::kIsRate);
  state.counters["nodes"] = static_cast<double>(nodes);
}

// Merging (SceneGraphBuilder::AddFrame) per frame as the graph grows: the median over frames
// 25-35 against frames 290-300 (FUNGRAPH_BENCH_FRAMES=300; shorter runs compare their first and
// last ten frames). Medians leave out the frames that also run a batch merge. Flat in the node
// count when only nodes near the segment are tested (NodeBoxIndex).
void BM_MergePerFrame(benchmark::State& state) {
  const Data& d = GetData();
  std::vector<graph::FrameSegments> segs(d.frames.size());
  tbb::parallel_for(size_t{0}, d.frames.size(), [&](size_t i) {
    segs[i] = graph::ProcessFrame(d.frames[i], d.detections[i], d.options, d.segmenter);
  });
  const size_t n = segs.size();
  const size_t late_end = n, late_begin = n >= 20 ? n - 10 : n / 2;
  const size_t early_begin = n >= 300 ? 25 : 0,
               early_end = n >= 300 ? 35 : std::min<size_t>(10, n / 2);
  std::vector<double> ms(n);
  size_t nodes_early = 0, nodes_late = 0;
  for (auto _ : state) {
    graph::SceneGraphBuilder builder(d.options);
    for (size_t i = 0; i < n; ++i) {
      const auto t0 = std::chrono::steady_clock::now();
      builder.AddFrame(segs[i]);
      ms[i] =
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      if (i + 1 == early_end) nodes_early = builder.num_live_nodes();
    }
    nodes_late = builder.num_live_nodes();
  }
  const auto median = [&](size_t b, size_t e) {
    std::vector<double> v(ms.begin() + static_cast<long>(b), ms.begin() + static_cast<long>(e));
    if (v.empty()) return 0.0;
    std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
    return v[v.size() / 2];
  };
  const double early = median(early_begin, early_end), late = median(late_begin, late_end);
  state.counters["merge_ms_early"] = early;
  state.counters["merge_ms_late"] = late;
  state.counters["late_over_early"] = early > 0 ? late / early : 0.0;
  state.counters["nodes_early"] = static_cast<double>(nodes_early);
  state.counters["nodes_late"] = static_cast<double>(nodes_late);
}

// Lifting of one frame's detections, fungraph's grid DBSCAN + voxel grid.
void BM_LiftFrames_Fungraph(benchmark::State& state) {
  const Data& d = GetData();
  for (auto _ : state)
    for (size_t i = 0; i < d.frames.size(); ++i)
      benchmark::DoNotOptimize(
          graph::ProcessFrame(d.frames[i], d.detections[i], d.options, d.segmenter));
  state.counters["frames_per_s"] = benchmark::Counter(
      static_cast<double>(d.frames.size()) * state.iterations(), benchmark::Counter::kIsRate);
}

// Baseline: the same back-projection, then Open3D's VoxelDownSample + ClusterDBSCAN (largest
// cluster), single frame at a time.
void BM_LiftFrames_Open3dBaseline(benchmark::State& state) {
  const Data& d = GetData();
  const graph::LiftingOptions& lo = d.options.lifting;
  for (auto _ : state) {
    for (size_t i = 0; i < d.frames.size(); ++i) {
      const auto filtered =
          graph::FilterDetections(d.detections[i].detections, d.frames[i].info.intrinsics.width,
                                  d.frames[i].info.intrinsics.height, d.options.filter);
      for (const Detection& det : filtered.kept) {
        // The same mask (box-limited masks differ little for the oracle) and back-projection.
        cv::Mat mask = det.mask.empty() ? d.segmenter(det, d.frames[i].depth_m,
                                                      d.frames[i].info.intrinsics.width,
                                                      d.frames[i].info.intrinsics.height)
                                        : det.mask;
        if (mask.empty()) continue;
        const bool obj = det.kind == DetectionKind::kObject;
        auto pts = DepthToWorldPoints(d.frames[i].depth_m, d.frames[i].info.intrinsics,
                                      d.frames[i].info.world_from_cam, mask,
                                      obj ? lo.object_pixel_stride : lo.element_pixel_stride);
        open3d::geometry::PointCloud cloud(pts);
        std::shared_ptr<open3d::geometry::PointCloud> down;
        const open3d::geometry::PointCloud* c = &cloud;
        if (obj && lo.object_voxel_m > 0) {
          down = cloud.VoxelDownSample(lo.object_voxel_m);
          c = down.get();
        }
        const auto labels = c->ClusterDBSCAN(obj ? lo.object_dbscan_eps_m : lo.element_dbscan_eps_m,
                                             static_cast<size_t>(lo.dbscan_min_points));
        benchmark::DoNotOptimize(labels.data());
      }
    }
  }
  state.counters["frames_per_s"] = benchmark::Counter(
      static_cast<double>(d.frames.size()) * state.iterations(), benchmark::Counter::kIsRate);
}

// A floor under lifting: only the arithmetic that the exact points and voxels need, for the
// same pixels (each kept detection's mask inside its box, at its kind's stride, valid depth):
// back-projection (two divisions), the world transform and, for objects, the voxel
// coordinates (three divisions and floors). No voxel table, no sums, no DBSCAN. Compare
// BM_LiftFrames_Fungraph's time with this one's, same run.
void BM_LiftFrames_ArithmeticFloor(benchmark::State& state) {
  const Data& d = GetData();
  const graph::LiftingOptions& lo = d.options.lifting;
  int64_t checksum = 0, points = 0;
  for (auto _ : state) {
    for (size_t i = 0; i < d.frames.size(); ++i) {
      const Frame& f = d.frames[i];
      const PinholeIntrinsics& k = f.info.intrinsics;
      const auto filtered =
          graph::FilterDetections(d.detections[i].detections, k.width, k.height, d.options.filter);
      for (const Detection& det : filtered.kept) {
        if (det.mask.empty()) continue;
        const bool obj = det.kind == DetectionKind::kObject;
        const int stride = obj ? lo.object_pixel_stride : lo.element_pixel_stride;
        const int c0 = std::max(0, static_cast<int>(std::ceil(det.box_px.x_min)));
        const int r0 = std::max(0, static_cast<int>(std::ceil(det.box_px.y_min)));
        const int c1 = std::min(k.width, static_cast<int>(std::ceil(det.box_px.x_max)));
        const int r1 = std::min(k.height, static_cast<int>(std::ceil(det.box_px.y_max)));
        const Eigen::Vector3d origin_m = f.info.world_from_cam.translation();
        for (int r = r0 - r0 % stride; r < r1; r += stride) {
          if (r < r0) continue;
          const float* depth_row = f.depth_m.ptr<float>(r);
          const uint8_t* mask_row = det.mask.ptr<uint8_t>(r);
          for (int c = c0 - c0 % stride; c < c1; c += stride) {
            if (c < c0 || mask_row[c] == 0) continue;
            const float depth = depth_row[c];
            if (!(depth > 0.f) || !std::isfinite(depth) || depth > lo.max_depth_m) continue;
            const Eigen::Vector3d p = f.info.world_from_cam * BackProject(k, c, r, depth);
            ++points;
            if (!obj) {
              checksum += static_cast<int64_t>(p.x() * 1e3);
              continue;
            }
            const Eigen::Array3d q = ((p - origin_m) / lo.object_voxel_m).array();
            checksum += static_cast<int64_t>(std::floor(q.x())) ^
                        static_cast<int64_t>(std::floor(q.y())) ^
                        static_cast<int64_t>(std::floor(q.z()));
          }
        }
      }
    }
  }
  benchmark::DoNotOptimize(checksum);
  state.counters["points_per_frame"] =
      static_cast<double>(points) / static_cast<double>(d.frames.size() * state.iterations());
  state.counters["frames_per_s"] = benchmark::Counter(
      static_cast<double>(d.frames.size()) * state.iterations(), benchmark::Counter::kIsRate);
}

BENCHMARK(BM_BuildAfterDetection)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(2);
BENCHMARK(BM_MergePerFrame)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);
BENCHMARK(BM_LiftFrames_Fungraph)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(2);
BENCHMARK(BM_LiftFrames_ArithmeticFloor)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(2);
BENCHMARK(BM_LiftFrames_Open3dBaseline)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(2);

}  // namespace

BENCHMARK_MAIN();
