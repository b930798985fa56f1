// Association of predicted points to the scan: k nearest within a radius, checked against brute
// force, ties by index, determinism, scene-graph conversion.

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>

#include "fungraph/core/random.h"
#include "fungraph/eval/scan_association.h"

namespace fungraph::eval {
namespace {

std::vector<Eigen::Vector3d> RandomScan(size_t n, uint64_t seed) {
  Rng rng(seed);
  std::vector<Eigen::Vector3d> pts(n);
  // ~90 m from the origin like real Faro scans, 0.3 m cube: dense at 5 mm.
  for (auto& p : pts)
    p = Eigen::Vector3d(12.0 + rng.Uniform(0, 0.3), -3 + rng.Uniform(0, 0.3),
                        90 + rng.Uniform(0, 0.3));
  return pts;
}

std::vector<uint32_t> BruteForce(const std::vector<Eigen::Vector3d>& scan, const Eigen::Vector3d& q,
                                 int k, double r) {
  std::vector<std::pair<double, uint32_t>> d;
  for (uint32_t i = 0; i < scan.size(); ++i) {
    const double d2 = (scan[i] - q).squaredNorm();
    if (d2 <= r * r) d.emplace_back(d2, i);
  }
  std::sort(d.begin(), d.end());
  std::vector<uint32_t> out;
  for (size_t i = 0; i < d.size() && i < static_cast<size_t>(k); ++i) out.push_back(d[i].second);
  return out;
}

TEST(ScanAssociation, NearestMatchesBruteForce) {
  const auto scan = RandomScan(20000, 1);
  ScanIndex index(scan, 0.005);
  Rng rng(2);
  std::vector<uint32_t> got;
  size_t nonempty = 0;
  for (int i = 0; i < 300; ++i) {
    const Eigen::Vector3d q =
        scan[rng.Index(scan.size())] +
        Eigen::Vector3d(rng.Normal(0, 0.003), rng.Normal(0, 0.003), rng.Normal(0, 0.003));
    index.Nearest(q, 8, 0.005, got);
    EXPECT_EQ(got, BruteForce(scan, q, 8, 0.005));
    nonempty += !got.empty();
  }
  EXPECT_GT(nonempty, 100u);
  // A larger radius than the cell size is still exact.
  const Eigen::Vector3d q = scan[17];
  index.Nearest(q, 50, 0.012, got);
  EXPECT_EQ(got, BruteForce(scan, q, 50, 0.012));
}

TEST(ScanAssociation, EquidistantTiesGoToTheLowerIndex) {
  const std::vector<Eigen::Vector3d> scan = {
      {0.002, 0, 0}, {-0.002, 0, 0}, {0, 0.002, 0}, {0, 0, 0.009}};
  ScanIndex index(scan, 0.005);
  std::vector<uint32_t> got;
  index.Nearest({0, 0, 0}, 2, 0.005, got);
  EXPECT_EQ(got, (std::vector<uint32_t>{0, 1}));
  index.Nearest({0, 0, 1.0}, 8, 0.005, got);  // nothing within 5 mm
  EXPECT_TRUE(got.empty());
}

TEST(ScanAssociation, UnionIsSortedUniqueAndThreadIndependent) {
  const auto scan = RandomScan(30000, 3);
  ScanIndex index(scan, 0.005);
  Rng rng(4);
  std::vector<Eigen::Vector3d> q;
  for (int i = 0; i < 5000; ++i) q.push_back(scan[rng.Index(scan.size())]);
  ScanAssociationOptions o;
  std::vector<uint32_t> one;
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
    one = AssociatePoints(index, q, o);
  }
  const auto many = AssociatePoints(index, q, o);
  EXPECT_EQ(one, many);
  EXPECT_TRUE(std::is_sorted(one.begin(), one.end()));
  EXPECT_EQ(std::adjacent_find(one.begin(), one.end()), one.end());
  // Every query point sits on a scan vertex, so its own vertex is always associated.
  for (int i = 0; i < 50; ++i) {
    std::vector<uint32_t> nn;
    index.Nearest(q[i], 8, 0.005, nn);
    for (uint32_t v : nn) EXPECT_TRUE(std::binary_search(one.begin(), one.end(), v));
  }
}

TEST(ScanAssociation, OptionsTableUsesThePaperGroup) {
  EXPECT_EQ(ScanAssociationOptions::Table().group(), "scan_association");
  ScanAssociationOptions o;
  EXPECT_EQ(o.neighbours, 8);
  EXPECT_EQ(o.max_distance_m, 0.005);
  o.neighbours = 0;
  EXPECT_FALSE(ScanAssociationOptions::Table().Violations(o).empty());
}

TEST(ScanAssociation, ElementNodesWithAffordanceBecomePredictions) {
  SceneGraph g;
  GraphNode obj;
  obj.id = "O1";
  obj.kind = NodeKind::kObject;
  obj.points_m = {{0, 0, 0}};
  g.AddNode(obj);
  GraphNode f1;
  f1.id = "F1";
  f1.kind = NodeKind::kElement;
  f1.affordance = Affordance::kHookPull;
  f1.confidence = 0.7;
  f1.points_m = {{0.002, 0, 0}};
  g.AddNode(f1);
  GraphNode f2 = f1;
  f2.id = "F2";
  f2.affordance.reset();  // no affordance: not a prediction
  g.AddNode(f2);
  const auto preds = PredictionsFromSceneGraph(g, "graph.json");
  ASSERT_EQ(preds.size(), 1u);
  EXPECT_EQ(preds[0].class_id, 4);
  EXPECT_EQ(preds[0].confidence, 0.7);
  EXPECT_EQ(preds[0].source, "graph.json node F1");
  const std::vector<Eigen::Vector3d> scan = {{0, 0, 0}, {0.003, 0, 0}, {1, 1, 1}};
  ScanIndex index(scan, 0.005);
  const auto masks = AssociatePredictions(index, preds, ScanAssociationOptions{});
  EXPECT_EQ(masks[0].vertex_indices, (std::vector<uint32_t>{0, 1}));
  EXPECT_EQ(masks[0].class_id, 4);
}

}  // namespace
}  // namespace fungraph::eval
