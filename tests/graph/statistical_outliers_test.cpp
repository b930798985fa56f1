// The statistical outlier filter and its KD-tree: hand-computed cases, brute force, and Open3D
// 0.16's own RemoveStatisticalOutliers as the independent reference it must equal point for point.
#include <gtest/gtest.h>
#include <open3d/geometry/PointCloud.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "fungraph/core/random.h"
#include "fungraph/graph/kd_tree.h"
#include "fungraph/graph/point_ops.h"

namespace fungraph::graph {
namespace {

using V = Eigen::Vector3d;

Points Open3dKept(const Points& points, size_t k, double std_ratio) {
  const open3d::geometry::PointCloud cloud(points);
  const auto [filtered, kept] = cloud.RemoveStatisticalOutliers(k, std_ratio);
  std::vector<size_t> order(kept.begin(), kept.end());
  std::sort(order.begin(), order.end());
  Points out;
  for (size_t i : order) out.push_back(points[i]);
  return out;
}

TEST(StatisticalOutliers, HandComputedLine) {
  // k = 2 (the point and its nearest): means 0.5, 0.5, 0.5, 0.5, 3.5; cloud mean 1.1; the
  // squares sum to 4 * 0.36 + 5.76 = 7.2, so std = sqrt(7.2 / 4) = 1.342.
  const Points line = {V(0, 0, 0), V(1, 0, 0), V(2, 0, 0), V(3, 0, 0), V(10, 0, 0)};
  EXPECT_EQ(RemoveStatisticalOutliers(line, 2, 2.0), line);  // threshold 3.78 > 3.5
  const Points near(line.begin(), line.begin() + 4);
  EXPECT_EQ(RemoveStatisticalOutliers(line, 2, 1.0), near);  // threshold 2.44 < 3.5
}

TEST(StatisticalOutliers, PointsWithZeroMeanDistanceAreDroppedButCounted) {
  // Open3D's quirk, kept: means 0, 0, 0.5, 0.5. The zeros are left out of the sum but counted in
  // n: mean 0.25, std sqrt(0.125 / 3); and a point whose mean is 0 is never kept.
  const Points pts = {V(0, 0, 0), V(0, 0, 0), V(5, 0, 0), V(6, 0, 0)};
  const Points want = {V(5, 0, 0), V(6, 0, 0)};
  EXPECT_EQ(RemoveStatisticalOutliers(pts, 2, 2.0), want);
  EXPECT_EQ(Open3dKept(pts, 2, 2.0), want);
}

TEST(StatisticalOutliers, NoMoreThanKPointsAreKeptAsTheyAre) {
  const Points pts = {V(0, 0, 0), V(9, 0, 0), V(0.1, 0, 0)};
  EXPECT_EQ(RemoveStatisticalOutliers(pts, 3, 2.0), pts);
}

TEST(KdTree, NearestSquaredDistancesEqualBruteForce) {
  Rng rng(11);
  Points pts;
  for (int i = 0; i < 3000; ++i)  // a plane, a cluster, duplicates and lattice ties
    switch (i % 4) {
      case 0:
        pts.emplace_back(rng.Uniform(0, 1), rng.Uniform(0, 1), 0.25);
        break;
      case 1:
        pts.emplace_back(0.5 + 0.01 * rng.Normal(), 0.5, 0.01 * rng.Normal());
        break;
      case 2:
        pts.push_back(pts[rng.Index(pts.size())]);
        break;
      default:
        pts.emplace_back(0.01 * rng.Int(0, 30), 0.01 * rng.Int(0, 30), 0.5);
        break;
    }
  const KdTree tree(pts);
  std::vector<double> got, want;
  for (size_t k : {size_t{1}, size_t{7}, size_t{20}, size_t{3000}, size_t{5000}})
    for (size_t q = 0; q < pts.size(); q += 37) {
      const V query = q % 2 ? pts[q] : V(pts[q] + V(0.003, -0.002, 0.001));
      want.clear();
      for (const V& p : pts) {
        const V d = query - p;
        want.push_back(d.x() * d.x() + d.y() * d.y() + d.z() * d.z());
      }
      std::sort(want.begin(), want.end());
      want.resize(std::min(k, want.size()));
      tree.NearestSquaredDistances(query, k, got);
      ASSERT_EQ(got, want) << "k " << k << " query " << q;
    }
}

// The leaf-by-leaf path of the filter: every point's mean, summed as the brute force sums it.
TEST(KdTree, MeanNearestDistancesEqualBruteForce) {
  Rng rng(12);
  Points pts;
  for (int i = 0; i < 700; ++i)
    pts.push_back(i % 5 == 4 ? pts[rng.Index(pts.size())]
                             : V(0.01 * rng.Int(0, 12), rng.Uniform(0, 0.1), 0.01 * rng.Normal()));
  const KdTree tree(pts);
  for (size_t k : {size_t{1}, size_t{4}, size_t{20}, size_t{700}}) {
    const std::vector<double> got = tree.MeanNearestDistances(k);
    ASSERT_EQ(got.size(), pts.size());
    for (size_t q = 0; q < pts.size(); ++q) {
      std::vector<double> d2;
      for (const V& p : pts) {
        const V d = pts[q] - p;
        d2.push_back(d.x() * d.x() + d.y() * d.y() + d.z() * d.z());
      }
      std::sort(d2.begin(), d2.end());
      double sum = 0;
      for (size_t i = 0; i < k; ++i) sum += std::sqrt(d2[i]);
      ASSERT_EQ(got[q], sum / static_cast<double>(k)) << "k " << k << " point " << q;
    }
  }
}

TEST(KdTree, EmptyAndAllEqual) {
  std::vector<double> got;
  KdTree(Points{}).NearestSquaredDistances(V(0, 0, 0), 3, got);
  EXPECT_TRUE(got.empty());
  const KdTree same(Points(100, V(1, 2, 3)));
  same.NearestSquaredDistances(V(1, 2, 4), 3, got);
  EXPECT_EQ(got, std::vector<double>(3, 1.0));
}

// Clouds like the builder's element nodes (a voxelised patch with stray points), with noise,
// duplicates and many k and ratios: the same points as Open3D's, in the same order.
TEST(StatisticalOutliers, EqualsOpen3d) {
  Rng rng(5);
  for (int trial = 0; trial < 40; ++trial) {
    Points pts;
    const int n = 30 + static_cast<int>(rng.Index(1500));
    const V origin(rng.Uniform(-90, 90), rng.Uniform(-5, 5), rng.Uniform(0, 3));
    for (int i = 0; i < n; ++i) {
      V p = origin + V(0.005 * rng.Int(0, 40), 0.005 * rng.Int(0, 20), 0.002 * rng.Normal());
      if (rng.Bernoulli(0.05)) p += V(rng.Uniform(-0.2, 0.2), rng.Uniform(-0.2, 0.2), 0.1);
      if (rng.Bernoulli(0.03) && !pts.empty()) p = pts[rng.Index(pts.size())];
      pts.push_back(p);
    }
    for (size_t k : {size_t{2}, size_t{5}, size_t{20}, size_t{64}})
      for (double ratio : {0.5, 1.0, 2.0, 3.5}) {
        const Points got = RemoveStatisticalOutliers(pts, k, ratio);
        ASSERT_EQ(got, k >= pts.size() ? pts : Open3dKept(pts, k, ratio))
            << "trial " << trial << " n " << n << " k " << k << " ratio " << ratio;
      }
  }
}

}  // namespace
}  // namespace fungraph::graph
