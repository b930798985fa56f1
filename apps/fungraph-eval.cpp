// fungraph-eval: SceneFun3D Task 1 / Task 2 AP exactly as the official toolkit, FunGraph's AP10
// and per-query grounding success, COCO bbox mAP, and export of official submission folders.
// Flags and outputs: docs/cli/eval.md. All work is in lib/fungraph/eval/commands.h.

#include <iostream>

#include "app_common.h"
#include "fungraph/core/logging.h"
#include "fungraph/eval/commands.h"

namespace fe = fungraph::eval;

int main(int argc, char** argv) {
  CLI::App app{
      "fungraph-eval: SceneFun3D scoring (Task 1/2 AP, AP10, grounding success), COCO mAP, "
      "submission export"};
  app.require_subcommand(1);
  app.fallthrough();
  fungraph::app::CommonFlags common;
  fungraph::app::AddCommonFlags(app, common);

  fe::SegmentationJob seg;
  std::string seg_classes = "all", queries_classes = "all";
  auto add_seg = [&](CLI::App* sub) {
    sub->add_option("--classes", seg_classes,
                    "all (official nine classes) or paper7 (the paper's seven: no plug_in/unplug)")
        ->capture_default_str();
    sub->add_option("--gt", seg.gt_dir, "official GT folder (<unit>.txt, one id per scan vertex)");
    sub->add_option("--scenes", seg.scenes_root,
                    "SceneFun3D root: GT built from annotations.json (+ laser scans)");
    sub->add_option("--pred", seg.pred_dir, "official submission folder");
    sub->add_option("--visits", seg.visits, "only these visit ids");
    sub->add_option("--out", seg.out_json, "result JSON (.md/.tex/.csv written beside it)")
        ->required();
    sub->add_flag("--overwrite", seg.overwrite, "replace existing outputs");
    sub->add_flag("--strict", seg.strict,
                  "lint: the canonical submission format only; list every problem, then exit 3 "
                  "(default: read it as the official scripts do)");
  };
  auto* seg_cmd = app.add_subcommand("seg", "Task 1 functionality segmentation AP/AP50/AP25/AP10");
  add_seg(seg_cmd);
  seg_cmd->add_option("--graphs", seg.graphs_dir,
                      "scene graphs <DIR>/<visit>/graph.json instead of --pred (needs --scenes)");
  auto* ground_cmd =
      app.add_subcommand("ground", "Task 2 affordance grounding AP/AP50/AP25 (pooled)");
  add_seg(ground_cmd);

  fe::QueriesJob queries;
  auto* q_cmd = app.add_subcommand("queries", "per-query grounding success (paper Table IV)");
  q_cmd->add_option("--scenes", queries.scenes_root, "SceneFun3D root")->required();
  q_cmd->add_option("--pred", queries.pred_dir, "Task 2 submission folder")->required();
  q_cmd->add_option("--visits", queries.visits, "only these visit ids");
  q_cmd->add_option("--success-iou", queries.success_iou, "IoU for success (>=)")
      ->check(fungraph::app::NumberIn(0, 1))
      ->capture_default_str();
  q_cmd
      ->add_option("--classes", queries_classes,
                   "all, or paper7 (drop tasks with plug_in/unplug annotations, as the paper)")
      ->capture_default_str();
  q_cmd->add_option("--out", queries.out_json, "result JSON")->required();
  q_cmd->add_flag("--overwrite", queries.overwrite, "replace existing outputs");
  q_cmd->add_flag("--strict", queries.strict,
                  "lint: the canonical submission format only; list every problem, then exit 3");

  fe::CocoJob coco;
  auto* c_cmd = app.add_subcommand("coco", "COCO bbox mAP50:95 / mAP50 as pycocotools");
  c_cmd->add_option("--gt", coco.gt_json, "COCO dataset JSON")->required();
  c_cmd->add_option("--results", coco.results_json, "detection results JSON (flat list)")
      ->required();
  c_cmd->add_option("--out", coco.out_json, "result JSON")->required();
  c_cmd->add_flag("--overwrite", coco.overwrite, "replace existing outputs");

  fe::ExportJob exp;
  auto* e_cmd =
      app.add_subcommand("export", "write an official Task 1 (or Task 2) submission folder");
  e_cmd->add_option("--graphs", exp.graphs_dir, "scene graphs <DIR>/<visit>/graph.json")
      ->required();
  e_cmd->add_option("--scenes", exp.scenes_root, "SceneFun3D root (laser scans)")->required();
  e_cmd->add_option(
      "--grounding", exp.grounding_json,
      "Task 2: fungraph-query answers file or folder, or JSON {visit: {desc_id: [node ids]}}; "
      "omit for Task 1");
  e_cmd->add_option("--visits", exp.visits, "only these visit ids");
  e_cmd->add_option("--out", exp.out_dir, "submission folder")->required();
  e_cmd->add_flag("--overwrite", exp.overwrite, "replace a non-empty output folder");

  fe::ValidateJob val;
  auto* v_cmd = app.add_subcommand(
      "validate", "pre-upload check of a submission folder (exit 3 if it would not be scored)");
  v_cmd->add_option("--pred", val.pred_dir, "submission folder")->required();
  v_cmd->add_option("--gt", val.gt_dir, "official GT folder (expected units and lengths)");
  v_cmd->add_option("--scenes", val.scenes_root,
                    "SceneFun3D root: scans (+ descriptions for Task 2; annot_id not needed)");
  v_cmd->add_option("--task", val.task, "1 or 2")
      ->check(fungraph::app::CountIn(1, 2))
      ->capture_default_str();
  v_cmd->add_option("--visits", val.visits, "only these visit ids");
  v_cmd->add_option("--out", val.out_json, "report JSON (optional)");
  v_cmd->add_flag("--overwrite", val.overwrite, "replace an existing report");

  fe::LinksJob links;
  auto* l_cmd = app.add_subcommand(
      "links", "parent links of built graphs against synthetic ground truth (build check)");
  l_cmd->add_option("--scenes", links.scenes_root, "data root of synthetic scenes")->required();
  l_cmd->add_option("--graphs", links.graphs_dir, "scene graphs <DIR>/<visit>/graph.json")
      ->required();
  l_cmd->add_option("--visits", links.visits, "only these visit ids");
  l_cmd
      ->add_option("--min-element-iou", links.links.min_element_iou,
                   "IoU an element node needs to match a GT element")
      ->check(fungraph::app::NumberIn(0, 1))
      ->capture_default_str();
  l_cmd
      ->add_option("--min-object-share", links.links.min_object_share,
                   "share of an object node's vertices its GT object must own")
      ->check(fungraph::app::NumberIn(0, 1))
      ->capture_default_str();
  l_cmd->add_option("--out", links.out_json, "result JSON (.md beside it)")->required();
  l_cmd->add_flag("--overwrite", links.overwrite, "replace existing outputs");

  return fungraph::app::Run(app, argc, argv, [&] {
    fungraph::Config config = fungraph::app::LoadConfig(common);
    const auto threads = fungraph::app::LimitThreads(common.threads);
    const auto association = config.Get(fe::ScanAssociationOptions::Table());
    config.CheckOverridesConsumed();
    const std::string out_flag = seg_cmd->parsed() || ground_cmd->parsed() ? seg.out_json.string()
                                 : q_cmd->parsed() ? queries.out_json.string()
                                 : v_cmd->parsed() ? val.out_json.string()
                                 : l_cmd->parsed() ? links.out_json.string()
                                 : c_cmd->parsed() ? coco.out_json.string()
                                                   : exp.out_dir.string();
    std::unique_ptr<fungraph::io::OutputLock> lock;
    if (!out_flag.empty()) lock = fungraph::app::LockOutput(out_flag, argc, argv);
    std::filesystem::path out;
    nlohmann::json inputs;
    if (seg_cmd->parsed() || ground_cmd->parsed()) {
      seg.encoding = seg_cmd->parsed() ? fe::GtEncoding::kTask1 : fe::GtEncoding::kTask2;
      seg.association = association;
      seg.classes = fe::ParseClassSet(seg_classes);
      const auto j = fe::RunSegmentationJob(seg);
      out = seg.out_json;
      inputs = j["inputs"];
      std::cout << "ap " << j["average"]["ap"] << "  ap50 " << j["average"]["ap50"] << "  ap25 "
                << j["average"]["ap25"] << "  ap10 " << j["average"]["ap10"] << "  (classes "
                << j["class_set"].get<std::string>() << ")\n";
    } else if (q_cmd->parsed()) {
      queries.classes = fe::ParseClassSet(queries_classes);
      const auto j = fe::RunQueriesJob(queries);
      out = queries.out_json;
      inputs = j["inputs"];
      std::cout << "queries " << j["total"]["queries"] << "  ap25 " << j["total"]["ap25"]
                << "  ap>0 " << j["total"]["ap_gt0"];
      if (queries.classes != fe::ClassSet::kAll)
        std::cout << "  (dropped " << j["queries_dropped_class_set"] << " plug_in/unplug tasks)";
      std::cout << "\n";
    } else if (v_cmd->parsed()) {
      const auto j = fe::RunValidateJob(val);
      std::cout << "units " << j["units_expected"] << "  files " << j["files"] << "  bytes "
                << j["bytes"] << "  missing " << j["missing_prediction_files"].size()
                << "  unexpected " << j["unexpected_entries"].size() << "  leniencies "
                << j["read_report"]["leniencies"].size() << "\n"
                << "official scripts would score it: "
                << (j["official_would_score"].get<bool>() ? "yes" : "no")
                << "  strict: " << (j["strict_ok"].get<bool>() ? "clean" : "problems") << "\n";
      for (const auto& m : j["strict_problems"])
        std::cout << "strict: " << m.get<std::string>() << "\n";
      for (const auto& m : j["official_errors"])
        std::cout << "error: " << m.get<std::string>() << "\n";
      for (const auto& m : j["unexpected_entries"])
        std::cout << "unexpected: " << m.get<std::string>() << "\n";
      for (const auto& m : j["missing_prediction_files"])
        std::cout << "missing: " << m.get<std::string>() << ".txt\n";
      if (!j["ok"].get<bool>())
        throw fungraph::Error(fungraph::ErrorKind::kBadInput, val.pred_dir.string(),
                              "the submission would not be scored as it is (see above)");
      return;
    } else if (l_cmd->parsed()) {
      links.association = association;
      const auto j = fe::RunLinksJob(links);
      out = links.out_json;
      inputs = j["inputs"];
      const auto& t = j["total"];
      std::cout << "elements " << t["elements_total"] << "  matched " << t["elements_matched"]
                << "  parent detected " << t["parent_detected"] << "  linked "
                << t["linked_with_parent_detected"] << "\n";
    } else if (c_cmd->parsed()) {
      const auto j = fe::RunCocoJob(coco);
      out = coco.out_json;
      inputs = j["inputs"];
      std::cout << "mAP50:95 " << j["map"] << "  mAP50 " << j["map50"] << "\n";
    } else {
      exp.association = association;
      const auto j = fe::RunExportJob(exp);
      std::cout << "wrote " << j["units_written"] << " prediction files, " << j["masks_written"]
                << " masks to " << exp.out_dir.string() << "\n";
      // Beside the folder, not inside: the leaderboard accepts no extra files in a submission.
      std::filesystem::path used = exp.out_dir.lexically_normal();
      if (used.filename().empty()) used = used.parent_path();
      used += ".config_used.json";
      fungraph::app::WriteConfigUsed(used, config, argc, argv, j);
      return;
    }
    std::filesystem::path used = out;
    used.replace_filename(out.stem().string() + ".config_used.json");
    fungraph::app::WriteConfigUsed(used, config, argc, argv, inputs);
  });
}
