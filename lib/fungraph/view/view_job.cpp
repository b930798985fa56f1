#include "fungraph/view/view_job.h"

#include <map>

#include "fungraph/core/error.h"
#include "fungraph/core/json_fields.h"
#include "fungraph/core/logging.h"
#include "fungraph/io/files.h"
#include "fungraph/io/graph_json.h"
#include "fungraph/io/scenefun3d_scene.h"
#include "fungraph/io/synthetic_gt.h"
#include "fungraph/query/grounding_io.h"
#include "fungraph/view/html.h"

namespace fungraph::view {
namespace {

namespace fs = std::filesystem;

void CheckFlags(const ViewJob& job) {
  if (job.graph_json.empty()) throw Error(ErrorKind::kUsage, {}, "--graph is required");
  if (job.out_html.empty()) throw Error(ErrorKind::kUsage, {}, "--out is required");
  const auto ext = job.out_html.extension();
  if (ext != ".html" && ext != ".htm") {
    throw Error(ErrorKind::kUsage, {}, "--out must name an .html file", job.out_html.string());
  }
  if (job.options.points_budget == 0) {
    throw Error(ErrorKind::kUsage, {}, "--points-budget must be at least 1", "0");
  }
  if (fs::exists(job.out_html) && !job.overwrite) {
    throw Error(ErrorKind::kOutput, job.out_html.string(), "output exists (pass --overwrite)");
  }
}

// Camera centres of each video's hires stream (lowres when a video has no hires frames). The
// trajectory is decoration: a video that cannot be opened is skipped with a warning.
std::vector<Trajectory> ReadTrajectories(const io::SceneFun3DScene& scene) {
  std::vector<Trajectory> out;
  for (const auto& video_id : scene.video_ids()) {
    for (auto stream : {io::FrameStream::kHires, io::FrameStream::kLowres}) {
      try {
        const auto sequence = scene.OpenVideo(video_id, stream);
        if (sequence->size() == 0) continue;
        Trajectory t{video_id, {}};
        for (size_t i = 0; i < sequence->size(); ++i) {
          t.positions_m.push_back(sequence->info(i).world_from_cam.translation());
        }
        out.push_back(std::move(t));
        break;
      } catch (const Error& e) {
        LogWarn("view: no ", stream == io::FrameStream::kHires ? "hires" : "lowres",
                " trajectory for video ", video_id, ": ", e.what());
      }
    }
  }
  return out;
}

std::map<std::string, std::string> SyntheticNames(const fs::path& visit_dir) {
  std::map<std::string, std::string> names;
  for (const auto& e : io::ReadSyntheticGroundTruth(visit_dir).elements) names[e.annot_id] = e.name;
  return names;
}

eval::ScanAssociationOptions AssociationOf(const nlohmann::json& seg_result,
                                           const eval::ScanAssociationOptions& fallback,
                                           const std::string& source) {
  eval::ScanAssociationOptions o = fallback;
  const auto& opts = OptionalJsonObject(seg_result, "options", source, "top level");
  const auto& a = OptionalJsonObject(opts, "scan_association", source, "options");
  o.neighbours = static_cast<int>(
      OptionalJsonInt(a, "neighbours", o.neighbours, source, "options.scan_association", 1, 1000));
  o.max_distance_m =
      OptionalJsonNumber(a, "max_distance_m", o.max_distance_m, source, "options.scan_association");
  return o;
}

struct SceneData {
  std::optional<io::SceneFun3DScene> scene;
  PointCloud scan;
};

std::optional<EvalOutcome> ReadEval(const ViewJob& job, const SceneGraph& graph,
                                    const SceneData& data) {
  const bool has_scene = data.scene.has_value();
  if (!job.eval_json.empty()) {
    const auto j = io::ReadJsonFile(job.eval_json);
    const std::string source = job.eval_json.string();
    if (OptionalJsonString(j, "kind", "", source, "top level") == "parent_links") {
      return EvalFromLinksJson(j, graph, source);
    }
    if (!(JsonFormatOf(j) == "fungraph-eval" && j.contains("average"))) {
      throw Error(ErrorKind::kBadInput, source,
                  "is neither a fungraph-eval links result nor a seg result", "",
                  "write one with fungraph-eval links or fungraph-eval seg");
    }
    // A seg result holds scores, not per-element matches: recompute them from the scene.
    if (!has_scene) {
      throw Error(
          ErrorKind::kUsage, source,
          "a fungraph-eval seg result has no per-element outcomes; pass --scene ROOT/VISIT "
          "to match the graph against its annotations, or give a fungraph-eval links result");
    }
    const auto annotations = data.scene->ReadAnnotations(data.scan.size());
    return EvalFromAnnotations(graph, data.scan, annotations,
                               AssociationOf(j, job.association, source), job.min_element_iou, {},
                               "annotations of " + data.scene->visit_id() + " (seg result " +
                                   source + "), IoU >= " + std::to_string(job.min_element_iou));
  }
  if (has_scene && io::HasSyntheticGroundTruth(data.scene->dir())) {
    const auto annotations = data.scene->ReadAnnotations(data.scan.size());
    return EvalFromAnnotations(graph, data.scan, annotations, job.association, job.min_element_iou,
                               SyntheticNames(data.scene->dir()),
                               "synthetic ground truth of " + data.scene->visit_id());
  }
  return std::nullopt;
}

std::optional<query::GroundingResult> ReadAnswers(const ViewJob& job, const SceneGraph& graph) {
  if (job.answers_json.empty()) return std::nullopt;
  auto answers = query::ReadGroundingFile(job.answers_json);
  if (!answers.scene_id.empty() && !graph.scene_id.empty() && answers.scene_id != graph.scene_id) {
    throw Error(ErrorKind::kBadInput, job.answers_json.string(),
                "answers are for another scene than the graph (" + graph.scene_id + ")",
                answers.scene_id);
  }
  return answers;
}

}  // namespace

nlohmann::json RunViewJob(const ViewJob& job) {
  CheckFlags(job);
  const SceneGraph graph = io::ReadSceneGraph(job.graph_json);
  SceneData data;
  if (!job.scene_dir.empty()) {
    data.scene.emplace(job.scene_dir);
    data.scan = data.scene->ReadLaserScan();
  }
  ViewInputs inputs;
  inputs.graph = &graph;
  inputs.scan = data.scene ? &data.scan : nullptr;
  inputs.answers = ReadAnswers(job, graph);
  inputs.eval = ReadEval(job, graph, data);
  if (data.scene) inputs.trajectories = ReadTrajectories(*data.scene);

  const ViewDocument doc = BuildViewDocument(inputs, job.options, job.answers_json.string());
  const std::string html = RenderViewHtml(doc);
  if (job.out_html.has_parent_path()) fs::create_directories(job.out_html.parent_path());
  io::WriteTextAtomically(job.out_html, html);

  const auto& meta = doc.meta;
  nlohmann::json summary = {
      {"out", job.out_html.string()},
      {"bytes", html.size()},
      {"nodes", meta["nodes"].size()},
      {"graph_points", {{"shown", meta["points"]["count"]}, {"total", meta["points"]["total"]}}},
      {"scan_points", meta["scan"].is_null() ? nlohmann::json(nullptr)
                                             : nlohmann::json{{"shown", meta["scan"]["count"]},
                                                              {"total", meta["scan"]["total"]}}},
      {"answers", meta["answers"].is_null() ? 0 : meta["answers"]["answers"].size()},
      {"eval", meta["eval"].is_null() ? nlohmann::json(nullptr) : meta["eval"]["summary"]},
      {"trajectories", meta["trajectories"].size()}};
  return summary;
}

}  // namespace fungraph::view
