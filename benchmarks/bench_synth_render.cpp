// Rendering speed of the synthetic-scene rasteriser: one 1920x1440 frame of the kitchen preset
// (depth + instance + shaded colour), against a depth-only render of the same frame as baseline,
// and the lowres 256x192 frame. Run: build/bin/bench_synth_render
#include <benchmark/benchmark.h>

#include "fungraph/synth/camera_path.h"
#include "fungraph/synth/presets.h"
#include "fungraph/synth/render.h"

namespace {

using namespace fungraph;

struct Fixture {
  synth::SceneModel model = synth::BuildPreset("kitchen", 7);
  synth::RenderScene scene = synth::RenderScene::FromModel(model);
  synth::CameraPath path{model, 7, 0, 30.0};
};

Fixture& Get() {
  static Fixture f;
  return f;
}

void Render(benchmark::State& state, int width, int height, bool color) {
  Fixture& f = Get();
  PinholeIntrinsics k;
  k.width = width;
  k.height = height;
  k.fx = k.fy = 0.76 * width;
  k.cx = 0.5 * (width - 1);
  k.cy = 0.5 * (height - 1);
  synth::RenderBuffers buffers;
  synth::RenderOutput out;
  synth::RenderRequest req;
  req.color = color;
  req.instance = color;
  int frame = 0;
  for (auto _ : state) {
    const Eigen::Isometry3d room_from_cam = f.path.RoomFromCam(0.1 * (frame++ % 300));
    synth::RenderFrame(f.scene, k, room_from_cam.inverse(), req, buffers, out);
    benchmark::DoNotOptimize(out.depth_m.data);
  }
  state.counters["triangles"] = static_cast<double>(f.model.triangles.size());
}

void BM_RenderHiresFull(benchmark::State& s) { Render(s, 1920, 1440, true); }
void BM_RenderHiresDepthOnly(benchmark::State& s) { Render(s, 1920, 1440, false); }
void BM_RenderLowres(benchmark::State& s) { Render(s, 256, 192, true); }
BENCHMARK(BM_RenderHiresFull)
    ->Unit(benchmark::kMillisecond)
    ->MeasureProcessCPUTime()
    ->UseRealTime();
BENCHMARK(BM_RenderHiresDepthOnly)
    ->Unit(benchmark::kMillisecond)
    ->MeasureProcessCPUTime()
    ->UseRealTime();
BENCHMARK(BM_RenderLowres)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
