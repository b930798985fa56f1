// Class sets: the official nine classes (kAll) and the FunGraph paper's seven (kPaper7: plug_in
// and unplug dropped with their annotations). Hand-computed on a tiny scene where dropping the
// plug_in annotation changes every average: Task 1 AP, Task 2 AP and per-query success.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>

#include "fungraph/core/error.h"
#include "fungraph/eval/commands.h"
#include "fungraph/eval/job_report.h"
#include "fungraph/eval/scenes_io.h"
#include "fungraph/eval/segmentation_ap.h"
#include "fungraph/eval/submission_io.h"
#include "fungraph/io/files.h"
#include "fungraph/io/ply.h"
#include "fungraph/io/scenefun3d_json.h"
#include "support/test_support.h"

namespace fungraph::eval {
namespace {

namespace fs = std::filesystem;
using fungraph::testing::TempDir;
using fungraph::testing::WriteText;

using fungraph::testing::CatchError;

TEST(ClassSet, ParsesAndNames) {
  EXPECT_EQ(ParseClassSet("all"), ClassSet::kAll);
  EXPECT_EQ(ParseClassSet("paper7"), ClassSet::kPaper7);
  EXPECT_EQ(ClassSetName(ClassSet::kAll), "all");
  EXPECT_EQ(ClassSetName(ClassSet::kPaper7), "paper7");
  const auto e = CatchError([] { ParseClassSet("seven"); });
  EXPECT_EQ(e.kind(), ErrorKind::kUsage);
  const std::string m = e.what();
  EXPECT_NE(m.find("seven"), std::string::npos) << m;
  EXPECT_NE(m.find("paper7"), std::string::npos) << m;
  EXPECT_NE(m.find("all"), std::string::npos) << m;
  EXPECT_TRUE(ClassInSet(7, ClassSet::kPaper7));
  EXPECT_FALSE(ClassInSet(8, ClassSet::kPaper7));
  EXPECT_FALSE(ClassInSet(9, ClassSet::kPaper7));
  EXPECT_TRUE(ClassInSet(9, ClassSet::kAll));
}

PredictionMask Pred(int cls, double conf, uint32_t lo, uint32_t hi) {
  PredictionMask p;
  p.class_id = cls;
  p.confidence = conf;
  for (uint32_t v = lo; v < hi; ++v) p.vertex_indices.push_back(v);
  p.source = "test";
  return p;
}

TEST(ClassSet, Task1DropsPlugInAndUnplugFromGtPredictionsAndAverages) {
  // GT (annotation order): rotate [40,50) k=0, hook_pull [0,10) k=1, plug_in [20,30) k=2.
  EvalUnit u;
  u.name = "v";
  u.gt_ids.assign(100, 0);
  for (uint32_t v = 40; v < 50; ++v) u.gt_ids[v] = 1001;
  for (uint32_t v = 0; v < 10; ++v) u.gt_ids[v] = 4002;
  for (uint32_t v = 20; v < 30; ++v) u.gt_ids[v] = 8003;
  // hook_pull exact, plug_in exact, an unplug prediction on the plug_in region; rotate missed.
  u.predictions = {Pred(4, 0.9, 0, 10), Pred(8, 0.8, 20, 30), Pred(9, 0.7, 20, 30)};
  // All nine: rotate 0, hook_pull 1, plug_in 1 (unplug has no GT) -> mean 2/3.
  const auto all = ScoreSegmentation({u}, GtEncoding::kTask1);
  ASSERT_EQ(all.classes.size(), 9u);
  EXPECT_NEAR(all.ap, 2.0 / 3.0, 1e-15);
  EXPECT_NEAR(all.ap25, 2.0 / 3.0, 1e-15);
  EXPECT_EQ(all.num_gt_instances, 3u);
  EXPECT_EQ(all.num_predictions, 3u);
  EXPECT_EQ(all.num_gt_instances_dropped_class_set, 0u);
  // Seven: rotate 0, hook_pull 1 -> 1/2; one GT and two predictions dropped.
  const auto seven = ScoreSegmentation({u}, GtEncoding::kTask1, ClassSet::kPaper7);
  EXPECT_EQ(seven.class_set, ClassSet::kPaper7);
  ASSERT_EQ(seven.classes.size(), 7u);
  for (int c = 0; c < 7; ++c) EXPECT_EQ(seven.classes[c].class_id, c + 1);
  EXPECT_EQ(seven.classes[6].name, "foot_push");
  EXPECT_DOUBLE_EQ(seven.ap, 0.5);
  EXPECT_DOUBLE_EQ(seven.ap50, 0.5);
  EXPECT_DOUBLE_EQ(seven.ap10, 0.5);
  EXPECT_DOUBLE_EQ(seven.classes[3].ap, 1.0);
  EXPECT_DOUBLE_EQ(seven.classes[0].ap, 0.0);
  EXPECT_EQ(seven.num_gt_instances, 2u);
  EXPECT_EQ(seven.num_predictions, 1u);
  EXPECT_EQ(seven.num_gt_instances_dropped_class_set, 1u);
  EXPECT_EQ(seven.num_predictions_dropped_class_set, 2u);
  // A dropped prediction is still validated.
  u.predictions.push_back(Pred(8, 0.5, 99, 101));
  EXPECT_THROW(ScoreSegmentation({u}, GtEncoding::kTask1, ClassSet::kPaper7), Error);
}

TEST(ClassSet, Task2DropsUnitsNeedingPlugInAndRefusesUnknownLabels) {
  auto unit = [](const std::string& name, std::vector<int> classes) {
    EvalUnit u;
    u.name = name;
    u.gt_ids.assign(100, 0);
    for (size_t i = 0; i < classes.size(); ++i)
      for (uint32_t v = 20 * i; v < 20 * i + 10; ++v) u.gt_ids[v] = static_cast<uint32_t>(i + 1);
    u.annotation_classes_known = true;
    u.annotation_class_ids = std::move(classes);
    return u;
  };
  EvalUnit a = unit("v_a", {4});
  a.predictions = {Pred(1, 0.9, 0, 10)};
  EvalUnit b = unit("v_b", {4, 8});  // needs the plug_in annotation
  b.predictions = {Pred(1, 0.5, 50, 60)};
  // All: 3 GT, TP 0.9, FP 0.5 -> points (P 1/2, R 1/3), (1, 1/3), (1, 0): AP = 1/3.
  const auto all = ScoreSegmentation({a, b}, GtEncoding::kTask2);
  EXPECT_NEAR(all.ap, 1.0 / 3.0, 1e-15);
  EXPECT_EQ(all.num_units, 2u);
  // Seven: unit b dropped -> 1 GT found exactly: AP 1.
  const auto seven = ScoreSegmentation({a, b}, GtEncoding::kTask2, ClassSet::kPaper7);
  EXPECT_DOUBLE_EQ(seven.ap, 1.0);
  ASSERT_EQ(seven.classes.size(), 1u);
  EXPECT_EQ(seven.num_units, 1u);
  EXPECT_EQ(seven.num_units_dropped_class_set, 1u);
  EXPECT_EQ(seven.num_predictions_dropped_class_set, 1u);
  EXPECT_EQ(seven.units_dropped_class_set, std::vector<std::string>{"v_b"});
  // Units from a GT folder do not know their labels: refused, not guessed.
  a.annotation_classes_known = false;
  const auto e = CatchError([&] { ScoreSegmentation({a}, GtEncoding::kTask2, ClassSet::kPaper7); });
  EXPECT_EQ(e.kind(), ErrorKind::kUsage);
  EXPECT_NE(std::string(e.what()).find("build the GT from the scene folders"), std::string::npos)
      << e.what();
  EXPECT_NO_THROW(ScoreSegmentation({a}, GtEncoding::kTask2));
}

// 40 vertices 1 cm apart; h1 hook_pull {0..4}, k1 key_press {10..13}, p1 plug_in {20..23},
// x exclude {30..32}. d1 needs h1 and k1, d2 the plug_in, d3 h1.
void WriteScene(const fs::path& root) {
  const fs::path dir = root / "420683";
  fs::create_directories(dir);
  PointCloud scan;
  for (int i = 0; i < 40; ++i) scan.positions.emplace_back(10.0 + 0.01 * i, -4.0, 90.0);
  io::WritePly(dir / "420683_laser_scan.ply", scan);
  SceneAnnotations a;
  a.visit_id = "420683";
  a.annotations = {{"h1", {0, 1, 2, 3, 4}, Affordance::kHookPull},
                   {"x", {30, 31, 32}, Affordance::kExclude},
                   {"k1", {10, 11, 12, 13}, Affordance::kKeyPress},
                   {"p1", {20, 21, 22, 23}, Affordance::kPlugIn}};
  io::WriteAnnotations(dir / "420683_annotations.json", a);
  io::SceneDescriptions d;
  d.visit_id = "420683";
  d.descriptions = {{"d1", {"h1", "k1"}, "Open the drawer and switch on the light"},
                    {"d2", {"p1"}, "Plug in the lamp"},
                    {"d3", {"h1"}, "Open the drawer"}};
  io::WriteDescriptions(dir / "420683_descriptions.json", d);
}

// Task 1: hook_pull exact (0.8), a tip_push FP on k1 (0.7), plug_in exact (0.6).
// Task 2: d1 -> h1 (0.8), d3 -> h1 (0.8), d2 has no prediction file.
void WriteSubmission(const fs::path& pred) {
  fs::create_directories(pred / "predicted_masks");
  WriteText(pred / "predicted_masks/a.txt", "1 5");
  WriteText(pred / "predicted_masks/c.txt", "11 4");
  WriteText(pred / "predicted_masks/p.txt", "21 4");
  WriteText(
      pred / "420683.txt",
      "predicted_masks/a.txt 4 0.8\npredicted_masks/c.txt 3 0.7\npredicted_masks/p.txt 8 0.6\n");
  WriteText(pred / "420683_d1.txt", "predicted_masks/a.txt 0.8\n");
  WriteText(pred / "420683_d3.txt", "predicted_masks/a.txt 0.8\n");
}

TEST(ClassSet, ScenesTask1Task2AndQueriesByHand) {
  TempDir tmp;
  WriteScene(tmp / "scenes");
  WriteSubmission(tmp / "pred");
  ReadReport report;
  // Task 1 all: key_press 0 (GT, no prediction), hook_pull 1, plug_in 1 -> 2/3; seven: 1/2.
  auto t1 = BuildUnitsFromScenes(tmp / "scenes", {}, GtEncoding::kTask1);
  AttachPredictions(t1, tmp / "pred", GtEncoding::kTask1, report);
  EXPECT_NEAR(ScoreSegmentation(t1, GtEncoding::kTask1).ap, 2.0 / 3.0, 1e-15);
  EXPECT_DOUBLE_EQ(ScoreSegmentation(t1, GtEncoding::kTask1, ClassSet::kPaper7).ap, 0.5);
  // The same from an official GT folder (Task 1 labels are in the ids).
  fs::create_directories(tmp / "gt");
  WriteGtFile(tmp / "gt" / "420683.txt", t1[0].gt_ids);
  ReadReport r2;
  const auto t1_gt = LoadUnitsFromGtDir(tmp / "gt", tmp / "pred", GtEncoding::kTask1, r2);
  EXPECT_DOUBLE_EQ(ScoreSegmentation(t1_gt, GtEncoding::kTask1, ClassSet::kPaper7).ap, 0.5);

  // Task 2 all: 4 GT instances (d1: 2, d2: 1, d3: 1), two TPs at 0.8 -> AP = recall = 1/2.
  // Seven: d2 dropped, 3 GT -> 2/3.
  auto t2 = BuildUnitsFromScenes(tmp / "scenes", {}, GtEncoding::kTask2);
  ASSERT_EQ(t2.size(), 3u);
  EXPECT_TRUE(t2[1].annotation_classes_known);
  EXPECT_EQ(t2[1].annotation_class_ids, std::vector<int>{8});
  AttachPredictions(t2, tmp / "pred", GtEncoding::kTask2, report);
  EXPECT_DOUBLE_EQ(ScoreSegmentation(t2, GtEncoding::kTask2).ap, 0.5);
  const auto t2_seven = ScoreSegmentation(t2, GtEncoding::kTask2, ClassSet::kPaper7);
  EXPECT_NEAR(t2_seven.ap, 2.0 / 3.0, 1e-15);
  EXPECT_EQ(t2_seven.units_dropped_class_set, std::vector<std::string>{"420683_d2"});

  // Per-query success: all: d1 IoU 5/9, d2 failed, d3 1 -> 2/3; seven: d2 dropped -> 1.
  ReadReport q_all, q_seven;
  const auto all = ScoreGroundingSuccess(LoadQueries(tmp / "scenes", {}, tmp / "pred", q_all));
  EXPECT_EQ(all.total.num_queries, 3u);
  EXPECT_NEAR(all.total.rate25, 2.0 / 3.0, 1e-15);
  const auto seven = ScoreGroundingSuccess(
      LoadQueries(tmp / "scenes", {}, tmp / "pred", q_seven, ClassSet::kPaper7));
  EXPECT_EQ(seven.total.num_queries, 2u);
  EXPECT_DOUBLE_EQ(seven.total.rate25, 1.0);
  EXPECT_DOUBLE_EQ(seven.total.rate_any, 1.0);
  EXPECT_EQ(q_seven.units_dropped_class_set, std::vector<std::string>{"420683_d2"});
  EXPECT_TRUE(q_seven.units_without_prediction_file.empty());  // d2 is not read at all
}

TEST(ClassSet, JobsRecordTheClassSetAndRefuseTask2FromAGtFolder) {
  TempDir tmp;
  WriteScene(tmp / "scenes");
  WriteSubmission(tmp / "pred");
  SegmentationJob seg;
  seg.scenes_root = tmp / "scenes";
  seg.pred_dir = tmp / "pred";
  seg.out_json = tmp / "seg.json";
  seg.classes = ClassSet::kPaper7;
  const auto seg_result = RunSegmentationJob(seg);
  EXPECT_EQ(seg_result.scores.classes.size(), 7u);
  EXPECT_DOUBLE_EQ(seg_result.scores.ap, 0.5);
  const auto j = ToJson(seg, seg_result);
  EXPECT_EQ(io::ReadJsonFile(seg.out_json), j);  // the job wrote what ToJson makes
  EXPECT_EQ(j["class_set"], "paper7");
  EXPECT_EQ(j["options"]["classes"], "paper7");
  EXPECT_EQ(j["classes"].size(), 7u);
  EXPECT_DOUBLE_EQ(j["average"]["ap"].get<double>(), 0.5);
  EXPECT_EQ(j["counts"]["gt_instances_dropped_class_set"], 1);
  EXPECT_EQ(j["counts"]["predictions_dropped_class_set"], 1);
  EXPECT_EQ(io::ReadJsonFile(tmp / "seg.json")["class_set"], "paper7");

  SegmentationJob ground = seg;
  ground.encoding = GtEncoding::kTask2;
  ground.out_json = tmp / "ground.json";
  const auto g = ToJson(ground, RunSegmentationJob(ground));
  EXPECT_NEAR(g["average"]["ap"].get<double>(), 2.0 / 3.0, 1e-15);
  EXPECT_EQ(g["counts"]["units_dropped_class_set"], 1);
  EXPECT_EQ(g["units"], nlohmann::json({"420683_d1", "420683_d3"}));

  fs::create_directories(tmp / "gt");
  WriteGtFile(tmp / "gt" / "420683_d1.txt", std::vector<uint32_t>(40, 0));
  ground.scenes_root.clear();
  ground.gt_dir = tmp / "gt";
  ground.out_json = tmp / "ground_gt.json";
  const auto e = CatchError([&] { RunSegmentationJob(ground); });
  EXPECT_EQ(e.kind(), ErrorKind::kUsage);
  EXPECT_NE(std::string(e.what()).find("take the ground truth from the scenes root"),
            std::string::npos)
      << e.what();

  QueriesJob q;
  q.scenes_root = tmp / "scenes";
  q.pred_dir = tmp / "pred";
  q.out_json = tmp / "q.json";
  q.classes = ClassSet::kPaper7;
  const auto queries_result = RunQueriesJob(q);
  EXPECT_EQ(queries_result.scores.total.num_queries, 2u);
  const auto qj = ToJson(q, queries_result);
  EXPECT_EQ(io::ReadJsonFile(q.out_json), qj);
  EXPECT_EQ(qj["class_set"], "paper7");
  EXPECT_EQ(qj["queries_dropped_class_set"], 1);
  EXPECT_EQ(qj["dropped_queries"], nlohmann::json({"420683_d2"}));
  EXPECT_EQ(qj["total"]["queries"], 2);
}

struct RunResult {
  int code = -1;
  std::string output;
};

RunResult RunEval(const std::string& args, const fs::path& log) {
  const fs::path bin = fungraph::testing::BinaryDir() / "bin" / "fungraph-eval";
  const std::string cmd = bin.string() + " " + args + " > " + log.string() + " 2>&1";
  RunResult r;
  const int status = std::system(cmd.c_str());
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.output = fungraph::testing::ReadText(log);
  return r;
}

TEST(ClassSet, CommandLineFlag) {
  if (!fs::exists(fungraph::testing::BinaryDir() / "bin" / "fungraph-eval"))
    GTEST_SKIP() << "skipped: fungraph-eval not built";
  TempDir tmp;
  WriteScene(tmp / "scenes");
  WriteSubmission(tmp / "pred");
  const std::string common =
      " --scenes " + (tmp / "scenes").string() + " --pred " + (tmp / "pred").string();
  auto r =
      RunEval("seg" + common + " --classes paper7 --out " + (tmp / "a.json").string(), tmp / "log");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_DOUBLE_EQ(io::ReadJsonFile(tmp / "a.json")["average"]["ap"].get<double>(), 0.5);
  r = RunEval("seg" + common + " --out " + (tmp / "b.json").string(), tmp / "log");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_EQ(io::ReadJsonFile(tmp / "b.json")["class_set"], "all");
  r = RunEval("queries" + common + " --classes paper7 --out " + (tmp / "q.json").string(),
              tmp / "log");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_EQ(io::ReadJsonFile(tmp / "q.json")["queries_dropped_class_set"], 1);
  r = RunEval("ground" + common + " --classes seven --out " + (tmp / "c.json").string(),
              tmp / "log");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("seven"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("paper7"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace fungraph::eval
