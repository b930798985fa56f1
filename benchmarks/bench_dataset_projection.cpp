// Projection-and-occlusion stage and whole scene stage of fungraph-dataset on a synthetic scene.
// Run by benchmarks/run_projection_benchmark.sh, which also runs the numpy baseline
// (benchmarks/projection_baseline_numpy.py) on the same data in the same run and prints the ratio.
//
// Environment:
//   FUNGRAPH_BENCH_SCENE      visit folder (<root>/<visit_id>) to use; default: a generated
//                             `tiny` scene (640x480, 20 frames) in a temporary folder
//   FUNGRAPH_BENCH_ANNOTATIONS  replicate the scene's annotations up to this many (default 64,
//                             about a SceneFun3D visit: ~14.8k annotations / 230 visits)
//   FUNGRAPH_BENCH_EXPORT     write the projection inputs for the numpy baseline here and exit

#include <benchmark/benchmark.h>
#include <sys/resource.h>
#include <tbb/parallel_for.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>

#include "fungraph/core/logging.h"
#include "fungraph/dataset/builder.h"
#include "fungraph/dataset/projection.h"
#include "fungraph/io/image.h"
#include "fungraph/io/scenefun3d_scene.h"
#include "fungraph/synth/generate.h"

namespace fs = std::filesystem;
using namespace fungraph;

namespace {

struct BenchData {
  fs::path visit_dir;
  std::vector<Eigen::Vector3d> points;  // gathered annotation points
  SceneAnnotations annotations;
  std::vector<FrameInfo> frames;
  std::vector<cv::Mat> depth;  // preloaded: the stage timed is projection + occlusion only
  size_t num_points = 0;
};

fs::path TempRoot() {
  static const fs::path root = [] {
    fs::path p =
        fs::temp_directory_path() / ("fungraph_bench_dataset_" + std::to_string(::getpid()));
    fs::create_directories(p);
    return p;
  }();
  return root;
}

const BenchData& Data() {
  static const BenchData data = [] {
    BenchData d;
    const char* scene_env = std::getenv("FUNGRAPH_BENCH_SCENE");
    if (scene_env) {
      d.visit_dir = scene_env;
    } else {
      synth::SynthOptions o;
      o.visit_id = "990001";
      o.size = "640x480";
      o.frames = 20;
      o.lowres = false;
      d.visit_dir = synth::GenerateScene(o, TempRoot() / "scenes", true);
    }
    const io::SceneFun3DScene scene(d.visit_dir);
    const PointCloud scan = scene.ReadLaserScan();
    SceneAnnotations annots = scene.ReadAnnotations(scan.size());
    const char* n_env = std::getenv("FUNGRAPH_BENCH_ANNOTATIONS");
    const size_t wanted = n_env ? std::stoul(n_env) : 64;
    const size_t base = annots.annotations.size();
    for (size_t i = 0; base > 0 && annots.annotations.size() < wanted; ++i) {
      Annotation copy = annots.annotations[i % base];
      copy.annot_id += "-copy" + std::to_string(i);
      annots.annotations.push_back(std::move(copy));
    }
    dataset::DatasetOptions options;
    options.classes = dataset::AllClassNames();
    dataset::SceneStats stats;
    std::vector<dataset::Problem> problems;
    auto ctx =
        dataset::MakeSceneContext(scene.visit_id(), scan.positions, annots,
                                  scene.annotations_path().string(), options, &stats, &problems);
    d.points = std::move(ctx.points_world);
    d.annotations = std::move(ctx.annotations);
    for (const auto& a : d.annotations.annotations) d.num_points += a.indices.size();
    for (const auto& video : scene.video_ids()) {
      const auto seq = scene.OpenVideo(video);
      for (size_t i = 0; i < seq->size(); ++i) {
        d.frames.push_back(seq->info(i));
        d.depth.push_back(io::ReadDepthPng(seq->info(i).depth_path));
      }
    }
    std::fprintf(stderr,
                 "bench scene %s: %zu frames %dx%d, %zu annotations, %zu annotation points\n",
                 d.visit_dir.string().c_str(), d.frames.size(), d.frames.at(0).intrinsics.width,
                 d.frames.at(0).intrinsics.height, d.annotations.annotations.size(), d.num_points);
    return d;
  }();
  return data;
}

// Raw little-endian arrays + JSON for the numpy baseline (no extra Python packages needed).
void Export(const fs::path& dir) {
  const BenchData& d = Data();
  fs::create_directories(dir);
  {
    std::ofstream out(dir / "points.f64", std::ios::binary);
    for (const auto& p : d.points) out.write(reinterpret_cast<const char*>(p.data()), 24);
  }
  {
    std::ofstream out(dir / "indices.u32", std::ios::binary);
    for (const auto& a : d.annotations.annotations)
      out.write(reinterpret_cast<const char*>(a.indices.data()),
                static_cast<std::streamsize>(4 * a.indices.size()));
  }
  nlohmann::json j;
  j["annotation_sizes"] = nlohmann::json::array();
  for (const auto& a : d.annotations.annotations) j["annotation_sizes"].push_back(a.indices.size());
  const dataset::ProjectionOptions p;
  j["depth_tolerance_m"] = p.depth_tolerance_m;
  // theta_area resolved for the benchmark's frame size (all frames share it).
  j["min_box_area_px2"] =
      dataset::MinBoxAreaPx2(p, d.frames.at(0).intrinsics.width, d.frames.at(0).intrinsics.height);
  j["min_visible_fraction"] = p.min_visible_fraction;
  j["frames"] = nlohmann::json::array();
  for (size_t i = 0; i < d.frames.size(); ++i) {
    const auto& f = d.frames[i];
    const Eigen::Matrix4d cam_from_world = f.world_from_cam.inverse().matrix();
    std::vector<double> m(cam_from_world.data(), cam_from_world.data() + 16);  // column-major
    const std::string name = "depth_" + std::to_string(i) + ".f32";
    std::ofstream out(dir / name, std::ios::binary);
    out.write(reinterpret_cast<const char*>(d.depth[i].ptr<float>(0)),
              static_cast<std::streamsize>(4 * d.depth[i].total()));
    j["frames"].push_back({{"width", f.intrinsics.width},
                           {"height", f.intrinsics.height},
                           {"fx", f.intrinsics.fx},
                           {"fy", f.intrinsics.fy},
                           {"cx", f.intrinsics.cx},
                           {"cy", f.intrinsics.cy},
                           {"cam_from_world_colmajor", m},
                           {"depth", name},
                           {"depth_png", f.depth_path}});
  }
  std::ofstream(dir / "bench.json") << j.dump(1);
  // Our own per-frame kept counts, so the script can check the baseline computes the same thing.
  nlohmann::json kept = nlohmann::json::array();
  for (size_t i = 0; i < d.frames.size(); ++i) {
    size_t n = 0;
    for (const auto& pa :
         dataset::ProjectAnnotations(d.points, d.annotations, d.frames[i], d.depth[i], p))
      n += pa.kept;
    kept.push_back(n);
  }
  std::ofstream(dir / "kept_cpp.json") << kept.dump();
}

void BM_ProjectionStage1Thread(benchmark::State& state) {
  const BenchData& d = Data();
  const dataset::ProjectionOptions p;
  size_t kept = 0;
  for (auto _ : state) {
    for (size_t i = 0; i < d.frames.size(); ++i)
      for (const auto& pa :
           dataset::ProjectAnnotations(d.points, d.annotations, d.frames[i], d.depth[i], p))
        kept += pa.kept;
  }
  benchmark::DoNotOptimize(kept);
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * d.frames.size()));
  state.counters["annotation_points"] = static_cast<double>(d.num_points);
}
BENCHMARK(BM_ProjectionStage1Thread)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_ProjectionStageAllThreads(benchmark::State& state) {
  const BenchData& d = Data();
  const dataset::ProjectionOptions p;
  std::vector<size_t> kept(d.frames.size());
  for (auto _ : state) {
    tbb::parallel_for(size_t(0), d.frames.size(), [&](size_t i) {
      size_t n = 0;
      for (const auto& pa :
           dataset::ProjectAnnotations(d.points, d.annotations, d.frames[i], d.depth[i], p))
        n += pa.kept;
      kept[i] = n;
    });
  }
  benchmark::DoNotOptimize(kept.data());
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * d.frames.size()));
}
BENCHMARK(BM_ProjectionStageAllThreads)->Unit(benchmark::kMillisecond)->UseRealTime();

// The scene stage end to end: scan + annotations read, depth PNGs decoded, projection, RGB
// verification, scene JSON written; then the merge (symlinks, COCO, YOLO, stats, previews).
void BM_WholeJob(benchmark::State& state) {
  const BenchData& d = Data();
  dataset::SceneStageOptions stage;
  stage.scenes_root = d.visit_dir.parent_path();
  stage.visit_ids = {d.visit_dir.filename().string()};
  dataset::DatasetOptions options;
  options.num_previews = 0;
  const dataset::ProjectionOptions p;
  int run = 0;
  // Process CPU time (all threads): on a shared, loaded machine wall time overstates the cost.
  auto cpu_s = [] {
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    return u.ru_utime.tv_sec + u.ru_stime.tv_sec + 1e-6 * (u.ru_utime.tv_usec + u.ru_stime.tv_usec);
  };
  double cpu_total = 0;
  for (auto _ : state) {
    const double cpu0 = cpu_s();
    stage.out_dir = TempRoot() / ("job" + std::to_string(run++));
    dataset::RunSceneStage(stage, p, options);
    dataset::MergeDataset(stage.out_dir, options);
    cpu_total += cpu_s() - cpu0;
    state.PauseTiming();
    fs::remove_all(stage.out_dir);
    state.ResumeTiming();
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * d.frames.size()));
  state.counters["cpu_ms_per_frame"] =
      1000.0 * cpu_total / static_cast<double>(state.iterations() * d.frames.size());
}
BENCHMARK(BM_WholeJob)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);

}  // namespace

int main(int argc, char** argv) {
  SetLogLevel(LogLevel::kWarn);
  if (const char* dir = std::getenv("FUNGRAPH_BENCH_EXPORT")) {
    Export(dir);
    return 0;
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  Data();
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  fs::remove_all(TempRoot());
  return 0;
}
