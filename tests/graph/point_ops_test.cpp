// Point operations of the graph builder, checked against hand-computed values and brute force.
#include "fungraph/graph/point_ops.h"

#include <gtest/gtest.h>

#include <algorithm>

#include "fungraph/core/random.h"

namespace fungraph::graph {
namespace {

using V = Eigen::Vector3d;

TEST(PointOps, OverlapCountsPointsWithinRadius) {
  const Points u = {V(0, 0, 0), V(1, 0, 0), V(2, 0, 0), V(3, 0, 0)};
  const Points v = {V(0.05, 0, 0), V(1.0, 0.09, 0)};
  // 0 and 1 have a v point within 0.1; 2 and 3 do not.
  EXPECT_DOUBLE_EQ(Overlap(u, v, 0.1), 0.5);
  // Both v points are near u.
  EXPECT_DOUBLE_EQ(Overlap(v, u, 0.1), 1.0);
  const PointGrid gu(u, 0.1), gv(v, 0.1);
  EXPECT_DOUBLE_EQ(GeometricSimilarity(u, gu, v, gv, 0.1), 1.0);
  EXPECT_DOUBLE_EQ(Overlap({}, v, 0.1), 0.0);
  EXPECT_DOUBLE_EQ(Overlap(u, Points{}, 0.1), 0.0);
}

TEST(PointOps, GridNeighborsMatchBruteForceFarFromOrigin) {
  Rng rng(3);
  Points pts;
  for (int i = 0; i < 2000; ++i)
    pts.emplace_back(90.0 + rng.Uniform(0, 0.5), -40.0 + rng.Uniform(0, 0.5),
                     91.0 + rng.Uniform(0, 0.5));
  const double r = 0.03;
  const PointGrid grid(pts, r);
  std::vector<uint32_t> got;
  for (int q = 0; q < 200; ++q) {
    const V p(90.0 + rng.Uniform(-0.05, 0.55), -40.0 + rng.Uniform(-0.05, 0.55),
              91.0 + rng.Uniform(-0.05, 0.55));
    std::vector<uint32_t> want;
    for (uint32_t i = 0; i < pts.size(); ++i)
      if ((pts[i] - p).squaredNorm() <= r * r) want.push_back(i);
    grid.Neighbors(p, r, got);
    ASSERT_EQ(got, want) << "query " << q;
    EXPECT_EQ(grid.HasNeighbor(p, r), !want.empty());
    EXPECT_EQ(grid.CountNeighbors(p, r, 1000), want.size());
  }
}

// Textbook DBSCAN (Ester et al. 1996), brute-force neighbours, points visited in index order: the
// reference the cell-based implementation must match label for label.
std::vector<int> ReferenceDbscan(const Points& p, double eps, size_t min_points) {
  const int kUnvisited = -2, kNoise = -1;
  std::vector<int> label(p.size(), kUnvisited);
  const auto neighbours = [&](size_t i) {
    std::vector<size_t> out;
    for (size_t j = 0; j < p.size(); ++j)
      if ((p[i] - p[j]).norm() <= eps) out.push_back(j);
    return out;
  };
  int cluster = 0;
  for (size_t i = 0; i < p.size(); ++i) {
    if (label[i] != kUnvisited) continue;
    auto seeds = neighbours(i);
    if (seeds.size() < min_points) {
      label[i] = kNoise;
      continue;
    }
    label[i] = cluster;
    for (size_t q = 0; q < seeds.size(); ++q) {
      const size_t k = seeds[q];
      if (label[k] == kNoise) label[k] = cluster;
      if (label[k] != kUnvisited) continue;
      label[k] = cluster;
      const auto more = neighbours(k);
      if (more.size() >= min_points) seeds.insert(seeds.end(), more.begin(), more.end());
    }
    ++cluster;
  }
  return label;
}

TEST(PointOps, DbscanMatchesTheTextbookAlgorithmOnRandomClouds) {
  Rng rng(5, 0);
  for (int trial = 0; trial < 40; ++trial) {
    Points pts;
    const int blobs = 1 + static_cast<int>(rng.Index(4));
    for (int b = 0; b < blobs; ++b) {  // dense blobs, some touching, plus sparse noise
      const V c(rng.Uniform(0, 0.2), rng.Uniform(0, 0.2), rng.Uniform(0, 0.05));
      const double spread = rng.Uniform(0.005, 0.04);
      const int count = 20 + static_cast<int>(rng.Index(200));
      for (int i = 0; i < count; ++i)
        pts.push_back(c + spread * V(rng.Normal(), rng.Normal(), rng.Normal()));
    }
    for (int i = 0; i < 30; ++i)
      pts.push_back(V(rng.Uniform(-0.1, 0.3), rng.Uniform(-0.1, 0.3), rng.Uniform(-0.1, 0.1)));
    const double eps = rng.Uniform(0.005, 0.03);
    const size_t min_points = 2 + rng.Index(12);
    ASSERT_EQ(DbscanLabels(pts, eps, min_points), ReferenceDbscan(pts, eps, min_points))
        << "trial " << trial << " eps " << eps << " min_points " << min_points;
  }
}

TEST(PointOps, DbscanFindsClustersAndNoiseInIndexOrder) {
  Points pts;
  // Cluster B (indices 0..4) along x at 10 m, cluster A (5..10) at the origin, one noise point.
  for (int i = 0; i < 5; ++i) pts.emplace_back(10 + 0.01 * i, 0, 0);
  for (int i = 0; i < 6; ++i) pts.emplace_back(0.01 * i, 0, 0);
  pts.emplace_back(5, 5, 5);
  const auto labels = DbscanLabels(pts, 0.015, 2);
  const std::vector<int> want = {0, 0, 0, 0, 0, 1, 1, 1, 1, 1, 1, -1};
  EXPECT_EQ(labels, want);
  const Points largest = LargestCluster(pts, 0.015, 2);
  ASSERT_EQ(largest.size(), 6u);
  EXPECT_EQ(largest.front(), V(0, 0, 0));
  // A chain: end points have one neighbour (border), the middle ones are core.
  EXPECT_EQ(DbscanLabels({V(0, 0, 0), V(0.01, 0, 0), V(0.02, 0, 0)}, 0.011, 3),
            (std::vector<int>{0, 0, 0}));
  EXPECT_TRUE(LargestCluster({V(0, 0, 0), V(1, 0, 0)}, 0.1, 2).empty());
}

TEST(PointOps, VoxelDownsampleAveragesPerVoxelInFirstOccurrenceOrder) {
  const Points pts = {V(0.01, 0.01, 0.01), V(0.15, 0.01, 0.01), V(0.03, 0.03, 0.03),
                      V(0.17, 0.03, 0.05)};
  const Points out = VoxelDownsample(pts, 0.1);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_TRUE(out[0].isApprox(V(0.02, 0.02, 0.02)));
  EXPECT_TRUE(out[1].isApprox(V(0.16, 0.02, 0.03)));
}

TEST(PointOps, AppendNonRedundantSkipsPointsNearKeptOnes) {
  Points base = {V(0, 0, 0)};
  const Points extra = {V(0.001, 0, 0), V(1, 0, 0), V(1.002, 0, 0), V(2, 0, 0)};
  AppendNonRedundant(base, extra, 0.005);
  const Points want = {V(0, 0, 0), V(1, 0, 0), V(2, 0, 0)};
  EXPECT_EQ(base, want);
  Points all = {V(0, 0, 0)};
  AppendNonRedundant(all, extra, 0.0);  // radius 0: plain union
  EXPECT_EQ(all.size(), 5u);
}

TEST(PointOps, OutlierFiltersDropIsolatedPoints) {
  Points pts;
  for (int i = 0; i < 10; ++i)
    for (int j = 0; j < 10; ++j) pts.emplace_back(0.01 * i, 0.01 * j, 0);
  pts.emplace_back(0.5, 0.5, 0.5);
  const Points r = RemoveRadiusOutliers(pts, 0.015, 2);
  EXPECT_EQ(r.size(), 100u);
  EXPECT_TRUE(std::find(r.begin(), r.end(), V(0.5, 0.5, 0.5)) == r.end());
  const Points s = RemoveStatisticalOutliers(pts, 8, 2.0);
  EXPECT_EQ(s.size(), 100u);
  EXPECT_EQ(s.front(), pts.front());  // order kept
}

TEST(PointOps, BoundsAndMean) {
  const Points pts = {V(0, 0, 0), V(2, 4, -2)};
  EXPECT_EQ(Bounds(pts).min(), V(0, 0, -2));
  EXPECT_EQ(Bounds(pts).max(), V(2, 4, 0));
  EXPECT_EQ(Mean(pts), V(1, 2, -1));
  EXPECT_TRUE(Bounds({}).isEmpty());
}

}  // namespace
}  // namespace fungraph::graph
