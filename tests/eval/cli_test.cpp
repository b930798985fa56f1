// fungraph-eval end to end on tiny folders: seg from a GT folder and from scene folders (GT built
// from annotations), ground, queries, export from a scene graph and re-scoring of the export,
// coco, and the documented exit codes with messages naming file and line.

#include <gtest/gtest.h>

#include <cstdlib>

#include "fungraph/eval/submission_io.h"
#include "fungraph/io/coco.h"
#include "fungraph/io/files.h"
#include "fungraph/io/graph_json.h"
#include "fungraph/io/ply.h"
#include "fungraph/io/scenefun3d_json.h"
#include "support/test_support.h"

namespace fungraph::eval {
namespace {

namespace fs = std::filesystem;
using fungraph::testing::TempDir;
using fungraph::testing::WriteText;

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

#define REQUIRE_APP()                                                        \
  if (!fs::exists(fungraph::testing::BinaryDir() / "bin" / "fungraph-eval")) \
  GTEST_SKIP() << "skipped: fungraph-eval not built"

// A 40-vertex scene: vertices on a line 1 cm apart (far from the origin), two annotations and an
// exclude region; one description needing both.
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
                   {"k1", {10, 11, 12, 13}, Affordance::kKeyPress}};
  io::WriteAnnotations(dir / "420683_annotations.json", a);
  io::SceneDescriptions d;
  d.visit_id = "420683";
  d.descriptions = {{"d1", {"h1", "k1"}, "Open the drawer and switch on the light"}};
  io::WriteDescriptions(dir / "420683_descriptions.json", d);
}

void WriteSubmission(const fs::path& pred) {
  fs::create_directories(pred / "predicted_masks");
  WriteText(pred / "predicted_masks/a.txt", "1 5");   // = h1
  WriteText(pred / "predicted_masks/b.txt", "31 3");  // only excluded vertices: dropped
  WriteText(pred / "predicted_masks/c.txt", "11 4");  // = k1
  WriteText(
      pred / "420683.txt",
      "predicted_masks/a.txt 4 0.8\npredicted_masks/b.txt 4 0.9\npredicted_masks/c.txt 3 0.7\n");
  WriteText(pred / "420683_d1.txt", "predicted_masks/a.txt 0.8\npredicted_masks/b.txt 0.9\n");
}

TEST(EvalCli, SegFromGtFolderAndFromScenesAgree) {
  REQUIRE_APP();
  TempDir tmp;
  WriteScene(tmp / "scenes");
  WriteSubmission(tmp / "pred");
  // The GT folder exactly as the official preparation script would write it.
  std::vector<uint32_t> ids(40, 0);
  for (int v = 0; v < 5; ++v) ids[v] = 4001;
  for (int v = 10; v < 14; ++v) ids[v] = 2002;
  for (int v = 30; v < 33; ++v) ids[v] = 255;
  fs::create_directories(tmp / "gt");
  WriteGtFile(tmp / "gt" / "420683.txt", ids);
  auto r = RunEval("seg --gt " + (tmp / "gt").string() + " --pred " + (tmp / "pred").string() +
                       " --out " + (tmp / "a.json").string(),
                   tmp / "log");
  ASSERT_EQ(r.code, 0) << r.output;
  const auto a = io::ReadJsonFile(tmp / "a.json");
  // hook_pull found exactly (the excluded prediction is dropped) -> 1; key_press missed with a
  // key-press GT and a tip_push FP -> 0; tip_push has no GT.
  EXPECT_DOUBLE_EQ(a["classes"][3]["ap"].get<double>(), 1.0);
  EXPECT_EQ(a["classes"][3]["predictions_ignored_empty"], 1);
  EXPECT_DOUBLE_EQ(a["classes"][1]["ap"].get<double>(), 0.0);
  EXPECT_TRUE(a["classes"][2]["ap"].is_null());
  EXPECT_DOUBLE_EQ(a["average"]["ap"].get<double>(), 0.5);
  // The printed summary: the typed result's fields, numbers as the JSON writes them.
  const auto& avg = a["average"];
  EXPECT_NE(
      r.output.find("ap " + avg["ap"].dump() + "  ap50 " + avg["ap50"].dump() + "  ap25 " +
                    avg["ap25"].dump() + "  ap10 " + avg["ap10"].dump() + "  (classes all)\n"),
      std::string::npos)
      << r.output;
  EXPECT_TRUE(fs::exists(tmp / "a.md"));
  EXPECT_TRUE(fs::exists(tmp / "a.tex"));
  EXPECT_TRUE(fs::exists(tmp / "a.csv"));
  EXPECT_TRUE(fs::exists(tmp / "a.config_used.json"));
  r = RunEval("seg --scenes " + (tmp / "scenes").string() + " --pred " + (tmp / "pred").string() +
                  " --out " + (tmp / "b.json").string(),
              tmp / "log");
  ASSERT_EQ(r.code, 0) << r.output;
  const auto b = io::ReadJsonFile(tmp / "b.json");
  EXPECT_EQ(a["classes"], b["classes"]);
  EXPECT_EQ(a["average"], b["average"]);
  // Existing output without --overwrite: exit 5.
  r = RunEval("seg --scenes " + (tmp / "scenes").string() + " --pred " + (tmp / "pred").string() +
                  " --out " + (tmp / "b.json").string(),
              tmp / "log");
  EXPECT_EQ(r.code, 5) << r.output;
  // Flag combinations the job refuses are refused by the app first, naming the flags.
  r = RunEval("seg --scenes " + (tmp / "scenes").string() + " --pred " + (tmp / "pred").string() +
                  " --graphs " + (tmp / "graphs").string() + " --out " + (tmp / "c.json").string(),
              tmp / "log");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("--graphs"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("--pred"), std::string::npos) << r.output;
  r = RunEval("validate --pred " + (tmp / "pred").string() + " --gt " + (tmp / "gt").string() +
                  " --scenes " + (tmp / "scenes").string(),
              tmp / "log");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("--scenes"), std::string::npos) << r.output;
}

TEST(EvalCli, GroundAndQueries) {
  REQUIRE_APP();
  TempDir tmp;
  WriteScene(tmp / "scenes");
  WriteSubmission(tmp / "pred");
  auto r = RunEval("ground --scenes " + (tmp / "scenes").string() + " --pred " +
                       (tmp / "pred").string() + " --out " + (tmp / "g.json").string(),
                   tmp / "log");
  ASSERT_EQ(r.code, 0) << r.output;
  const auto g = io::ReadJsonFile(tmp / "g.json");
  EXPECT_DOUBLE_EQ(g["average"]["ap"].get<double>(), 0.5);  // two GTs (h1, k1), h1 found exactly
  r = RunEval("queries --scenes " + (tmp / "scenes").string() + " --pred " +
                  (tmp / "pred").string() + " --out " + (tmp / "q.json").string(),
              tmp / "log");
  ASSERT_EQ(r.code, 0) << r.output;
  const auto q = io::ReadJsonFile(tmp / "q.json");
  // predicted {0..4} (+ excluded {30..32}) vs GT {0..4, 10..13}: IoU 5/9.
  EXPECT_NEAR(q["queries"][0]["iou"].get<double>(), 5.0 / 9.0, 1e-15);
  EXPECT_EQ(q["total"]["queries"], 1);
  EXPECT_DOUBLE_EQ(q["total"]["ap25"].get<double>(), 1.0);
  EXPECT_NE(r.output.find("queries 1  ap25 1.0  ap>0 1.0\n"), std::string::npos) << r.output;
}

TEST(EvalCli, ExportFromSceneGraphScoresLikeTheGraph) {
  REQUIRE_APP();
  TempDir tmp;
  WriteScene(tmp / "scenes");
  SceneGraph graph;
  graph.scene_id = "420683";
  GraphNode obj;
  obj.id = "O1";
  obj.label = "cabinet";
  obj.points_m = {{10.0, -4.0, 90.0}};
  graph.AddNode(obj);
  GraphNode f;
  f.id = "F1";
  f.kind = NodeKind::kElement;
  f.label = "handle";
  f.parent_id = "O1";
  f.affordance = Affordance::kHookPull;
  f.confidence = 0.6;
  // Points 1 mm off vertices 0..4: each takes its nearest vertices within 5 mm (only itself, the
  // neighbours are 1 cm apart).
  for (int i = 0; i < 5; ++i) f.points_m.emplace_back(10.0 + 0.01 * i + 0.001, -4.0, 90.0);
  graph.AddNode(f);
  io::WriteSceneGraph(tmp / "graphs" / "420683", graph);
  auto r = RunEval("export --graphs " + (tmp / "graphs").string() + " --scenes " +
                       (tmp / "scenes").string() + " --out " + (tmp / "sub").string(),
                   tmp / "log");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_EQ(fungraph::testing::ReadText(tmp / "sub" / "420683.txt"),
            "predicted_masks/420683_000.txt 4 0.6\n");
  EXPECT_EQ(fungraph::testing::ReadText(tmp / "sub" / "predicted_masks" / "420683_000.txt"), "1 5");
  EXPECT_TRUE(fs::exists(tmp / "sub.config_used.json"));
  r = RunEval("seg --scenes " + (tmp / "scenes").string() + " --graphs " +
                  (tmp / "graphs").string() + " --out " + (tmp / "s.json").string(),
              tmp / "log");
  ASSERT_EQ(r.code, 0) << r.output;
  const auto s = io::ReadJsonFile(tmp / "s.json");
  EXPECT_DOUBLE_EQ(s["classes"][3]["ap"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(s["average"]["ap"].get<double>(), 0.5);  // key_press never predicted
  // Task 2 export from grounding results.
  WriteText(tmp / "grounding.json", R"({"420683": {"d1": ["F1"]}})");
  r = RunEval("export --graphs " + (tmp / "graphs").string() + " --scenes " +
                  (tmp / "scenes").string() + " --grounding " + (tmp / "grounding.json").string() +
                  " --out " + (tmp / "sub2").string(),
              tmp / "log");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_EQ(fungraph::testing::ReadText(tmp / "sub2" / "420683_d1.txt"),
            "predicted_masks/420683_d1_000.txt 0.6\n");
  // The same from fungraph-query's answers file.
  WriteText(tmp / "answers.json",
            R"({"format": "fungraph-grounding", "version": 1, "scene_id": "420683",
                "grounder": "rules", "answers": [{"desc_id": "d1", "description": "open",
                "node_ids": ["F1"], "element_ids": ["F1"], "object_ids": ["O1"],
                "confidence": 0.9, "explanation": ""}]})");
  r = RunEval("export --graphs " + (tmp / "graphs").string() + " --scenes " +
                  (tmp / "scenes").string() + " --grounding " + (tmp / "answers.json").string() +
                  " --out " + (tmp / "sub3").string(),
              tmp / "log");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_EQ(fungraph::testing::ReadText(tmp / "sub3" / "420683_d1.txt"),
            "predicted_masks/420683_d1_000.txt 0.6\n");
}

TEST(EvalCli, CocoAndExitCodes) {
  REQUIRE_APP();
  TempDir tmp;
  io::CocoDataset d;
  io::CocoImage im;
  im.id = 1;
  im.file_name = "a.jpg";
  im.width = 100;
  im.height = 100;
  d.images = {im};
  d.categories = {{1, "knob", ""}};
  io::CocoAnnotation a;
  a.id = 1;
  a.image_id = 1;
  a.category_id = 1;
  a.bbox[2] = a.bbox[3] = 10;
  a.area = 100;
  d.annotations = {a};
  io::WriteCoco(tmp / "gt.json", d);
  io::CocoResult res;
  res.image_id = 1;
  res.category_id = 1;
  res.bbox[2] = res.bbox[3] = 10;
  res.score = 0.9;
  io::WriteCocoResults(tmp / "det.json", {res});
  auto r = RunEval("coco --gt " + (tmp / "gt.json").string() + " --results " +
                       (tmp / "det.json").string() + " --out " + (tmp / "c.json").string(),
                   tmp / "log");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_DOUBLE_EQ(io::ReadJsonFile(tmp / "c.json")["map"].get<double>(), 1.0);

  // Bad input: exit 3, message names file and line.
  fs::create_directories(tmp / "gt");
  WriteGtFile(tmp / "gt" / "420683.txt", std::vector<uint32_t>(10, 0));
  fs::create_directories(tmp / "pred" / "predicted_masks");
  WriteText(tmp / "pred" / "predicted_masks" / "m.txt", "1 2");
  WriteText(tmp / "pred" / "420683.txt",
            "predicted_masks/m.txt 4 0.5\npredicted_masks/m.txt 12 0.5\n");
  r = RunEval("seg --strict --gt " + (tmp / "gt").string() + " --pred " + (tmp / "pred").string() +
                  " --out " + (tmp / "x.json").string(),
              tmp / "log");
  EXPECT_EQ(r.code, 3) << r.output;
  EXPECT_NE(r.output.find("420683.txt:2"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("12"), std::string::npos) << r.output;
  // By default the official script's reading: class 12 is skipped, counted and warned about.
  r = RunEval("seg --gt " + (tmp / "gt").string() + " --pred " + (tmp / "pred").string() +
                  " --out " + (tmp / "lenient.json").string(),
              tmp / "log");
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("1 x class_id_out_of_range"), std::string::npos) << r.output;
  {
    const auto rr = io::ReadJsonFile(tmp / "lenient.json")["read_report"];
    EXPECT_EQ(rr["mode"], "official");
    EXPECT_EQ(rr["predictions_skipped"], 1);
    EXPECT_EQ(rr["leniency_counts"]["class_id_out_of_range"], 1);
    EXPECT_EQ(rr["leniency_counts"]["rle_runs_overlap"], 0);
    ASSERT_EQ(rr["leniencies"].size(), 1u);
    EXPECT_EQ(rr["leniencies"][0]["where"], (tmp / "pred" / "420683.txt").string() + ":2");
    EXPECT_EQ(rr["official_would_score"], true);
  }
  // --strict lists every problem of the folder, not only the first.
  WriteText(tmp / "pred" / "predicted_masks" / "r.txt", "5 2 1 2");
  WriteText(tmp / "pred" / "420683.txt",
            "predicted_masks/r.txt 4 0.5\npredicted_masks/m.txt 12 0.5\n"
            "predicted_masks/m.txt 2 1_0\n");
  r = RunEval("seg --strict --gt " + (tmp / "gt").string() + " --pred " + (tmp / "pred").string() +
                  " --out " + (tmp / "x.json").string(),
              tmp / "log");
  EXPECT_EQ(r.code, 3) << r.output;
  EXPECT_NE(r.output.find("3 problems"), std::string::npos) << r.output;
  for (const char* line : {"420683.txt:1", "420683.txt:2", "420683.txt:3"})
    EXPECT_NE(r.output.find(line), std::string::npos) << line << r.output;
  // Missing GT folder: exit 4. Inconsistent flags: exit 2.
  r = RunEval("seg --gt " + (tmp / "nope").string() + " --pred " + (tmp / "pred").string() +
                  " --out " + (tmp / "x.json").string(),
              tmp / "log");
  EXPECT_EQ(r.code, 4) << r.output;
  r = RunEval("seg --pred " + (tmp / "pred").string() + " --out " + (tmp / "x.json").string(),
              tmp / "log");
  EXPECT_EQ(r.code, 2) << r.output;
  // An invalid scan_association value: exit 6.
  r = RunEval("seg --gt " + (tmp / "gt").string() + " --pred " + (tmp / "pred").string() +
                  " --out " + (tmp / "x.json").string() + " --set scan_association.neighbours=0",
              tmp / "log");
  EXPECT_EQ(r.code, 6) << r.output;
}

}  // namespace
}  // namespace fungraph::eval
