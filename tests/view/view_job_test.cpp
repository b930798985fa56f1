// fungraph-view's job on a synthetic scene: scan, trajectories and outcomes from the synthetic
// ground truth, and the errors a user can hit (with their kinds, hence exit codes).
#include "fungraph/view/view_job.h"

#include <gtest/gtest.h>

#include "fungraph/core/error.h"
#include "fungraph/io/files.h"
#include "fungraph/io/graph_json.h"
#include "fungraph/io/scenefun3d_scene.h"
#include "fungraph/query/grounding_io.h"
#include "fungraph/synth/generate.h"
#include "support/test_support.h"

namespace fungraph::view {
namespace {

namespace fs = std::filesystem;
using fungraph::testing::TempDir;
using fungraph::testing::WriteText;

class ViewJobTest : public ::testing::Test {
 protected:
  void SetUp() override {
    synth::SynthOptions options;  // tiny preset, visit 900001
    visit_dir_ = synth::GenerateScene(options, dir_ / "scenes");
    const io::SceneFun3DScene scene(visit_dir_);
    const PointCloud scan = scene.ReadLaserScan();
    const auto annotations = scene.ReadAnnotations(scan.size());
    // One element node per labelled annotation, on exactly its scan vertices, except the last
    // (missed); and one node where there is nothing (false positive).
    SceneGraph graph;
    graph.scene_id = scene.visit_id();
    int n = 0;
    for (const auto& a : annotations.annotations) {
      if (!a.label || *a.label == Affordance::kExclude) continue;
      labelled_.push_back(a.annot_id);
    }
    for (const auto& a : annotations.annotations) {
      if (!a.label || *a.label == Affordance::kExclude || a.annot_id == labelled_.back()) continue;
      GraphNode node;
      node.id = "F" + std::to_string(++n);
      node.kind = NodeKind::kElement;
      node.affordance = a.label;
      node.confidence = 0.9;
      for (uint32_t i : a.indices) node.points_m.push_back(scan.positions[i]);
      for (const auto& p : node.points_m) node.bbox_m.extend(p);
      node.center_m = node.bbox_m.center();
      graph.AddNode(node);
    }
    GraphNode stray;
    stray.id = "F" + std::to_string(++n);
    stray.kind = NodeKind::kElement;
    stray.affordance = Affordance::kRotate;
    stray.points_m = {scan.positions[0] + Eigen::Vector3d(0, 0, 50)};
    stray.bbox_m.extend(stray.points_m[0]);
    stray.center_m = stray.points_m[0];
    graph.AddNode(stray);
    io::WriteSceneGraph(dir_ / "graph", graph);
    job_.graph_json = dir_ / "graph" / "graph.json";
    job_.out_html = dir_ / "page.html";
  }

  TempDir dir_;
  fs::path visit_dir_;
  std::vector<std::string> labelled_;
  ViewJob job_;
};

ErrorKind KindOf(const ViewJob& job) {
  try {
    RunViewJob(job);
  } catch (const Error& e) {
    return e.kind();
  }
  ADD_FAILURE() << "expected an error";
  return ErrorKind::kBadInput;
}

TEST_F(ViewJobTest, SyntheticSceneGivesScanTrajectoriesAndOutcomes) {
  job_.scene_dir = visit_dir_;
  job_.options.points_budget = 5000;
  const auto summary = RunViewJob(job_);
  ASSERT_TRUE(fs::exists(job_.out_html));
  EXPECT_EQ(summary["bytes"].get<size_t>(), fs::file_size(job_.out_html));
  EXPECT_EQ(summary["eval"]["tp"].get<size_t>(), labelled_.size() - 1);
  EXPECT_EQ(summary["eval"]["fp"], 1);
  EXPECT_EQ(summary["eval"]["missed"], 1);
  EXPECT_GE(summary["trajectories"].get<int>(), 1);
  const size_t graph_shown = summary["graph_points"]["shown"];
  EXPECT_EQ(graph_shown + summary["scan_points"]["shown"].get<size_t>(), 5000u);
  const std::string html = io::ReadTextFile(job_.out_html);
  EXPECT_NE(html.find("\"missed\":[{\"annot_id\":\"" + labelled_.back() + "\""), std::string::npos);
  EXPECT_NE(html.find("synthetic ground truth of 900001"), std::string::npos);

  // The same page again needs --overwrite.
  EXPECT_EQ(KindOf(job_), ErrorKind::kOutput);
  job_.overwrite = true;
  EXPECT_NO_THROW(RunViewJob(job_));
}

TEST_F(ViewJobTest, ErrorsNameTheirKind) {
  ViewJob missing = job_;
  missing.graph_json = dir_ / "nope" / "graph.json";
  EXPECT_EQ(KindOf(missing), ErrorKind::kMissingInput);

  ViewJob not_html = job_;
  not_html.out_html = dir_ / "page.png";
  EXPECT_EQ(KindOf(not_html), ErrorKind::kUsage);

  ViewJob zero = job_;
  zero.options.points_budget = 0;
  EXPECT_EQ(KindOf(zero), ErrorKind::kUsage);

  // A seg result has scores only: without the scene there is nothing to draw outcomes from.
  WriteText(dir_ / "seg.json",
            R"({"format": "fungraph-eval", "version": 1, "average": {"ap": 0.5}})");
  ViewJob seg = job_;
  seg.eval_json = dir_ / "seg.json";
  EXPECT_EQ(KindOf(seg), ErrorKind::kUsage);
  seg.scene_dir = visit_dir_;
  seg.out_html = dir_ / "seg.html";
  const auto summary = RunViewJob(seg);
  EXPECT_EQ(summary["eval"]["missed"], 1);

  WriteText(dir_ / "other.json", R"({"format": "fungraph-graph"})");
  ViewJob other = job_;
  other.eval_json = dir_ / "other.json";
  EXPECT_EQ(KindOf(other), ErrorKind::kBadInput);

  query::WriteGroundingFile(dir_ / "answers.json", {"111111", "rules", {}});
  ViewJob answers = job_;
  answers.answers_json = dir_ / "answers.json";
  EXPECT_EQ(KindOf(answers), ErrorKind::kBadInput);  // answers of another scene
}

}  // namespace
}  // namespace fungraph::view
