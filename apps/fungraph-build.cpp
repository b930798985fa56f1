// fungraph-build: functionality-aware 3D scene graphs from posed RGB-D sequences
// (docs/cli/build.md).
#include <iostream>

#include "app_common.h"
#include "fungraph/core/logging.h"
#include "fungraph/detect/box_segmenter.h"
#include "fungraph/graph/build_io.h"
#include "fungraph/graph/builder.h"

using namespace fungraph;

int main(int argc, char** argv) {
  CLI::App app{
      "Build FunGraph scene graphs (objects, functional elements, affordances) from posed RGB-D "
      "frames"};
  app::CommonFlags common;
  app::AddCommonFlags(app, common);
  graph::BuildInputSpec input;
  detect::SourceSpec detector;
  std::string out_dir;
  graph::BuildSettings settings;
  bool overwrite = false;
  size_t render = 0;
  app.add_option("--scene", input.scene_dir, "SceneFun3D-layout visit folder ROOT/VISIT");
  app.add_option("--video", input.video_id, "video id inside the visit (default: the first)");
  app.add_option("--stream", input.stream, "hires or lowres frames")->capture_default_str();
  app.add_option("--rgbd-folder", input.rgbd_folder, "posed RGB-D folder (7-Scenes or TUM layout)");
  app.add_option("--scene-id", input.scene_id,
                 "output folder name (default: visit id or folder name)");
  app.add_option("--detector", detector.detector, "oracle, file or dnn")->capture_default_str();
  app.add_option("--detections", detector.detections_path, "detections file (--detector file)");
  app.add_option("--model", detector.model_path, "X.cfg or X.onnx (--detector dnn)");
  app.add_option("--weights", detector.weights_path, "X.weights for a Darknet model");
  app.add_option("--classes", detector.classes_path, "class names, one per line (--detector dnn)");
  app.add_option("--out", out_dir, "output folder; the graph goes to OUT/<scene_id>/")->required();
  app.add_option("--frame-stride", settings.frame_stride, "use every n-th frame")
      ->capture_default_str();
  app.add_option("--max-frames", settings.max_frames, "stop after this many frames (0 = all)")
      ->capture_default_str();
  app.add_option(
         "--render", render,
         "also draw the graph's boxes on N evenly spaced frames into OUT/<scene_id>/render/")
      ->capture_default_str();
  app.add_flag("--overwrite", overwrite,
               "rebuild even when OUT/<scene_id> holds a finished build with the same config");
  return app::Run(app, argc, argv, [&] {
    Config config = app::LoadConfig(common);
    const auto threads = app::LimitThreads(common.threads);
    const graph::BuilderOptions options = graph::BuilderOptions::FromConfig(config);
    const auto segmenter_options = config.Get(detect::BoxSegmenterOptions::Table());
    graph::BuildInput in = graph::OpenBuildInput(input);
    const auto source = detect::MakeDetectionSource(detector, in.context, config);
    config.CheckOverridesConsumed();
    nlohmann::json inputs = in.description;
    inputs["detector"] = source->name();
    inputs["frame_stride"] = settings.frame_stride;
    inputs["max_frames"] = settings.max_frames;
    const std::filesystem::path scene_out = std::filesystem::path(out_dir) / in.scene_id;
    if (!overwrite && graph::IsBuildComplete(scene_out, config.Used(), inputs)) {
      LogInfo("already built with the same config: ", scene_out.string(),
              " (use --overwrite to rebuild)");
      return;
    }
    graph::ForgetPreviousBuild(scene_out);
    settings.scene_id = in.scene_id;
    settings.segmenter = graph::DepthBoxSegmenter(segmenter_options);
    LogInfo("building ", in.scene_id, " from ", in.sequence->name(), " (", in.sequence->size(),
            " frames) with ", source->name());
    const graph::BuildResult result =
        graph::BuildSceneGraph(*in.sequence, *source, options, settings);
    graph::WriteBuildOutputs(scene_out, result, [&] {
      app::WriteConfigUsed(scene_out / graph::kConfigUsedName, config, argc, argv, inputs);
    });
    for (const auto& path : graph::WriteRenders(scene_out, result.graph, *in.sequence, render))
      LogInfo("rendered ", path.string());
    const auto& c = result.report.counts;
    LogInfo("wrote ", scene_out.string(), ": ", c.objects_final, " objects, ", c.elements_final,
            " elements (", c.orphan_elements_final, " orphans), ", result.report.frames_used,
            " frames in ", result.report.wall_seconds, " s");
  });
}
