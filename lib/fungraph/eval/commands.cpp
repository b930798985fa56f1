#include "fungraph/eval/commands.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <map>

#include "fungraph/core/error.h"
#include "fungraph/core/logging.h"
#include "fungraph/eval/coco_eval.h"
#include "fungraph/eval/grounding_success.h"
#include "fungraph/eval/report.h"
#include "fungraph/eval/scenes_io.h"
#include "fungraph/eval/submission_io.h"
#include "fungraph/io/coco.h"
#include "fungraph/io/files.h"
#include "fungraph/io/graph_json.h"
#include "fungraph/io/ply.h"
#include "fungraph/io/scenefun3d_scene.h"
#include "fungraph/io/synthetic_gt.h"
#include "fungraph/query/grounding_io.h"

namespace fs = std::filesystem;

namespace fungraph::eval {
namespace {

void Usage(const std::string& what, const std::string& value = {}) {
  throw Error(ErrorKind::kUsage, {}, what, value);
}

fs::path WithExt(const fs::path& json, const std::string& ext) {
  fs::path p = json;
  p.replace_extension(ext);
  return p;
}

void CheckOutput(const fs::path& out_json, bool overwrite) {
  if (out_json.empty()) Usage("--out is required");
  if (out_json.extension() != ".json") Usage("--out must name a .json file", out_json.string());
  if (fs::exists(out_json) && !overwrite)
    throw Error(ErrorKind::kOutput, out_json.string(), "output exists (pass --overwrite)");
  if (out_json.has_parent_path()) fs::create_directories(out_json.parent_path());
}

nlohmann::json ReportJson(const ReadReport& r) {
  return {{"warnings", r.warnings},
          {"units_without_prediction_file", r.units_without_prediction_file},
          {"units_with_empty_prediction_file", r.units_with_empty_prediction_file}};
}

// Visits of a graphs folder: sub-folders holding graph.json, sorted.
std::vector<std::string> GraphVisits(const fs::path& graphs_dir) {
  if (!fs::is_directory(graphs_dir))
    ThrowMissingInput(graphs_dir, "expected a folder of scene graphs");
  std::vector<std::string> v;
  for (const auto& e : fs::directory_iterator(graphs_dir))
    if (e.is_directory() && fs::is_regular_file(e.path() / io::kGraphJsonName))
      v.push_back(e.path().filename().string());
  std::sort(v.begin(), v.end());
  if (v.empty()) ThrowBadInput(graphs_dir, "no <visit>/graph.json in the graphs folder");
  return v;
}

struct SceneGraphPredictions {
  size_t vertex_count = 0;
  std::vector<PredictionMask> masks;
  SceneGraph graph;
};

SceneGraphPredictions GraphPredictions(const fs::path& graphs_dir, const fs::path& scenes_root,
                                       const std::string& visit,
                                       const ScanAssociationOptions& options) {
  SceneGraphPredictions out;
  const fs::path graph_path = graphs_dir / visit / io::kGraphJsonName;
  out.graph = io::ReadSceneGraph(graph_path);
  const fs::path scan_path = scenes_root / visit / (visit + "_laser_scan.ply");
  const PointCloud scan = io::ReadPly(scan_path);
  out.vertex_count = scan.size();
  const ScanIndex index(scan.positions, options.max_distance_m);
  out.masks = AssociatePredictions(index, PredictionsFromSceneGraph(out.graph, graph_path.string()),
                                   options);
  return out;
}

}  // namespace

nlohmann::json RunSegmentationJob(const SegmentationJob& job) {
  if (job.gt_dir.empty() == job.scenes_root.empty() && job.graphs_dir.empty())
    Usage("give exactly one of --gt and --scenes");
  if (job.pred_dir.empty() == job.graphs_dir.empty())
    Usage("give exactly one of --pred and --graphs");
  if (!job.graphs_dir.empty() && job.scenes_root.empty())
    Usage("--graphs needs --scenes (the laser scans to associate the graph's points to)");
  if (!job.graphs_dir.empty() && job.encoding == GtEncoding::kTask2)
    Usage("--graphs scores Task 1; for Task 2 export a submission with grounding results first");
  CheckOutput(job.out_json, job.overwrite);
  job.association.Table().Validate(job.association, "scan_association");

  ReadReport report;
  std::vector<EvalUnit> units;
  if (!job.gt_dir.empty()) {
    if (!job.pred_dir.empty()) {
      units = LoadUnitsFromGtDir(job.gt_dir, job.pred_dir, job.encoding, report);
    } else {
      for (const auto& name : ListGtUnits(job.gt_dir)) {
        EvalUnit u;
        u.name = name;
        u.gt_ids = ReadGtFile(job.gt_dir / (name + ".txt"));
        units.push_back(std::move(u));
      }
    }
  } else {
    units = BuildUnitsFromScenes(job.scenes_root, job.visits, job.encoding);
    if (!job.pred_dir.empty()) AttachPredictions(units, job.pred_dir, job.encoding, report);
  }
  if (!job.visits.empty()) {  // keep the asked visits only
    std::vector<EvalUnit> kept;
    for (auto& u : units) {
      const std::string visit = u.name.substr(0, u.name.find('_'));
      if (std::find(job.visits.begin(), job.visits.end(), visit) != job.visits.end())
        kept.push_back(std::move(u));
    }
    units = std::move(kept);
  }
  if (units.empty())
    ThrowBadInput(job.gt_dir.empty() ? job.scenes_root : job.gt_dir, "no unit to evaluate");
  if (!job.graphs_dir.empty()) {
    for (auto& u : units) {  // one graph per visit; scans are large, so one visit at a time
      const fs::path graph_path = job.graphs_dir / u.name / io::kGraphJsonName;
      if (!fs::is_regular_file(graph_path)) {
        u.predictions_missing = true;
        report.units_without_prediction_file.push_back(u.name);
        report.warnings.push_back("no scene graph " + graph_path.string() +
                                  ": counted as no predictions");
        LogWarn(report.warnings.back());
        continue;
      }
      auto g = GraphPredictions(job.graphs_dir, job.scenes_root, u.name, job.association);
      if (g.vertex_count != u.gt_ids.size())
        ThrowBadInput(job.scenes_root / u.name,
                      "laser scan vertex count differs from the GT length",
                      std::to_string(g.vertex_count) + " vs " + std::to_string(u.gt_ids.size()));
      u.predictions = std::move(g.masks);
    }
  }
  const auto result = ScoreSegmentation(units, job.encoding);
  nlohmann::json j = SegmentationToJson(result);
  j["format"] = "fungraph-eval";
  j["version"] = 1;
  j["inputs"] = {{"gt_dir", job.gt_dir.string()},
                 {"scenes_root", job.scenes_root.string()},
                 {"pred_dir", job.pred_dir.string()},
                 {"graphs_dir", job.graphs_dir.string()},
                 {"visits", job.visits}};
  if (!job.graphs_dir.empty())
    j["options"] = {{"scan_association", job.association.Table().ToJson(job.association)}};
  j["read_report"] = ReportJson(report);
  std::vector<std::string> names;
  for (const auto& u : units) names.push_back(u.name);
  j["units"] = names;
  io::WriteJsonAtomically(job.out_json, j);
  io::WriteTextAtomically(WithExt(job.out_json, ".md"), SegmentationMarkdown(result));
  io::WriteTextAtomically(WithExt(job.out_json, ".tex"), SegmentationLatex(result));
  io::WriteTextAtomically(WithExt(job.out_json, ".csv"), SegmentationCsv(result));
  if (result.num_units_without_predictions > 0)
    LogWarn(result.num_units_without_predictions, " of ", result.num_units,
            " units had no prediction");
  return j;
}

nlohmann::json RunQueriesJob(const QueriesJob& job) {
  if (job.scenes_root.empty()) Usage("--scenes is required");
  if (job.pred_dir.empty()) Usage("--pred is required (a Task 2 submission folder)");
  CheckOutput(job.out_json, job.overwrite);
  ReadReport report;
  const auto queries = LoadQueries(job.scenes_root, job.visits, job.pred_dir, report);
  const auto result = ScoreGroundingSuccess(queries, job.success_iou);
  nlohmann::json j = GroundingSuccessToJson(result);
  j["format"] = "fungraph-eval";
  j["version"] = 1;
  j["inputs"] = {{"scenes_root", job.scenes_root.string()},
                 {"pred_dir", job.pred_dir.string()},
                 {"visits", job.visits}};
  j["read_report"] = ReportJson(report);
  io::WriteJsonAtomically(job.out_json, j);
  io::WriteTextAtomically(WithExt(job.out_json, ".md"), GroundingSuccessMarkdown(result));
  io::WriteTextAtomically(WithExt(job.out_json, ".tex"), GroundingSuccessLatex(result));
  io::WriteTextAtomically(WithExt(job.out_json, ".csv"), GroundingSuccessCsv(result));
  return j;
}

nlohmann::json RunCocoJob(const CocoJob& job) {
  if (job.gt_json.empty() || job.results_json.empty()) Usage("--gt and --results are required");
  CheckOutput(job.out_json, job.overwrite);
  const auto gt = io::ReadCoco(job.gt_json);
  const auto dt = io::ReadCocoResults(job.results_json);
  const auto result = EvaluateCocoBoxes(gt, dt, job.results_json.string());
  nlohmann::json j = CocoToJson(result);
  j["format"] = "fungraph-eval";
  j["version"] = 1;
  j["inputs"] = {{"gt", job.gt_json.string()}, {"results", job.results_json.string()}};
  io::WriteJsonAtomically(job.out_json, j);
  io::WriteTextAtomically(WithExt(job.out_json, ".md"), CocoMarkdown(result));
  return j;
}

nlohmann::json RunExportJob(const ExportJob& job) {
  if (job.graphs_dir.empty() || job.scenes_root.empty() || job.out_dir.empty())
    Usage("--graphs, --scenes and --out are required");
  job.association.Table().Validate(job.association, "scan_association");
  const auto visits = job.visits.empty() ? GraphVisits(job.graphs_dir) : job.visits;
  nlohmann::json grounding;
  if (!job.grounding_json.empty()) {
    // Either fungraph-query's answers files (a file, or a folder of *.json, one per scene: the
    // answer's element_ids form the mask) or a plain {"<visit>": {"<desc_id>": [node ids]}}.
    std::vector<fs::path> files;
    if (fs::is_directory(job.grounding_json)) {
      for (const auto& e : fs::directory_iterator(job.grounding_json))
        if (e.path().extension() == ".json") files.push_back(e.path());
      std::sort(files.begin(), files.end());
    } else {
      files.push_back(job.grounding_json);
    }
    grounding = nlohmann::json::object();
    for (const auto& f : files) {
      const auto j = io::ReadJsonFile(f);
      if (j.is_object() && j.value("format", "") == query::kGroundingFormat) {
        const auto result = query::GroundingFromJson(j, f.string());
        auto& per_desc = grounding[result.scene_id];
        if (per_desc.is_null()) per_desc = nlohmann::json::object();
        for (const auto& a : result.answers) per_desc[a.desc_id] = a.element_ids;
      } else if (j.is_object()) {
        for (const auto& [visit, per_desc] : j.items()) grounding[visit] = per_desc;
      } else {
        ThrowBadInput(
            f, "expected a fungraph-grounding file or {\"<visit>\": {\"<desc_id>\": [node ids]}}");
      }
    }
  }
  io::PrepareOutputDir(job.out_dir, job.overwrite);
  size_t units = 0, masks = 0;
  for (const auto& visit : visits) {
    auto g = GraphPredictions(job.graphs_dir, job.scenes_root, visit, job.association);
    if (job.grounding_json.empty()) {
      WriteSubmissionUnit(job.out_dir, visit, g.masks, g.vertex_count, GtEncoding::kTask1);
      ++units;
      masks += g.masks.size();
      continue;
    }
    // Task 2: one line per grounded element node, with that node's mask and confidence.
    std::map<std::string, size_t> mask_of_node;
    size_t k = 0;
    for (const auto& node : g.graph.nodes())
      if (node.kind == NodeKind::kElement && node.affordance &&
          *node.affordance != Affordance::kExclude)
        mask_of_node[node.id] = k++;
    if (!grounding.contains(visit)) continue;
    const auto& per_desc = grounding.at(visit);
    if (!per_desc.is_object())
      ThrowBadInput(job.grounding_json, "expected {\"<desc_id>\": [node ids]} for visit " + visit);
    for (const auto& [desc_id, node_ids] : per_desc.items()) {
      if (!node_ids.is_array())
        ThrowBadInput(job.grounding_json,
                      "expected a list of node ids for " + visit + "/" + desc_id, node_ids.dump());
      std::vector<PredictionMask> chosen;
      for (const auto& id : node_ids) {
        const std::string node_id = id.is_string() ? id.get<std::string>() : id.dump();
        const auto it = mask_of_node.find(node_id);
        if (it == mask_of_node.end())
          ThrowBadInput(
              job.grounding_json,
              "grounded node is not an element with an affordance in the graph of " + visit,
              node_id);
        PredictionMask m = g.masks[it->second];
        m.class_id = 1;
        chosen.push_back(std::move(m));
      }
      WriteSubmissionUnit(job.out_dir, visit + "_" + desc_id, chosen, g.vertex_count,
                          GtEncoding::kTask2);
      ++units;
      masks += chosen.size();
    }
  }
  return {{"units_written", units}, {"masks_written", masks}, {"out_dir", job.out_dir.string()}};
}

namespace {

nlohmann::json LinkResultJson(const ParentLinkResult& r) {
  nlohmann::json rows = nlohmann::json::array();
  for (const auto& e : r.elements)
    rows.push_back({{"annot_id", e.annot_id},
                    {"name", e.name},
                    {"gt_parent", e.gt_parent},
                    {"gt_parent_detected", e.gt_parent_detected},
                    {"element_node", e.element_node},
                    {"element_iou", e.element_iou},
                    {"parent_node", e.parent_node},
                    {"parent_node_gt", e.parent_node_gt},
                    {"status", LinkStatusName(e.status)}});
  return {{"elements_total", r.elements_total},
          {"elements_matched", r.elements_matched},
          {"parent_detected", r.parent_detected},
          {"linked_with_parent_detected", r.linked_with_parent_detected},
          {"orphan_with_parent_detected", r.orphan_with_parent_detected},
          {"wrong_with_parent_detected", r.wrong_with_parent_detected},
          {"elements", rows}};
}

std::string LinksMarkdown(const nlohmann::json& per_visit) {
  std::string md =
      "| visit | GT elements | matched | parent detected | linked | orphan | wrong parent |\n"
      "|---|---|---|---|---|---|---|\n";
  for (const auto& [visit, r] : per_visit.items())
    md += "| " + visit + " | " + std::to_string(r["elements_total"].get<int>()) + " | " +
          std::to_string(r["elements_matched"].get<int>()) + " | " +
          std::to_string(r["parent_detected"].get<int>()) + " | " +
          std::to_string(r["linked_with_parent_detected"].get<int>()) + " | " +
          std::to_string(r["orphan_with_parent_detected"].get<int>()) + " | " +
          std::to_string(r["wrong_with_parent_detected"].get<int>()) + " |\n";
  md += "\n(linked / orphan / wrong parent: among matched elements whose parent was detected)\n";
  for (const auto& [visit, r] : per_visit.items()) {
    md += "\n## " + visit +
          "\n\n| element | GT parent | node | IoU | parent node (GT) | status |\n"
          "|---|---|---|---|---|---|\n";
    for (const auto& e : r["elements"]) {
      char iou[16];
      std::snprintf(iou, sizeof iou, "%.2f", e["element_iou"].get<double>());
      md += "| " + e["name"].get<std::string>() + " | " + e["gt_parent"].get<std::string>() +
            (e["gt_parent_detected"].get<bool>() ? "" : " (not detected)") + " | " +
            e["element_node"].get<std::string>() + " | " + iou + " | " +
            e["parent_node"].get<std::string>() + " (" + e["parent_node_gt"].get<std::string>() +
            ") | " + e["status"].get<std::string>() + " |\n";
    }
  }
  return md;
}

}  // namespace

nlohmann::json RunLinksJob(const LinksJob& job) {
  if (job.scenes_root.empty() || job.graphs_dir.empty())
    Usage("--scenes and --graphs are required");
  CheckOutput(job.out_json, job.overwrite);
  job.association.Table().Validate(job.association, "scan_association");
  const auto visits = job.visits.empty() ? GraphVisits(job.graphs_dir) : job.visits;
  nlohmann::json per_visit = nlohmann::json::object();
  int total = 0, matched = 0, parent_detected = 0, linked = 0;
  for (const auto& visit : visits) {
    const fs::path visit_dir = job.scenes_root / visit;
    if (!io::HasSyntheticGroundTruth(visit_dir))
      ThrowMissingInput(io::SyntheticGroundTruthPath(visit_dir),
                        "parent links need synthetic ground truth (each element's parent object)");
    const io::SceneFun3DScene scene(visit_dir);
    const PointCloud scan = scene.ReadLaserScan();
    const SceneAnnotations annotations = scene.ReadAnnotations(scan.size());
    const io::SyntheticGroundTruth sgt = io::ReadSyntheticGroundTruth(visit_dir);
    std::map<std::string, const Annotation*> by_id;
    for (const auto& a : annotations.annotations) by_id[a.annot_id] = &a;
    std::vector<LinkGtObject> objects;
    for (const auto& o : sgt.objects) objects.push_back({o.object_id, o.scan_indices});
    std::vector<LinkGtElement> elements;
    for (const auto& e : sgt.elements) {
      const auto it = by_id.find(e.annot_id);
      if (it == by_id.end())
        ThrowBadInput(io::SyntheticGroundTruthPath(visit_dir),
                      "element has no annotation in " + scene.annotations_path().string(),
                      e.annot_id);
      elements.push_back({e.annot_id, e.name, e.parent_object_id, it->second->indices});
    }
    const SceneGraph graph = io::ReadSceneGraph(job.graphs_dir / visit / io::kGraphJsonName);
    const ScanIndex index(scan.positions, job.association.max_distance_m);
    std::vector<LinkNode> nodes(graph.nodes().size());
    tbb::parallel_for(size_t{0}, nodes.size(), [&](size_t i) {
      const GraphNode& n = graph.nodes()[i];
      nodes[i] = {n.id, n.kind == NodeKind::kElement, n.parent_id,
                  AssociatePoints(index, n.points_m, job.association)};
    });
    const auto r = ScoreParentLinks(objects, elements, nodes, scan.size(), job.links);
    per_visit[visit] = LinkResultJson(r);
    total += r.elements_total;
    matched += r.elements_matched;
    parent_detected += r.parent_detected;
    linked += r.linked_with_parent_detected;
  }
  nlohmann::json j = {{"format", "fungraph-eval"},
                      {"version", 1},
                      {"kind", "parent_links"},
                      {"inputs",
                       {{"scenes_root", job.scenes_root.string()},
                        {"graphs_dir", job.graphs_dir.string()},
                        {"visits", visits}}},
                      {"options",
                       {{"scan_association", job.association.Table().ToJson(job.association)},
                        {"min_element_iou", job.links.min_element_iou},
                        {"min_object_share", job.links.min_object_share}}},
                      {"total",
                       {{"elements_total", total},
                        {"elements_matched", matched},
                        {"parent_detected", parent_detected},
                        {"linked_with_parent_detected", linked}}},
                      {"visits", per_visit}};
  io::WriteJsonAtomically(job.out_json, j);
  io::WriteTextAtomically(WithExt(job.out_json, ".md"), LinksMarkdown(per_visit));
  return j;
}

}  // namespace fungraph::eval
