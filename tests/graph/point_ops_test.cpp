// Point operations of the graph builder, checked against hand-computed values and brute force.
#include "fungraph/graph/point_ops.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <optional>
#include <random>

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
  // Radii below the cell size too: queries then skip the neighbour cells out of reach.
  for (const double radius : {r, 0.6 * r, 0.2 * r})
    for (int q = 0; q < 200; ++q) {
      const V p(90.0 + rng.Uniform(-0.05, 0.55), -40.0 + rng.Uniform(-0.05, 0.55),
                91.0 + rng.Uniform(-0.05, 0.55));
      std::vector<uint32_t> want;
      for (uint32_t i = 0; i < pts.size(); ++i)
        if ((pts[i] - p).squaredNorm() <= radius * radius) want.push_back(i);
      grid.Neighbors(p, radius, got);
      ASSERT_EQ(got, want) << "query " << q << " radius " << radius;
      EXPECT_EQ(grid.HasNeighbor(p, radius), !want.empty());
      EXPECT_EQ(grid.CountNeighbors(p, radius, 1000), want.size());
    }
  // A searcher walking a line through one cell and the next, at distances around its faces.
  PointGrid::Searcher near(grid);
  for (int q = 0; q < 2000; ++q) {
    const V p(90.2 + 0.00005 * q, -39.8, 91.2);
    for (const double radius : {r, 0.3 * r}) {
      size_t want = 0;
      for (const auto& x : pts) want += (x - p).squaredNorm() <= radius * radius;
      ASSERT_EQ(near.CountNeighbors(p, radius, 100000), want) << q;
    }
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

// Depth-image-like surfaces: cells of eps / sqrt(3) hold up to hundreds of points, so most core
// points come from the dense-cell rule and the rest from neighbour counts; holes and stray
// points make borders and noise.
TEST(PointOps, DbscanMatchesTheTextbookAlgorithmOnDenseSurfaces) {
  Rng rng(11, 0);
  for (int trial = 0; trial < 12; ++trial) {
    Points pts;
    const double step = rng.Uniform(0.0008, 0.004);
    const V origin(rng.Uniform(-50, 50), rng.Uniform(-50, 50), rng.Uniform(0, 3));
    for (int i = 0; i < 40; ++i)
      for (int j = 0; j < 40; ++j) {
        if (rng.Uniform(0, 1) < 0.3) continue;  // holes
        pts.push_back(origin + V(i * step, j * step, 0.002 * std::sin(0.3 * i)));
      }
    for (int i = 0; i < 40; ++i)
      pts.push_back(origin +
                    V(rng.Uniform(-0.05, 0.2), rng.Uniform(-0.05, 0.2), rng.Uniform(-0.05, 0.05)));
    std::shuffle(pts.begin(), pts.end(), std::mt19937(static_cast<unsigned>(trial)));
    const double eps = rng.Uniform(0.003, 0.02);
    const size_t min_points = 3 + rng.Index(30);
    ASSERT_EQ(DbscanLabels(pts, eps, min_points), ReferenceDbscan(pts, eps, min_points))
        << "trial " << trial << " step " << step << " eps " << eps << " min_points " << min_points;
  }
}

TEST(PointOps, DbscanLeavesNonFinitePointsAsNoise) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  Points pts;
  for (int i = 0; i < 20; ++i) pts.emplace_back(0.001 * i, 0, 0);
  for (int i = 0; i < 20; ++i) pts.emplace_back(nan, 0, 0);  // a "cell" of 20 would be core
  const std::vector<int> labels = DbscanLabels(pts, 0.01, 5);
  for (int i = 0; i < 20; ++i) EXPECT_EQ(labels[static_cast<size_t>(i)], 0) << i;
  for (int i = 20; i < 40; ++i) EXPECT_EQ(labels[static_cast<size_t>(i)], -1) << i;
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

// The thresholded similarity must decide as the exact value does and give it when it passes.
TEST(PointOps, GeometricSimilarityAtLeastDecidesAsTheExactValue) {
  Rng rng(17, 0);
  for (int trial = 0; trial < 60; ++trial) {
    Points u, v;
    const V shift(rng.Uniform(-0.3, 0.3), rng.Uniform(-0.2, 0.2), 0);
    const int nu = 1 + static_cast<int>(rng.Index(400)), nv = 1 + static_cast<int>(rng.Index(400));
    for (int i = 0; i < nu; ++i) u.push_back(V(rng.Uniform(0, 0.5), rng.Uniform(0, 0.3), 0));
    for (int i = 0; i < nv; ++i)
      v.push_back(shift + V(rng.Uniform(0, 0.3), rng.Uniform(0, 0.3), rng.Uniform(0, 0.01)));
    const double r = rng.Uniform(0.005, 0.05);
    const PointGrid gu(u, r), gv(v, r);
    const Eigen::AlignedBox3d bu = Bounds(u), bv = Bounds(v);
    const double exact = GeometricSimilarity(u, gu, v, gv, r);
    const double exact_uv = Overlap(u, gv, r);
    for (const double t : {0.0, 0.1, 0.25, 0.5, 0.6, exact, exact_uv, 0.9, 1.0, 1.1}) {
      const std::optional<double> got = GeometricSimilarityAtLeast({u, gu, bu}, {v, gv, bv}, r, t);
      ASSERT_EQ(got.has_value(), exact >= t) << "trial " << trial << " t " << t;
      if (got) {
        EXPECT_EQ(*got, exact) << "trial " << trial << " t " << t;
      }
      const std::optional<double> one = OverlapAtLeast(u, {v, gv, bv}, r, t);
      ASSERT_EQ(one.has_value(), exact_uv >= t) << "trial " << trial << " t " << t;
      if (one) {
        EXPECT_EQ(*one, exact_uv);
      }
    }
  }
  const Points none;
  const PointGrid g_none(none, 0.1);
  const Points one_point = {V(0, 0, 0)};
  const PointGrid g_one(one_point, 0.1);
  const Eigen::AlignedBox3d b_one = Bounds(one_point), b_none = Bounds(none);
  EXPECT_EQ(OverlapAtLeast(none, {one_point, g_one, b_one}, 0.1, 0.0), 0.0);
  EXPECT_FALSE(OverlapAtLeast(one_point, {none, g_none, b_none}, 0.1, 0.5));
}

TEST(PointOps, CellIdsNumberKeysInFirstInsertionOrderAcrossGrowth) {
  CellIds ids;
  std::vector<uint64_t> keys;
  Rng rng(23, 0);
  for (int i = 0; i < 5000; ++i) keys.push_back(rng.Index(1u << 30) * 7919u);
  std::vector<uint64_t> distinct;
  for (const uint64_t k : keys) {
    const uint32_t id = ids.Insert(k);
    const auto it = std::find(distinct.begin(), distinct.end(), k);
    if (it == distinct.end()) {
      ASSERT_EQ(id, distinct.size());
      distinct.push_back(k);
    } else {
      ASSERT_EQ(id, static_cast<uint32_t>(it - distinct.begin()));
    }
  }
  EXPECT_EQ(ids.size(), distinct.size());
  for (size_t i = 0; i < distinct.size(); ++i) EXPECT_EQ(ids.Find(distinct[i]), i);
  EXPECT_EQ(ids.Find(3), CellIds::kNone);
}

TEST(PointOps, VoxelDownsampleAveragesPerVoxelInFirstOccurrenceOrder) {
  const Points pts = {V(0.01, 0.01, 0.01), V(0.15, 0.01, 0.01), V(0.03, 0.03, 0.03),
                      V(0.17, 0.03, 0.05)};
  const Points out = VoxelDownsample(pts, 0.1);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_TRUE(out[0].isApprox(V(0.02, 0.02, 0.02)));
  EXPECT_TRUE(out[1].isApprox(V(0.16, 0.02, 0.03)));
}

// Against a plain map (std::floor, sums in input order), for counts around the accumulator's
// batch of 32, with points behind the first one (negative voxel coordinates), points exactly on
// voxel faces and runs that stay in one voxel, as image rows do.
TEST(PointOps, VoxelAccumulatorEqualsPlainVoxelMeans) {
  Rng rng(9);
  for (size_t n : {size_t{1}, size_t{31}, size_t{32}, size_t{33}, size_t{65}, size_t{1000}}) {
    Points pts = {V(0.5, 0.5, 0.5)};
    while (pts.size() < n) {
      const int kind = static_cast<int>(rng.Index(3));
      if (kind == 0) pts.push_back(pts.back() + V(1e-4, 0, 0));  // same voxel, mostly
      if (kind == 1) pts.emplace_back(rng.Uniform(-1, 1), rng.Uniform(-1, 1), rng.Uniform(-1, 1));
      if (kind == 2) pts.emplace_back(0.5 - 0.1 * rng.Int(0, 12), 0.5, 0.5 + 0.1 * rng.Int(-3, 3));
    }
    const double voxel = 0.1;
    std::map<std::array<int64_t, 3>, size_t> id_of;
    Points sums;
    std::vector<int> counts;
    for (const V& p : pts) {
      const V q = (p - pts.front()) / voxel;
      const std::array<int64_t, 3> key = {static_cast<int64_t>(std::floor(q.x())),
                                          static_cast<int64_t>(std::floor(q.y())),
                                          static_cast<int64_t>(std::floor(q.z()))};
      const auto [it, added] = id_of.emplace(key, sums.size());
      if (added) {
        sums.push_back(p);
        counts.push_back(1);
      } else {
        sums[it->second] += p;
        ++counts[it->second];
      }
    }
    Points want;
    for (size_t i = 0; i < sums.size(); ++i) want.push_back(sums[i] / counts[i]);
    VoxelAccumulator voxels(voxel);
    for (const V& p : pts) voxels.Add(p);
    EXPECT_EQ(voxels.Means(), want) << n << " points";
    EXPECT_EQ(VoxelDownsample(pts, voxel), want) << n << " points";
  }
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
