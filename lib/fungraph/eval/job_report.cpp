#include "fungraph/eval/job_report.h"

#include <cstdio>

#include "fungraph/eval/report.h"
#include "fungraph/io/files.h"

namespace fs = std::filesystem;

namespace fungraph::eval {
namespace {

fs::path WithExt(const fs::path& json, const std::string& ext) {
  fs::path p = json;
  p.replace_extension(ext);
  return p;
}

nlohmann::json ParentLinkJson(const ParentLinkResult& r) {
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

std::string LinksTotalsTable(const LinksJobResult& r) {
  std::string md =
      "| visit | GT elements | matched | parent detected | linked | orphan | wrong parent |\n"
      "|---|---|---|---|---|---|---|\n";
  for (const auto& [visit, v] : r.per_visit)
    md += "| " + visit + " | " + std::to_string(v.elements_total) + " | " +
          std::to_string(v.elements_matched) + " | " + std::to_string(v.parent_detected) + " | " +
          std::to_string(v.linked_with_parent_detected) + " | " +
          std::to_string(v.orphan_with_parent_detected) + " | " +
          std::to_string(v.wrong_with_parent_detected) + " |\n";
  md += "\n(linked / orphan / wrong parent: among matched elements whose parent was detected)\n";
  return md;
}

std::string LinksElementTable(const std::string& visit, const ParentLinkResult& v) {
  std::string md = "\n## " + visit +
                   "\n\n| element | GT parent | node | IoU | parent node (GT) | status |\n"
                   "|---|---|---|---|---|---|\n";
  for (const auto& e : v.elements) {
    char iou[16];
    std::snprintf(iou, sizeof iou, "%.2f", e.element_iou);
    md += "| " + e.name + " | " + e.gt_parent + (e.gt_parent_detected ? "" : " (not detected)") +
          " | " + e.element_node + " | " + iou + " | " + e.parent_node + " (" + e.parent_node_gt +
          ") | " + LinkStatusName(e.status) + " |\n";
  }
  return md;
}

}  // namespace

nlohmann::json ReadReportJson(const ReadReport& r) {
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

nlohmann::json ToJson(const SegmentationJob& job, const SegmentationJobResult& r) {
  nlohmann::json j = SegmentationToJson(r.scores);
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
  j["read_report"] = ReadReportJson(r.read_report);
  j["units"] = r.units;
  return j;
}

nlohmann::json ToJson(const QueriesJob& job, const QueriesJobResult& r) {
  nlohmann::json j = GroundingSuccessToJson(r.scores);
  j["format"] = "fungraph-eval";
  j["version"] = 1;
  j["class_set"] = ClassSetName(job.classes);
  j["queries_dropped_class_set"] = r.read_report.units_dropped_class_set.size();
  j["dropped_queries"] = r.read_report.units_dropped_class_set;
  j["options"] = {{"classes", ClassSetName(job.classes)},
                  {"success_iou", job.success_iou},
                  {"strict", job.strict}};
  j["inputs"] = {{"scenes_root", job.scenes_root.string()},
                 {"pred_dir", job.pred_dir.string()},
                 {"visits", job.visits}};
  j["read_report"] = ReadReportJson(r.read_report);
  return j;
}

nlohmann::json ToJson(const CocoJob& job, const CocoEvalResult& r) {
  nlohmann::json j = CocoToJson(r);
  j["format"] = "fungraph-eval";
  j["version"] = 1;
  j["inputs"] = {{"gt", job.gt_json.string()}, {"results", job.results_json.string()}};
  return j;
}

nlohmann::json ToJson(const ExportResult& r) {
  return {{"units_written", r.units_written},
          {"masks_written", r.masks_written},
          {"object_masks_written", r.object_masks_written},
          {"descriptions_without_answer", r.descriptions_without_answer},
          {"units_without_masks", r.units_without_masks},
          {"warnings", r.warnings},
          {"out_dir", r.out_dir.string()}};
}

nlohmann::json ToJson(const ValidateResult& r) {
  return {{"format", "fungraph-eval"},
          {"version", 1},
          {"kind", "validate"},
          {"task", r.task},
          {"units_expected", r.units_expected},
          {"missing_prediction_files", r.missing_prediction_files},
          {"empty_prediction_files", r.empty_prediction_files},
          {"task2_units_without_masks", r.task2_units_without_masks},
          {"official_errors", r.official_errors},
          {"read_report", ReadReportJson(r.read_report)},
          {"strict_problems", r.strict_problems},
          {"strict_ok", r.strict_ok()},
          {"unexpected_entries", r.unexpected_entries},
          {"files", r.files},
          {"bytes", r.bytes},
          {"official_would_score", r.official_would_score},
          {"ok", r.ok()}};
}

nlohmann::json ToJson(const LinksJob& job, const LinksJobResult& r) {
  nlohmann::json per_visit = nlohmann::json::object();
  for (const auto& [visit, v] : r.per_visit) per_visit[visit] = ParentLinkJson(v);
  return {{"format", "fungraph-eval"},
          {"version", 1},
          {"kind", "parent_links"},
          {"inputs",
           {{"scenes_root", job.scenes_root.string()},
            {"graphs_dir", job.graphs_dir.string()},
            {"visits", r.visits}}},
          {"options",
           {{"scan_association", job.association.Table().ToJson(job.association)},
            {"min_element_iou", job.links.min_element_iou},
            {"min_object_share", job.links.min_object_share}}},
          {"total",
           {{"elements_total", r.elements_total},
            {"elements_matched", r.elements_matched},
            {"parent_detected", r.parent_detected},
            {"linked_with_parent_detected", r.linked_with_parent_detected}}},
          {"visits", per_visit}};
}

std::string QueriesMarkdown(const QueriesJob& job, const QueriesJobResult& r) {
  std::string md = GroundingSuccessMarkdown(r.scores);
  if (job.classes != ClassSet::kAll)
    md += "Class set " + ClassSetName(job.classes) + ": " +
          std::to_string(r.read_report.units_dropped_class_set.size()) +
          " queries with plug_in / unplug annotations left out.\n";
  return md;
}

std::string LinksMarkdown(const LinksJobResult& r) {
  std::string md = LinksTotalsTable(r);
  for (const auto& [visit, v] : r.per_visit) md += LinksElementTable(visit, v);
  return md;
}

void WriteSegmentationFiles(const SegmentationJob& job, const SegmentationJobResult& r) {
  io::WriteJsonAtomically(job.out_json, ToJson(job, r));
  io::WriteTextAtomically(WithExt(job.out_json, ".md"), SegmentationMarkdown(r.scores));
  io::WriteTextAtomically(WithExt(job.out_json, ".tex"), SegmentationLatex(r.scores));
  io::WriteTextAtomically(WithExt(job.out_json, ".csv"), SegmentationCsv(r.scores));
}

void WriteQueriesFiles(const QueriesJob& job, const QueriesJobResult& r) {
  io::WriteJsonAtomically(job.out_json, ToJson(job, r));
  io::WriteTextAtomically(WithExt(job.out_json, ".md"), QueriesMarkdown(job, r));
  io::WriteTextAtomically(WithExt(job.out_json, ".tex"), GroundingSuccessLatex(r.scores));
  io::WriteTextAtomically(WithExt(job.out_json, ".csv"), GroundingSuccessCsv(r.scores));
}

void WriteCocoFiles(const CocoJob& job, const CocoEvalResult& r) {
  io::WriteJsonAtomically(job.out_json, ToJson(job, r));
  io::WriteTextAtomically(WithExt(job.out_json, ".md"), CocoMarkdown(r));
}

void WriteLinksFiles(const LinksJob& job, const LinksJobResult& r) {
  io::WriteJsonAtomically(job.out_json, ToJson(job, r));
  io::WriteTextAtomically(WithExt(job.out_json, ".md"), LinksMarkdown(r));
}

}  // namespace fungraph::eval
