#include "fungraph/graph/build_io.h"

#include "fungraph/core/error.h"
#include "fungraph/graph/render.h"
#include "fungraph/io/files.h"
#include "fungraph/io/graph_json.h"
#include "fungraph/io/image.h"
#include "fungraph/io/rgbd_folder.h"
#include "fungraph/io/scenefun3d_scene.h"

namespace fungraph::graph {

namespace fs = std::filesystem;

BuildInput OpenBuildInput(const BuildInputSpec& spec) {
  if (spec.scene_dir.empty() == spec.rgbd_folder.empty())
    throw Error(ErrorKind::kUsage, {},
                "give exactly one of --scene ROOT/VISIT and --rgbd-folder DIR");
  BuildInput in;
  if (!spec.scene_dir.empty()) {
    if (spec.stream != "hires" && spec.stream != "lowres")
      throw Error(ErrorKind::kUsage, {}, "--stream must be hires or lowres", spec.stream);
    const io::SceneFun3DScene scene(spec.scene_dir);
    std::string video = spec.video_id;
    const auto videos = scene.video_ids();
    if (video.empty()) {
      if (videos.empty())
        ThrowMissingInput(spec.scene_dir, "the visit has no 8-digit video folder");
      video = videos.front();
    } else if (std::find(videos.begin(), videos.end(), video) == videos.end()) {
      std::string list;
      for (const auto& v : videos) list += (list.empty() ? "" : ", ") + v;
      ThrowMissingInput(spec.scene_dir / video,
                        "no such video in the visit; available: " + (list.empty() ? "none" : list));
    }
    in.sequence = scene.OpenVideo(
        video, spec.stream == "hires" ? io::FrameStream::kHires : io::FrameStream::kLowres);
    in.scene_id = spec.scene_id.empty() ? scene.visit_id() : spec.scene_id;
    in.context = {spec.scene_dir, video};
    in.description = {{"scene", fs::absolute(spec.scene_dir).lexically_normal().string()},
                      {"video", video},
                      {"stream", spec.stream}};
  } else {
    in.sequence = io::OpenRgbdFolder(spec.rgbd_folder);
    fs::path norm = fs::absolute(spec.rgbd_folder).lexically_normal();
    if (norm.filename().empty()) norm = norm.parent_path();
    in.scene_id = spec.scene_id.empty() ? norm.filename().string() : spec.scene_id;
    in.context = {};
    in.description = {{"rgbd_folder", norm.string()}};
  }
  if (in.scene_id.empty() || in.scene_id.find('/') != std::string::npos || in.scene_id == "." ||
      in.scene_id == "..")
    throw Error(ErrorKind::kUsage, {}, "scene id must be a plain folder name", in.scene_id);
  in.description["scene_id"] = in.scene_id;
  in.description["frames"] = in.sequence->size();
  return in;
}

bool IsBuildComplete(const fs::path& scene_out_dir, const nlohmann::json& options_used,
                     const nlohmann::json& inputs) {
  const fs::path report = scene_out_dir / kBuildReportName,
                 config = scene_out_dir / kConfigUsedName;
  if (!fs::exists(report) || !fs::exists(config) || !fs::exists(scene_out_dir / io::kGraphJsonName))
    return false;
  try {
    const nlohmann::json used = io::ReadJsonFile(config);
    return used.value("options", nlohmann::json()) == options_used &&
           used.value("inputs", nlohmann::json()) == inputs;
  } catch (const Error&) {
    return false;  // unreadable record: rebuild
  }
}

void ForgetPreviousBuild(const fs::path& scene_out_dir) {
  std::error_code ec;
  fs::remove(scene_out_dir / kBuildReportName, ec);
  if (ec)
    throw Error(ErrorKind::kOutput, (scene_out_dir / kBuildReportName).string(),
                "cannot remove the previous report", ec.message());
}

void WriteBuildOutputs(const fs::path& scene_out_dir, const BuildResult& result,
                       const std::function<void()>& before_report) {
  io::WriteSceneGraph(scene_out_dir, result.graph);
  if (before_report) before_report();
  io::WriteJsonAtomically(scene_out_dir / kBuildReportName, result.report.ToJson());
}

std::vector<fs::path> WriteRenders(const fs::path& scene_out_dir, const SceneGraph& graph,
                                   const io::Sequence& sequence, size_t count) {
  std::vector<fs::path> written;
  if (count == 0 || sequence.size() == 0) return written;
  count = std::min(count, sequence.size());
  for (size_t k = 0; k < count; ++k) {
    const size_t idx = count == 1 ? 0 : k * (sequence.size() - 1) / (count - 1);
    const Frame frame = sequence.Load(idx);
    std::string name = frame.info.frame_id;
    for (char& c : name)
      if (c == '/' || c == '\\') c = '_';
    const fs::path path = scene_out_dir / "render" / (name + ".png");
    fs::create_directories(path.parent_path());
    io::WriteColorImage(path, RenderGraphOnFrame(graph, frame));
    written.push_back(path);
  }
  return written;
}

BoxSegmenter DepthBoxSegmenter(const detect::BoxSegmenterOptions& options) {
  return [options](const Detection& d, const cv::Mat& depth_m, int width, int height) {
    return detect::SegmentBoxFromDepth(depth_m, d.box_px, width, height, options);
  };
}

}  // namespace fungraph::graph
