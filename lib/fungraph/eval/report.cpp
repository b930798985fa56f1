#include "fungraph/eval/report.h"

#include <cmath>
#include <cstdio>
#include <sstream>

namespace fungraph::eval {
namespace {

nlohmann::json Num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }

std::string Pct(double v) {
  if (!std::isfinite(v)) return "-";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f", 100.0 * v);
  return buf;
}

std::string Full(double v) {
  if (!std::isfinite(v)) return "";
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::string LatexEscape(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '_' || c == '&' || c == '%' || c == '#') out += '\\';
    out += c;
  }
  return out;
}

std::string TaskName(const SegmentationResult& r) {
  return r.encoding == GtEncoding::kTask1 ? "functionality_segmentation" : "affordance_grounding";
}

}  // namespace

nlohmann::json SegmentationToJson(const SegmentationResult& r) {
  nlohmann::json j;
  j["task"] = TaskName(r);
  j["class_set"] = ClassSetName(r.class_set);
  const auto th = IouThresholds();
  j["iou_thresholds"] = {{"ap", std::vector<double>(th.begin(), th.begin() + kNumApThresholds)},
                         {"ap50", th[0]},
                         {"ap25", th[kIdx25]},
                         {"ap10", th[kIdx10]}};
  j["average"] = {
      {"ap", Num(r.ap)}, {"ap50", Num(r.ap50)}, {"ap25", Num(r.ap25)}, {"ap10", Num(r.ap10)}};
  nlohmann::json classes = nlohmann::json::array();
  size_t with_gt = 0;
  for (const auto& c : r.classes) {
    nlohmann::json per = nlohmann::json::array();
    for (double v : c.ap_at) per.push_back(Num(v));
    classes.push_back({{"class_id", c.class_id},
                       {"name", c.name},
                       {"has_gt", c.has_gt},
                       {"ap", Num(c.ap)},
                       {"ap50", Num(c.ap50)},
                       {"ap25", Num(c.ap25)},
                       {"ap10", Num(c.ap10)},
                       {"ap_per_threshold", per},
                       {"gt_instances", c.num_gt_instances},
                       {"predictions", c.num_predictions},
                       {"predictions_ignored_empty", c.num_predictions_dropped}});
    with_gt += c.has_gt;
  }
  j["classes"] = classes;
  j["counts"] = {{"units", r.num_units},
                 {"units_without_predictions", r.num_units_without_predictions},
                 {"classes_with_gt", with_gt},
                 {"gt_instances", r.num_gt_instances},
                 {"predictions", r.num_predictions},
                 {"predictions_ignored_empty", r.num_predictions_dropped},
                 {"vertices", r.num_vertices},
                 {"excluded_vertices", r.num_excluded_vertices},
                 {"gt_instances_dropped_class_set", r.num_gt_instances_dropped_class_set},
                 {"predictions_dropped_class_set", r.num_predictions_dropped_class_set},
                 {"units_dropped_class_set", r.num_units_dropped_class_set}};
  j["units_dropped_class_set"] = r.units_dropped_class_set;
  return j;
}

std::string SegmentationMarkdown(const SegmentationResult& r) {
  std::ostringstream o;
  o << "| class | AP | AP50 | AP25 | AP10 | GT | pred |\n|---|---:|---:|---:|---:|---:|---:|\n";
  for (const auto& c : r.classes)
    o << "| " << c.name << " | " << Pct(c.ap) << " | " << Pct(c.ap50) << " | " << Pct(c.ap25)
      << " | " << Pct(c.ap10) << " | " << c.num_gt_instances << " | " << c.num_predictions
      << " |\n";
  o << "| **average** | **" << Pct(r.ap) << "** | **" << Pct(r.ap50) << "** | **" << Pct(r.ap25)
    << "** | **" << Pct(r.ap10) << "** | " << r.num_gt_instances << " | " << r.num_predictions
    << " |\n";
  o << "\nPercent. AP = mean over IoU 0.50:0.05:0.90; averages over classes with GT ('-': no "
       "GT).\n";
  if (r.class_set != ClassSet::kAll)
    o << "Class set " << ClassSetName(r.class_set) << " (without plug_in and unplug): dropped "
      << r.num_gt_instances_dropped_class_set << " GT instances, "
      << r.num_predictions_dropped_class_set << " predictions, " << r.num_units_dropped_class_set
      << " units.\n";
  return o.str();
}

std::string SegmentationLatex(const SegmentationResult& r) {
  std::ostringstream o;
  o << "% fungraph-eval " << TaskName(r) << " (percent; '-' = no GT; classes "
    << ClassSetName(r.class_set) << ")\n";
  o << "\\begin{tabular}{l" << std::string(r.classes.size() + 1, 'c') << "}\n\\toprule\n";
  o << "Metric";
  for (const auto& c : r.classes) o << " & " << LatexEscape(c.name);
  o << " & Average \\\\\n\\midrule\n";
  const std::pair<const char*, double ClassScores::*> rows[] = {{"AP", &ClassScores::ap},
                                                                {"AP$_{50}$", &ClassScores::ap50},
                                                                {"AP$_{25}$", &ClassScores::ap25},
                                                                {"AP$_{10}$", &ClassScores::ap10}};
  const double avg[] = {r.ap, r.ap50, r.ap25, r.ap10};
  for (size_t i = 0; i < 4; ++i) {
    o << rows[i].first;
    for (const auto& c : r.classes) o << " & " << Pct(c.*(rows[i].second));
    o << " & " << Pct(avg[i]) << " \\\\\n";
  }
  o << "\\bottomrule\n\\end{tabular}\n";
  return o.str();
}

std::string SegmentationCsv(const SegmentationResult& r) {
  std::ostringstream o;
  o << "class,class_id,ap,ap50,ap25,ap10,gt_instances,predictions,predictions_ignored_empty\n";
  for (const auto& c : r.classes)
    o << c.name << "," << c.class_id << "," << Full(c.ap) << "," << Full(c.ap50) << ","
      << Full(c.ap25) << "," << Full(c.ap10) << "," << c.num_gt_instances << ","
      << c.num_predictions << "," << c.num_predictions_dropped << "\n";
  o << "average,," << Full(r.ap) << "," << Full(r.ap50) << "," << Full(r.ap25) << ","
    << Full(r.ap10) << "," << r.num_gt_instances << "," << r.num_predictions << ","
    << r.num_predictions_dropped << "\n";
  return o.str();
}

nlohmann::json GroundingSuccessToJson(const GroundingSuccessResult& r) {
  auto rate = [](const GroundingRate& g) {
    return nlohmann::json{{"visit_id", g.visit_id},       {"queries", g.num_queries},
                          {"success25", g.num_success25}, {"success_any", g.num_success_any},
                          {"ap25", Num(g.rate25)},        {"ap_gt0", Num(g.rate_any)}};
  };
  nlohmann::json j;
  j["task"] = "grounding_success";
  j["success_iou"] = r.success_iou;
  j["total"] = rate(r.total);
  j["scenes"] = nlohmann::json::array();
  for (const auto& s : r.scenes) j["scenes"].push_back(rate(s));
  j["queries"] = nlohmann::json::array();
  for (const auto& q : r.queries)
    j["queries"].push_back({{"visit_id", q.visit_id},
                            {"desc_id", q.desc_id},
                            {"description", q.text},
                            {"iou", q.iou},
                            {"success25", q.success25},
                            {"success_any", q.success_any},
                            {"gt_vertices", q.num_gt},
                            {"predicted_vertices", q.num_predicted},
                            {"intersection", q.num_intersection},
                            {"prediction_missing", q.prediction_missing}});
  return j;
}

std::string GroundingSuccessMarkdown(const GroundingSuccessResult& r) {
  std::ostringstream o;
  o << "| scene | queries | AP25 | AP>0 |\n|---|---:|---:|---:|\n";
  for (const auto& s : r.scenes)
    o << "| " << s.visit_id << " | " << s.num_queries << " | " << Pct(s.rate25) << " | "
      << Pct(s.rate_any) << " |\n";
  o << "| **total** | " << r.total.num_queries << " | **" << Pct(r.total.rate25) << "** | **"
    << Pct(r.total.rate_any) << "** |\n";
  o << "\nPercent of queries with IoU >= " << r.success_iou << " (AP25) and IoU > 0 (AP>0).\n";
  return o.str();
}

std::string GroundingSuccessLatex(const GroundingSuccessResult& r) {
  std::ostringstream o;
  o << "\\begin{tabular}{lccc}\n\\toprule\nScene & Queries & AP$_{25}$ & AP$_{>0}$ "
       "\\\\\n\\midrule\n";
  for (const auto& s : r.scenes)
    o << LatexEscape(s.visit_id) << " & " << s.num_queries << " & " << Pct(s.rate25) << " & "
      << Pct(s.rate_any) << " \\\\\n";
  o << "\\midrule\nTotal & " << r.total.num_queries << " & " << Pct(r.total.rate25) << " & "
    << Pct(r.total.rate_any) << " \\\\\n\\bottomrule\n\\end{tabular}\n";
  return o.str();
}

std::string GroundingSuccessCsv(const GroundingSuccessResult& r) {
  std::ostringstream o;
  o << "visit_id,queries,success25,success_any,ap25,ap_gt0\n";
  for (const auto& x : r.scenes) {
    o << x.visit_id << "," << x.num_queries << "," << x.num_success25 << "," << x.num_success_any
      << "," << Full(x.rate25) << "," << Full(x.rate_any) << "\n";
  }
  o << "total," << r.total.num_queries << "," << r.total.num_success25 << ","
    << r.total.num_success_any << "," << Full(r.total.rate25) << "," << Full(r.total.rate_any)
    << "\n";
  return o.str();
}

nlohmann::json CocoToJson(const CocoEvalResult& r) {
  nlohmann::json j;
  j["task"] = "coco_bbox";
  j["map"] = r.map;
  j["map50"] = r.map50;
  j["map75"] = r.map75;
  j["map_small"] = r.map_small;
  j["map_medium"] = r.map_medium;
  j["map_large"] = r.map_large;
  j["ar1"] = r.ar1;
  j["ar10"] = r.ar10;
  j["ar100"] = r.ar100;
  j["ar_small"] = r.ar_small;
  j["ar_medium"] = r.ar_medium;
  j["ar_large"] = r.ar_large;
  j["categories"] = nlohmann::json::array();
  for (const auto& c : r.categories)
    j["categories"].push_back({{"id", c.id},
                               {"name", c.name},
                               {"ap", c.ap},
                               {"ap50", c.ap50},
                               {"gt", c.num_gt},
                               {"detections", c.num_detections}});
  j["counts"] = {{"images", r.num_images},
                 {"gt", r.num_gt},
                 {"detections", r.num_detections},
                 {"detections_unknown_category", r.num_detections_unknown_category}};
  return j;
}

std::string CocoMarkdown(const CocoEvalResult& r) {
  std::ostringstream o;
  o << "| category | mAP50:95 | mAP50 | GT | detections |\n|---|---:|---:|---:|---:|\n";
  auto pct = [](double v) { return v < 0 ? std::string("-") : Pct(v); };
  for (const auto& c : r.categories)
    o << "| " << c.name << " | " << pct(c.ap) << " | " << pct(c.ap50) << " | " << c.num_gt << " | "
      << c.num_detections << " |\n";
  o << "| **all** | **" << pct(r.map) << "** | **" << pct(r.map50) << "** | " << r.num_gt << " | "
    << r.num_detections << " |\n";
  return o.str();
}

}  // namespace fungraph::eval
