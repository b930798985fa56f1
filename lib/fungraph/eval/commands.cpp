#include "fungraph/eval/commands.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <map>
#include <memory>
#include <set>

#include "fungraph/core/error.h"
#include "fungraph/core/json_fields.h"
#include "fungraph/core/json_parse.h"
#include "fungraph/core/logging.h"
#include "fungraph/eval/coco_eval.h"
#include "fungraph/eval/grounding_success.h"
#include "fungraph/eval/report.h"
#include "fungraph/eval/scenes_io.h"
#include "fungraph/eval/submission_io.h"
#include "fungraph/io/coco.h"
#include "fungraph/io/file_lists.h"
#include "fungraph/io/files.h"
#include "fungraph/io/graph_json.h"
#include "fungraph/io/output_dir.h"
#include "fungraph/io/ply.h"
#include "fungraph/io/safe_paths.h"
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
  if (fs::is_directory(out_json))
    throw Error(ErrorKind::kOutput, out_json.string(), "output path is a folder", {},
                "--out names the result .json file");
  if (fs::exists(out_json) && !overwrite)
    throw Error(ErrorKind::kOutput, out_json.string(), "output exists (pass --overwrite)");
  if (out_json.has_parent_path()) io::CreateOutputFolder(out_json.parent_path());
}

nlohmann::json ReportJson(const ReadReport& r) {
  nlohmann::json leniencies = nlohmann::json::array();
  nlohmann::json counts = nlohmann::json::object();
  for (const auto& kind : LeniencyKinds()) counts[kind] = 0;
  for (const auto& l : r.leniencies) {
    leniencies.push_back({{"kind", l.kind}, {"where", l.where}, {"detail", l.detail}});
    counts[l.kind] = counts[l.kind].get<int>() + 1;
  }
  return {{"warnings", r.warnings},
          {"units_without_prediction_file", r.units_without_prediction_file},
          {"units_with_empty_prediction_file", r.units_with_empty_prediction_file},
          {"units_dropped_class_set", r.units_dropped_class_set},
          {"mode", r.strict ? "strict" : "official"},
          {"leniencies", leniencies},
          {"leniency_counts", counts},
          {"predictions_skipped", r.predictions_skipped},
          {"official_would_fail", r.official_would_fail},
          {"official_would_score", r.official_would_fail.empty()}};
}

void WarnOfficialWouldFail(ReadReport& r) {
  if (r.official_would_fail.empty()) return;
  r.warnings.push_back("the official script would give no number on this submission (" +
                       std::to_string(r.official_would_fail.size()) +
                       " reasons in read_report.official_would_fail; first: " +
                       r.official_would_fail.front() + "); fungraph scores it as documented");
  LogWarn(r.warnings.back());
}

// Commands that need ground truth refuse a split without it (the test split: no annotations
// file, descriptions without annot_id), saying so. A sub-folder counts as a visit when it holds
// its scan, annotations or descriptions.
void RequireGroundTruth(const fs::path& root, const std::vector<std::string>& asked,
                        bool needs_descriptions) {
  if (!fs::is_directory(root)) return;  // the readers say it
  std::vector<std::string> visits = asked;
  if (visits.empty())
    for (const auto& e : fs::directory_iterator(root))
      if (io::IsDirectoryEntry(e)) visits.push_back(e.path().filename().string());
  std::sort(visits.begin(), visits.end());
  const std::string hint =
      "this split has no ground truth (the SceneFun3D test split's is private): make a "
      "submission with fungraph-query and fungraph-eval export --grounding and score it on the "
      "leaderboard";
  for (const auto& v : visits) {
    const fs::path dir = root / v;
    const fs::path ann = dir / (v + "_annotations.json");
    const fs::path desc = dir / (v + "_descriptions.json");
    const bool looks_like_visit = fs::is_regular_file(dir / (v + "_laser_scan.ply")) ||
                                  fs::is_regular_file(desc) || fs::is_regular_file(ann);
    if (!looks_like_visit) continue;
    if (!fs::is_regular_file(ann))
      throw Error(ErrorKind::kMissingInput, ann.string(), "visit " + v + " has no annotations file",
                  {}, hint);
    if (needs_descriptions && fs::is_regular_file(desc))
      for (const auto& t : ReadVisitDescriptions(root, v).descriptions)
        if (t.annot_ids.empty())
          throw Error(ErrorKind::kMissingInput, desc.string(),
                      "description " + t.desc_id + " has no annot_id", {}, hint);
  }
}

// Visits of a graphs folder: sub-folders holding graph.json, sorted.
std::vector<std::string> GraphVisits(const fs::path& graphs_dir) {
  if (!fs::is_directory(graphs_dir))
    ThrowMissingInput(graphs_dir, "expected a folder of scene graphs");
  std::vector<std::string> v;
  for (const auto& e : fs::directory_iterator(graphs_dir))
    if (io::IsDirectoryEntry(e) && fs::is_regular_file(e.path() / io::kGraphJsonName))
      v.push_back(e.path().filename().string());
  std::sort(v.begin(), v.end());
  if (v.empty()) ThrowBadInput(graphs_dir, "no <visit>/graph.json in the graphs folder");
  return v;
}

struct SceneGraphPredictions {
  size_t vertex_count = 0;
  std::vector<PredictionMask> masks;
  SceneGraph graph;
  std::unique_ptr<ScanIndex> index;  // the scan's, for masks of other node sets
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
  out.index = std::make_unique<ScanIndex>(scan.positions, options.max_distance_m);
  out.masks = AssociatePredictions(
      *out.index, PredictionsFromSceneGraph(out.graph, graph_path.string()), options);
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
  if (job.encoding == GtEncoding::kTask2 && job.classes != ClassSet::kAll && !job.gt_dir.empty())
    Usage("--classes " + ClassSetName(job.classes) +
              " for Task 2 needs the annotations' labels, which an official GT folder does not "
              "hold: give --scenes instead of --gt, or --classes all",
          job.gt_dir.string());
  CheckOutput(job.out_json, job.overwrite);
  job.association.Table().Validate(job.association, "scan_association");

  if (!job.scenes_root.empty() && job.gt_dir.empty())
    RequireGroundTruth(job.scenes_root, job.visits, job.encoding == GtEncoding::kTask2);
  const ReadOptions read_options{job.strict};
  ReadReport report;
  report.strict = job.strict;
  std::vector<EvalUnit> units;
  if (!job.gt_dir.empty()) {
    if (!job.pred_dir.empty()) {
      units = LoadUnitsFromGtDir(job.gt_dir, job.pred_dir, job.encoding, report, read_options);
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
    if (!job.pred_dir.empty())
      AttachPredictions(units, job.pred_dir, job.encoding, report, read_options);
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
    if (!fs::is_directory(job.graphs_dir))
      ThrowMissingInput(job.graphs_dir,
                        "expected a folder of scene graphs <DIR>/<visit>/graph.json");
    for (auto& u : units) {  // one graph per visit; scans are large, so one visit at a time
      // Graphs are our own outputs: a missing one is a build that did not run, not an empty
      // prediction (unlike a submission's missing file, which the official scripts score as 0).
      const fs::path graph_path = job.graphs_dir / u.name / io::kGraphJsonName;
      if (!fs::is_regular_file(graph_path))
        ThrowMissingInput(graph_path, "no scene graph for visit " + u.name +
                                          ": build it with fungraph-build --out " +
                                          job.graphs_dir.string() +
                                          ", or score only the built visits with --visits");
      auto g = GraphPredictions(job.graphs_dir, job.scenes_root, u.name, job.association);
      if (g.vertex_count != u.gt_ids.size())
        ThrowBadInput(job.scenes_root / u.name,
                      "laser scan vertex count differs from the GT length",
                      std::to_string(g.vertex_count) + " vs " + std::to_string(u.gt_ids.size()));
      u.predictions = std::move(g.masks);
    }
  }
  if (job.encoding == GtEncoding::kTask2 && !job.pred_dir.empty())
    for (const auto& u : units) {  // the official Task 2 script asserts on such a description
      bool missing_or_empty = u.predictions_missing ||
                              std::find(report.units_with_empty_prediction_file.begin(),
                                        report.units_with_empty_prediction_file.end(),
                                        u.name) != report.units_with_empty_prediction_file.end();
      if (missing_or_empty) continue;  // already listed
      const bool any_kept =
          std::any_of(u.predictions.begin(), u.predictions.end(), [&](const auto& p) {
            return std::any_of(p.vertex_indices.begin(), p.vertex_indices.end(), [&](uint32_t v) {
              return v < u.gt_ids.size() && u.gt_ids[v] != 255;
            });
          });
      if (!any_kept)
        report.official_would_fail.push_back(
            "description " + u.name +
            ": no mask is left after exclusion (the official Task 2 script asserts on it)");
    }
  if (!job.pred_dir.empty()) WarnOfficialWouldFail(report);
  const auto result = ScoreSegmentation(units, job.encoding, job.classes);
  nlohmann::json j = SegmentationToJson(result);
  j["format"] = "fungraph-eval";
  j["version"] = 1;
  j["inputs"] = {{"gt_dir", job.gt_dir.string()},
                 {"scenes_root", job.scenes_root.string()},
                 {"pred_dir", job.pred_dir.string()},
                 {"graphs_dir", job.graphs_dir.string()},
                 {"visits", job.visits}};
  j["options"] = {{"classes", ClassSetName(job.classes)}, {"strict", job.strict}};
  if (!job.graphs_dir.empty())
    j["options"]["scan_association"] = job.association.Table().ToJson(job.association);
  j["read_report"] = ReportJson(report);
  std::vector<std::string> names;  // the units scored
  for (const auto& u : units)
    if (std::find(result.units_dropped_class_set.begin(), result.units_dropped_class_set.end(),
                  u.name) == result.units_dropped_class_set.end())
      names.push_back(u.name);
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
  RequireGroundTruth(job.scenes_root, job.visits, true);
  // First pass over the submission: --strict problems and the official leniencies (LoadQueries
  // then reads it the official way).
  ReadReport check;
  {
    const auto visits = job.visits.empty() ? ListSceneVisits(job.scenes_root) : job.visits;
    std::vector<std::string> names;
    std::vector<size_t> counts;
    for (const auto& v : visits) {
      const fs::path scan = job.scenes_root / v / (v + "_laser_scan.ply");
      const fs::path desc = job.scenes_root / v / (v + "_descriptions.json");
      if (!fs::is_regular_file(scan) || !fs::is_regular_file(desc)) continue;  // LoadQueries says
      const size_t n = io::ReadPlyVertexCount(scan);
      for (const auto& t : ReadVisitDescriptions(job.scenes_root, v).descriptions) {
        names.push_back(v + "_" + t.desc_id);
        counts.push_back(n);
      }
    }
    ReadPredictionFiles(job.pred_dir, names, counts, GtEncoding::kTask2, ReadOptions{job.strict},
                        check);
  }
  ReadReport report;
  const auto queries = LoadQueries(job.scenes_root, job.visits, job.pred_dir, report, job.classes);
  report.strict = job.strict;
  report.leniencies = std::move(check.leniencies);
  WarnLeniencies(report);
  const auto result = ScoreGroundingSuccess(queries, job.success_iou);
  nlohmann::json j = GroundingSuccessToJson(result);
  j["format"] = "fungraph-eval";
  j["version"] = 1;
  j["class_set"] = ClassSetName(job.classes);
  j["queries_dropped_class_set"] = report.units_dropped_class_set.size();
  j["dropped_queries"] = report.units_dropped_class_set;
  j["options"] = {{"classes", ClassSetName(job.classes)},
                  {"success_iou", job.success_iou},
                  {"strict", job.strict}};
  j["inputs"] = {{"scenes_root", job.scenes_root.string()},
                 {"pred_dir", job.pred_dir.string()},
                 {"visits", job.visits}};
  j["read_report"] = ReportJson(report);
  io::WriteJsonAtomically(job.out_json, j);
  std::string md = GroundingSuccessMarkdown(result);
  if (job.classes != ClassSet::kAll)
    md += "Class set " + ClassSetName(job.classes) + ": " +
          std::to_string(report.units_dropped_class_set.size()) +
          " queries with plug_in / unplug annotations left out.\n";
  io::WriteTextAtomically(WithExt(job.out_json, ".md"), md);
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

namespace {

// One description's grounded nodes, from an answers file or a plain {visit: {desc: [ids]}}.
struct GroundedUnit {
  std::vector<std::string> node_ids;  // elements answers: element_ids; objects: node_ids
  // "elements" / "objects" from an answers file; "" for plain JSON (the graph decides: any object
  // node among the ids makes it an object answer).
  std::string answer_kind;
  bool has_confidence = false;
  double confidence = 0;  // the answer's confidence (answers files)
  std::string source;     // file, for messages
};

using GroundingByVisit = std::map<std::string, std::map<std::string, GroundedUnit>>;

GroundingByVisit ReadGroundingInputs(const fs::path& path, std::vector<std::string>& warnings) {
  // Either fungraph-query's answers files (a file, or a folder of *.json, one per scene) or a
  // plain {"<visit>": {"<desc_id>": [node ids]}}.
  std::vector<fs::path> files;
  if (fs::is_directory(path)) {
    for (const auto& e : fs::directory_iterator(path))
      if (e.path().extension() == ".json") files.push_back(e.path());
    std::sort(files.begin(), files.end());
  } else {
    files.push_back(path);
  }
  GroundingByVisit out;
  for (const auto& f : files) {
    const auto j = io::ReadJsonFile(f);
    if (JsonFormatOf(j) == query::kGroundingFormat) {
      const auto result = query::GroundingFromJson(j, f.string());
      auto& per_desc = out[result.scene_id];
      for (const auto& a : result.answers) {
        GroundedUnit u;
        u.answer_kind = result.answer_kind;
        u.has_confidence = true;
        u.confidence = a.confidence;
        u.source = f.string();
        if (result.answer_kind == query::kAnswerObjects) {
          u.node_ids = a.node_ids;
        } else {
          u.node_ids = a.element_ids;
          // Answered nodes that are not elements form no mask in an element answer: say so.
          std::vector<std::string> ignored;
          for (const auto& id : a.node_ids)
            if (std::find(a.element_ids.begin(), a.element_ids.end(), id) == a.element_ids.end())
              ignored.push_back(id);
          if (!ignored.empty()) {
            std::string ids;
            for (const auto& id : ignored) ids += (ids.empty() ? "" : ", ") + id;
            warnings.push_back(f.string() + ": answer " + result.scene_id + "/" + a.desc_id +
                               " (answer_kind elements) names non-element nodes " + ids +
                               " that form no mask; only its element_ids are exported (write "
                               "answers with answer_kind objects to export object masks)");
            LogWarn(warnings.back());
          }
        }
        per_desc[a.desc_id] = std::move(u);
      }
    } else if (j.is_object()) {
      for (const auto& [visit, per_desc] : j.items()) {
        if (!per_desc.is_object())
          ThrowBadInput(f, "expected {\"<desc_id>\": [node ids]} for visit " + visit,
                        BriefJson(per_desc, 200));
        for (const auto& [desc_id, node_ids] : per_desc.items()) {
          if (!node_ids.is_array())
            ThrowBadInput(f, "expected a list of node ids for " + visit + "/" + desc_id,
                          BriefJson(node_ids));
          GroundedUnit u;
          u.source = f.string();
          for (const auto& id : node_ids)
            u.node_ids.push_back(id.is_string() ? id.get<std::string>() : id.dump());
          out[visit][desc_id] = std::move(u);
        }
      }
    } else {
      ThrowBadInput(
          f, "expected a fungraph-grounding file or {\"<visit>\": {\"<desc_id>\": [node ids]}}");
    }
  }
  return out;
}

// --overwrite replaces the whole folder: refused unless it holds only what an export writes
// (<unit>.txt files and predicted_masks/), so a mistyped --out cannot wipe unrelated files.
void CheckReplaceableSubmission(const fs::path& dir, bool overwrite) {
  std::error_code ec;
  if (!overwrite || !fs::is_directory(dir, ec)) return;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    const bool unit_file = e.is_regular_file() && e.path().extension() == ".txt";
    if (!unit_file && !(name == "predicted_masks" && e.is_directory()))
      throw Error(ErrorKind::kOutput, dir.string(),
                  "refusing to replace a folder that is not a submission", name,
                  "a submission holds only <unit>.txt files and predicted_masks/");
  }
}

}  // namespace

nlohmann::json RunExportJob(const ExportJob& job) {
  if (job.graphs_dir.empty() || job.scenes_root.empty() || job.out_dir.empty())
    Usage("--graphs, --scenes and --out are required");
  job.association.Table().Validate(job.association, "scan_association");
  const auto visits = job.visits.empty() ? GraphVisits(job.graphs_dir) : job.visits;
  std::vector<std::string> warnings;
  GroundingByVisit grounding;
  if (!job.grounding_json.empty()) grounding = ReadGroundingInputs(job.grounding_json, warnings);
  // Visit ids and desc_ids become file names: each is checked before anything is written.
  for (const auto& visit : visits)
    io::ValidateFileNameId(visit, "visit id",
                           job.visits.empty() ? job.graphs_dir.string() : "--visits");
  for (const auto& [visit, per_desc] : grounding)
    for (const auto& [desc_id, grounded] : per_desc) {
      io::ValidateFileNameId(visit, "visit id", grounded.source);
      io::ValidateFileNameId(desc_id, "desc_id", grounded.source);
    }
  CheckReplaceableSubmission(job.out_dir, job.overwrite);
  // Written under a staging name and moved into place at the end: a failed export leaves no
  // partial submission, and the previous one survives a failed --overwrite.
  io::StagedOutputDir staged(job.out_dir, job.overwrite);
  const fs::path& out_dir = staged.path();
  size_t units = 0, masks = 0, object_masks = 0, without_answer = 0;
  std::vector<std::string> units_without_masks;
  auto warn = [&](const std::string& w) {
    warnings.push_back(w);
    LogWarn(w);
  };
  for (const auto& visit : visits) {
    auto g = GraphPredictions(job.graphs_dir, job.scenes_root, visit, job.association);
    if (job.grounding_json.empty()) {
      WriteSubmissionUnit(out_dir, visit, g.masks, g.vertex_count, GtEncoding::kTask1);
      ++units;
      masks += g.masks.size();
      continue;
    }
    // Element answers: one line per grounded element node, with that node's mask and confidence.
    std::map<std::string, size_t> mask_of_node;
    size_t k = 0;
    for (const auto& node : g.graph.nodes())
      if (node.kind == NodeKind::kElement && node.affordance &&
          *node.affordance != Affordance::kExclude)
        mask_of_node[node.id] = k++;
    static const std::map<std::string, GroundedUnit> kNoAnswers;
    const auto it_visit = grounding.find(visit);
    const auto& answered = it_visit == grounding.end() ? kNoAnswers : it_visit->second;
    // Every description of the visit gets a file, also those without an answer (the test split's
    // descriptions, without annot_id, included), so the folder is complete for the leaderboard.
    const fs::path desc_path = job.scenes_root / visit / (visit + "_descriptions.json");
    const auto descriptions = fs::is_regular_file(desc_path)
                                  ? ReadVisitDescriptions(job.scenes_root, visit).descriptions
                                  : std::vector<TaskDescription>{};
    for (const auto& t : descriptions) {
      if (answered.count(t.desc_id)) continue;
      io::ValidateFileNameId(t.desc_id, "desc_id", desc_path.string());
      const std::string unit = visit + "_" + t.desc_id;
      warn("description " + unit + " has no answer in " + job.grounding_json.string() +
           ": its file lists no mask");
      WriteSubmissionUnit(out_dir, unit, {}, g.vertex_count, GtEncoding::kTask2);
      ++units;
      ++without_answer;
      units_without_masks.push_back(unit);
    }
    for (const auto& [desc_id, grounded] : answered) {
      const std::string unit = visit + "_" + desc_id;
      for (const auto& node_id : grounded.node_ids)
        if (!g.graph.has(node_id))
          ThrowBadInput(grounded.source,
                        "answer " + visit + "/" + desc_id + " names a node the graph of " + visit +
                            " lacks (were the answers computed on this graph?)",
                        node_id);
      bool objects = grounded.answer_kind == query::kAnswerObjects;
      if (grounded.answer_kind.empty())  // plain JSON: object nodes make it an object answer
        objects = std::any_of(
            grounded.node_ids.begin(), grounded.node_ids.end(),
            [&](const std::string& id) { return g.graph.get(id).kind == NodeKind::kObject; });
      std::vector<PredictionMask> chosen;
      if (!objects) {
        for (const auto& node_id : grounded.node_ids) {
          const auto it = mask_of_node.find(node_id);
          if (it == mask_of_node.end())
            ThrowBadInput(grounded.source,
                          "answer " + visit + "/" + desc_id +
                              ": an element answer's node must be an element with an affordance "
                              "in the graph of " +
                              visit,
                          node_id);
          PredictionMask m = g.masks[it->second];
          m.class_id = 1;
          chosen.push_back(std::move(m));
        }
      } else if (!grounded.node_ids.empty()) {
        // Object answer (ConceptGraphs-style): one mask, the union of the answered nodes' points
        // (objects and elements alike), associated to the scan as element points are.
        std::vector<Eigen::Vector3d> points;
        double node_confidence = 0;
        for (const auto& node_id : grounded.node_ids) {
          const GraphNode& n = g.graph.get(node_id);
          if (n.points_m.empty())
            warn("answer " + unit + ": node " + node_id + " has no points and adds nothing to " +
                 "the mask");
          points.insert(points.end(), n.points_m.begin(), n.points_m.end());
          node_confidence = std::max(node_confidence, n.confidence);
        }
        PredictionMask m;
        m.class_id = 1;
        m.confidence = grounded.has_confidence ? grounded.confidence : node_confidence;
        m.source = grounded.source + " answer " + unit;
        m.vertex_indices = AssociatePoints(*g.index, points, job.association);
        if (m.vertex_indices.empty()) {
          warn("answer " + unit + ": the points of its nodes reach no scan vertex within " +
               std::to_string(job.association.max_distance_m) +
               " m; no mask written (the query scores as failed)");
        } else {
          chosen.push_back(std::move(m));
          ++object_masks;
        }
      }
      WriteSubmissionUnit(out_dir, unit, chosen, g.vertex_count, GtEncoding::kTask2);
      ++units;
      masks += chosen.size();
      if (chosen.empty()) units_without_masks.push_back(unit);
    }
  }
  staged.CommitToTarget();
  if (!units_without_masks.empty())  // listed in the summary; one log line
    LogWarn(std::to_string(units_without_masks.size()) +
            " description file(s) list no mask (first: " + units_without_masks.front() +
            "): fungraph scores them as failed queries; the official Task 2 script stops on a "
            "description without a mask");
  return {{"units_written", units},
          {"masks_written", masks},
          {"object_masks_written", object_masks},
          {"descriptions_without_answer", without_answer},
          {"units_without_masks", units_without_masks},
          {"warnings", warnings},
          {"out_dir", job.out_dir.string()}};
}

nlohmann::json RunValidateJob(const ValidateJob& job) {
  if (job.pred_dir.empty()) Usage("--pred is required");
  if (job.gt_dir.empty() == job.scenes_root.empty()) Usage("give exactly one of --gt and --scenes");
  if (job.task != 1 && job.task != 2) Usage("--task must be 1 or 2", std::to_string(job.task));
  if (!job.out_json.empty()) CheckOutput(job.out_json, job.overwrite);
  if (!fs::is_directory(job.pred_dir))
    ThrowMissingInput(job.pred_dir, "expected a submission folder");
  const GtEncoding enc = job.task == 1 ? GtEncoding::kTask1 : GtEncoding::kTask2;
  std::vector<std::string> names;
  std::vector<size_t> counts;
  if (!job.gt_dir.empty()) {
    for (const auto& u : ListGtUnits(job.gt_dir)) {
      const std::string visit = u.substr(0, u.find('_'));
      if (!job.visits.empty() &&
          std::find(job.visits.begin(), job.visits.end(), visit) == job.visits.end())
        continue;
      names.push_back(u);
      counts.push_back(ReadGtFile(job.gt_dir / (u + ".txt")).size());
    }
  } else {
    std::vector<std::string> visits = job.visits;
    if (visits.empty()) {
      if (!fs::is_directory(job.scenes_root))
        ThrowMissingInput(job.scenes_root, "expected a scenes root folder");
      for (const auto& e : fs::directory_iterator(job.scenes_root)) {
        const std::string v = e.path().filename().string();
        if (io::IsDirectoryEntry(e) && fs::is_regular_file(e.path() / (v + "_laser_scan.ply")))
          visits.push_back(v);
      }
      std::sort(visits.begin(), visits.end());
    }
    for (const auto& v : visits) {
      const fs::path scan = job.scenes_root / v / (v + "_laser_scan.ply");
      if (!fs::is_regular_file(scan))
        ThrowMissingInput(scan, "the laser scan gives the vertex count");
      const size_t n = io::ReadPlyVertexCount(scan);
      if (enc == GtEncoding::kTask1) {
        names.push_back(v);
        counts.push_back(n);
        continue;
      }
      for (const auto& t : ReadVisitDescriptions(job.scenes_root, v).descriptions) {
        names.push_back(v + "_" + t.desc_id);
        counts.push_back(n);
      }
    }
  }
  if (names.empty())
    ThrowBadInput(job.gt_dir.empty() ? job.scenes_root : job.gt_dir, "no unit expected");
  nlohmann::json j = {{"format", "fungraph-eval"},
                      {"version", 1},
                      {"kind", "validate"},
                      {"task", job.task},
                      {"units_expected", names.size()}};
  std::vector<std::string> missing, empty, without_masks;
  std::vector<std::string> official_errors, strict_problems;
  ReadReport official;
  try {
    const auto reads =
        ReadPredictionFiles(job.pred_dir, names, counts, enc, ReadOptions{}, official);
    for (size_t i = 0; i < reads.size(); ++i) {
      if (reads[i].missing)
        missing.push_back(names[i]);
      else if (reads[i].empty)
        empty.push_back(names[i]);
      else if (enc == GtEncoding::kTask2 &&
               std::none_of(reads[i].predictions.begin(), reads[i].predictions.end(),
                            [](const PredictionMask& p) { return !p.vertex_indices.empty(); }))
        without_masks.push_back(names[i]);
    }
  } catch (const Error& e) {
    official_errors.push_back(e.what());
  }
  ReadReport strict;
  try {
    ReadPredictionFiles(job.pred_dir, names, counts, enc, ReadOptions{true}, strict);
  } catch (const Error& e) {
    strict_problems.push_back(e.what());
  }
  // What the folder holds: expected listings at the root, masks under predicted_masks/.
  std::set<std::string> expected;
  for (const auto& n : names) expected.insert(n + ".txt");
  std::vector<std::string> unexpected;
  uintmax_t bytes = 0;
  size_t files = 0;
  for (const auto& e : fs::recursive_directory_iterator(job.pred_dir)) {
    const fs::path rel = fs::relative(e.path(), job.pred_dir);
    if (e.is_symlink()) unexpected.push_back(rel.string() + " (symlink)");
    if (io::IsRegularFileEntry(e)) {
      ++files;
      bytes += e.file_size();
    }
    const auto first = *rel.begin();
    const bool top = std::distance(rel.begin(), rel.end()) == 1;
    if (top && io::IsRegularFileEntry(e) && expected.count(rel.string())) continue;
    if (first == "predicted_masks" &&
        (top || (io::IsRegularFileEntry(e) && rel.extension() == ".txt" &&
                 std::distance(rel.begin(), rel.end()) == 2)))
      continue;
    if (!e.is_symlink()) unexpected.push_back(rel.string());
  }
  const bool official_would_score =
      official_errors.empty() && missing.empty() && empty.empty() && without_masks.empty();
  j["missing_prediction_files"] = missing;
  j["empty_prediction_files"] = empty;
  j["task2_units_without_masks"] = without_masks;
  j["official_errors"] = official_errors;
  j["read_report"] = ReportJson(official);
  j["strict_problems"] = strict_problems;
  j["strict_ok"] = strict_problems.empty();
  j["unexpected_entries"] = unexpected;
  j["files"] = files;
  j["bytes"] = bytes;
  j["official_would_score"] = official_would_score;
  j["ok"] = official_would_score && unexpected.empty();
  if (!job.out_json.empty()) io::WriteJsonAtomically(job.out_json, j);
  return j;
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
