// End to end through the executables, as a user runs them (scripts/demo.sh): a synthetic kitchen
// -> 2D dataset -> scene graph from noise-free oracle detections -> task answers -> scores.
// The figures asserted are issue 6's acceptance bar (element AP25 >= 0.8) and sanity floors for
// the other stages; the expected values come from the generator's ground truth via fungraph-eval.

#include <gtest/gtest.h>

#include <cctype>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "support/test_support.h"

namespace fungraph {
namespace {

namespace fs = std::filesystem;

int RunTool(const std::string& command) {
  const int status = std::system((command + " --log-level warn").c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

nlohmann::json ReadJson(const fs::path& p) {
  std::ifstream in(p);
  return nlohmann::json::parse(in);
}

TEST(Pipeline, SyntheticKitchenFromSceneToScores) {
  testing::TempDir dir;
  const fs::path bin = testing::BinaryDir() / "bin";
  const std::string config = (testing::SourceDir() / "configs/paper.json").string();
  const fs::path scenes = dir / "scenes", graphs = dir / "graphs";
  // theta_area is defined for 1920x1440 frames; 640x480 has 1/9 of the area.
  const std::string area = " --set projection.min_box_area_px2=89";

  ASSERT_EQ(RunTool(bin.string() + "/fungraph-synth --out " + scenes.string() +
                    " --preset kitchen --seed 7 --frames 120 --videos 1 --size 640x480"),
            0);
  ASSERT_EQ(RunTool(bin.string() + "/fungraph-dataset project --scenes " + scenes.string() +
                    " --out " + (dir / "dataset").string() + " --config " + config + area),
            0);
  ASSERT_EQ(RunTool(bin.string() + "/fungraph-build --scene " + (scenes / "900001").string() +
                    " --detector oracle --out " + graphs.string() + " --config " + config + area),
            0);
  ASSERT_EQ(
      RunTool(bin.string() + "/fungraph-query --graph " + (graphs / "900001/graph.json").string() +
              " --descriptions " + (scenes / "900001/900001_descriptions.json").string() +
              " --out " + (dir / "answers.json").string()),
      0);
  ASSERT_EQ(
      RunTool(bin.string() + "/fungraph-eval seg --scenes " + scenes.string() + " --graphs " +
              graphs.string() + " --config " + config + " --out " + (dir / "seg.json").string()),
      0);
  ASSERT_EQ(RunTool(bin.string() + "/fungraph-eval export --graphs " + graphs.string() +
                    " --scenes " + scenes.string() + " --grounding " +
                    (dir / "answers.json").string() + " --out " + (dir / "submission").string()),
            0);
  ASSERT_EQ(
      RunTool(bin.string() + "/fungraph-eval queries --scenes " + scenes.string() + " --pred " +
              (dir / "submission").string() + " --out " + (dir / "queries.json").string()),
      0);

  const auto coco = ReadJson(dir / "dataset/annotations/instances_train.json");
  EXPECT_GT(coco["annotations"].size(), 50u);

  const auto seg = ReadJson(dir / "seg.json");
  const double ap25 = seg["average"]["ap25"].get<double>();
  std::cout << "element nodes: AP " << seg["average"]["ap"] << " AP50 " << seg["average"]["ap50"]
            << " AP25 " << ap25 << "\n";
  EXPECT_GE(ap25, 0.8);

  // Parent links (issue 6: every element whose parent was detected is linked to it). Walls are
  // the exception the paper's theta_rarea makes: a wall box covers > 70 % of the frames where its
  // switch or socket is visible, so those stay orphans even when the wall passes elsewhere.
  ASSERT_EQ(RunTool(bin.string() + "/fungraph-eval links --scenes " + scenes.string() +
                    " --graphs " + graphs.string() + " --out " + (dir / "links.json").string()),
            0);
  const auto links = ReadJson(dir / "links.json");
  std::cout << testing::ReadText(dir / "links.md");
  int parent_detected = 0, linked = 0;
  for (const auto& e : links["visits"]["900001"]["elements"]) {
    if (!e["gt_parent_detected"].get<bool>() || e["status"] == "element_missed") continue;
    const std::string parent = e["gt_parent"];  // walls are wall_<n>, not wall_cabinet_<n>
    if (parent.rfind("wall_", 0) == 0 && std::isdigit(static_cast<unsigned char>(parent[5])))
      continue;
    ++parent_detected;
    EXPECT_EQ(e["status"], "linked") << e.dump();
    linked += e["status"] == "linked";
  }
  EXPECT_GE(parent_detected, 20);  // of 29 elements, 6 on walls
  EXPECT_EQ(linked, parent_detected);

  const auto answers = ReadJson(dir / "answers.json");
  EXPECT_EQ(answers["answers"].size(), 33u);
  const std::string queries = testing::ReadText(dir / "queries.md");
  std::cout << queries;
  EXPECT_NE(queries.find("| 900001 | 33 |"), std::string::npos) << queries;
}

TEST(Pipeline, ToolsMapBadInputToDocumentedExitCodes) {
  testing::TempDir dir;
  const fs::path bin = testing::BinaryDir() / "bin";
  EXPECT_EQ(RunTool(bin.string() + "/fungraph-build --scene " + (dir / "nope").string() +
                    " --detector oracle --out " + (dir / "g").string() + " 2>/dev/null"),
            4);
  EXPECT_EQ(RunTool(bin.string() + "/fungraph-synth --out " + (dir / "s").string() +
                    " --preset castle 2>/dev/null"),
            6);
  EXPECT_EQ(RunTool(bin.string() + "/fungraph-eval seg --bogus 2>/dev/null"), 2);
  // Parent links need synthetic ground truth: a scene without it is missing input (4).
  fs::create_directories(dir / "g/123456");
  testing::WriteText(dir / "g/123456/graph.json", "{}");
  EXPECT_EQ(RunTool(bin.string() + "/fungraph-eval links --scenes " + (dir / "s").string() +
                    " --graphs " + (dir / "g").string() + " --out " + (dir / "l.json").string() +
                    " 2>/dev/null"),
            4);
}

}  // namespace
}  // namespace fungraph
