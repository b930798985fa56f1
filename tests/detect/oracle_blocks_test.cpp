// The oracle's per-frame shortcuts against the plain computations they replace: block projection
// (frustum and depth-tile culling) against dataset::ProjectPointSet on the whole set, and the
// instance index's masks against (instance_ids == id).
#include "fungraph/detect/oracle_blocks.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <array>
#include <limits>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "fungraph/core/camera.h"

namespace fungraph::detect {
namespace {

// A room-sized cloud 90 m from the origin (as SceneFun3D scans sit), seen by a 96x72 camera from
// poses all around it, with a depth image rendered from a random subset of the points (so most
// points are hidden, some agree with the depth, some lie just beyond the tolerance) and holes.
struct RandomScene {
  std::vector<Eigen::Vector3d> points;
  std::vector<std::vector<uint32_t>> sets;
  explicit RandomScene(uint32_t seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(-2.0, 2.0);
    const Eigen::Vector3d origin(90, -40, 1.5);
    for (int i = 0; i < 20000; ++i)
      points.push_back(origin + Eigen::Vector3d(u(rng), u(rng), u(rng)));
    // Sets: compact clusters, a scattered one, one with out-of-range indices, an empty one.
    for (int s = 0; s < 12; ++s) {
      std::vector<uint32_t> set;
      const Eigen::Vector3d c = origin + Eigen::Vector3d(u(rng), u(rng), u(rng));
      for (uint32_t i = 0; i < points.size(); ++i)
        if ((points[i] - c).norm() < 0.6) set.push_back(i);
      sets.push_back(set);
    }
    std::vector<uint32_t> scattered, bad;
    for (uint32_t i = 0; i < points.size(); i += 7) scattered.push_back(i);
    bad = {3, 5, 1000000, 7, 4000000};
    sets.push_back(scattered);
    sets.push_back(bad);
    sets.push_back({});
  }
};

// 96 x 72 by default; another width checks the depth tiles of a partial last column.
FrameInfo CameraAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target, int width = 96,
                   int height = 72) {
  FrameInfo info;
  info.frame_id = "1.000";
  info.intrinsics = {width, height, 80, 80, (width - 1) / 2.0, (height - 1) / 2.0};
  const Eigen::Vector3d z = (target - eye).normalized();
  const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ()).normalized();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d r;
  r.col(0) = x, r.col(1) = y, r.col(2) = z;
  info.world_from_cam = Eigen::Isometry3d::Identity();
  info.world_from_cam.linear() = r;
  info.world_from_cam.translation() = eye;
  return info;
}

// Nearest point per pixel of every k-th point, offset by up to 0.15 m; some holes, and some
// pixels a decoder should never give but a depth image may hold (NaN, infinity, negative).
cv::Mat RenderDepth(const RandomScene& scene, const FrameInfo& info, std::mt19937& rng) {
  cv::Mat depth(info.intrinsics.height, info.intrinsics.width, CV_32FC1, cv::Scalar(0.0f));
  const Eigen::Isometry3d cam_from_world = info.world_from_cam.inverse();
  std::uniform_real_distribution<double> offset(-0.15, 0.15);
  for (size_t i = 0; i < scene.points.size(); i += 3) {
    const Eigen::Vector3d p = cam_from_world * scene.points[i];
    if (p.z() <= 0.05) continue;
    const int c = PixelIndex(info.intrinsics.fx * p.x() / p.z() + info.intrinsics.cx);
    const int r = PixelIndex(info.intrinsics.fy * p.y() / p.z() + info.intrinsics.cy);
    if (!InsideImage(info.intrinsics, c, r)) continue;
    float& d = depth.at<float>(r, c);
    const float z = static_cast<float>(p.z() + offset(rng));
    if (d == 0 || z < d) d = z;
  }
  const int w = info.intrinsics.width, h = info.intrinsics.height;
  const std::array<float, 4> bad = {0.f, std::numeric_limits<float>::quiet_NaN(),
                                    std::numeric_limits<float>::infinity(), -1.f};
  for (int k = 0; k < 40; ++k)
    depth.at<float>(static_cast<int>(rng() % h), static_cast<int>(rng() % w)) = bad[k % 4];
  return depth;
}

TEST(PointSetBlocks, ProjectsLikeTheWholeSetFromEveryPose) {
  for (uint32_t seed = 1; seed <= 3; ++seed) {
    const RandomScene scene(seed);
    std::vector<std::span<const uint32_t>> spans(scene.sets.begin(), scene.sets.end());
    const PointSetBlocks blocks(scene.points, spans, 0.3);
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    const Eigen::Vector3d centre(90, -40, 1.5);
    size_t visible_sets = 0;
    for (int pose = 0; pose < 30; ++pose) {
      // Inside the cloud, at its edge and outside it, looking anywhere.
      const Eigen::Vector3d eye =
          centre + (pose % 3 + 0.5) * Eigen::Vector3d(u(rng), u(rng), 0.3 * u(rng));
      const Eigen::Vector3d target = centre + 2 * Eigen::Vector3d(u(rng), u(rng), u(rng));
      const FrameInfo info = pose % 4 == 3 ? CameraAt(eye, target, 101, 75) : CameraAt(eye, target);
      const cv::Mat depth = RenderDepth(scene, info, rng);
      dataset::ProjectionOptions o;
      o.depth_tolerance_m = pose % 2 ? 0.1 : 0.02;
      const FrameCull cull(info, depth, o);
      for (size_t s = 0; s < scene.sets.size(); ++s) {
        const auto whole =
            dataset::ProjectPointSet(scene.points, scene.sets[s], info, depth, o, true);
        const auto fast = blocks.Project(s, scene.points, info, depth, o, cull, true);
        ASSERT_EQ(fast.num_points, whole.num_points) << "set " << s << " pose " << pose;
        ASSERT_EQ(fast.num_out_of_range, whole.num_out_of_range);
        ASSERT_EQ(fast.num_visible, whole.num_visible) << "set " << s << " pose " << pose;
        ASSERT_EQ(fast.visible_fraction, whole.visible_fraction);
        ASSERT_EQ(fast.box_px, whole.box_px);
        ASSERT_EQ(fast.visible_pixels, whole.visible_pixels);
        visible_sets += whole.num_visible > 0;
      }
    }
    EXPECT_GT(visible_sets, 20u);  // the comparison saw visible sets, not only empty ones
  }
}

TEST(PointSetBlocks, SkipsBlocksOutOfViewAndHiddenOnes) {
  // A wall of depth 1 m in front of the camera hides a cluster 3 m away; a cluster behind the
  // camera is out of view; a cluster on the wall is seen.
  FrameInfo info = CameraAt({0, 0, 0}, {0, 1, 0});
  const cv::Mat depth(72, 96, CV_32FC1, cv::Scalar(1.0f));
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < 100; ++i) {
    points.emplace_back(0.01 * (i % 10), 3.0, 0.01 * (i / 10));   // hidden
    points.emplace_back(0.01 * (i % 10), -2.0, 0.01 * (i / 10));  // behind
    points.emplace_back(0.01 * (i % 10), 1.0, 0.01 * (i / 10));   // on the wall
  }
  const dataset::ProjectionOptions o;
  const FrameCull cull(info, depth, o);
  const auto box = [&](int which) {
    Eigen::AlignedBox3d b;
    for (size_t i = static_cast<size_t>(which); i < points.size(); i += 3) b.extend(points[i]);
    return b;
  };
  EXPECT_TRUE(cull.Skip(box(0)));
  EXPECT_TRUE(cull.Skip(box(1)));
  EXPECT_FALSE(cull.Skip(box(2)));
  // Invalid depth that counts as visible: nothing is hidden any more.
  dataset::ProjectionOptions accept = o;
  accept.invalid_depth_is_visible = true;
  EXPECT_FALSE(FrameCull(info, depth, accept).Skip(box(0)));
}

// Rectangles of ids 1..6 (and two large ids) at random places, up to max_side pixels a side.
cv::Mat RandomInstanceImage(int width, int height, int max_side, std::mt19937& rng) {
  cv::Mat ids(height, width, CV_16UC1, cv::Scalar(0));
  const std::array<uint16_t, 8> values = {1, 2, 3, 4, 5, 6, 40000, 65535};
  for (int k = 0; k < 30; ++k) {
    const int rw = 1 + static_cast<int>(rng() % static_cast<uint32_t>(max_side));
    const int rh = 1 + static_cast<int>(rng() % static_cast<uint32_t>(max_side));
    const int x = static_cast<int>(rng() % static_cast<uint32_t>(width - rw + 1));
    const int y = static_cast<int>(rng() % static_cast<uint32_t>(height - rh + 1));
    ids(cv::Rect(x, y, rw, rh)).setTo(values[rng() % values.size()]);
  }
  ids(cv::Rect(width - 3, 0, 3, height)).setTo(5);  // runs that end at the row's end
  return ids;
}

void ExpectMasksEqualComparisons(const cv::Mat& ids) {
  const InstanceIndex index(ids);
  const std::vector<std::vector<uint16_t>> queries = {{1}, {2, 3},     {0, 4},  {6, 6, 1},   {9},
                                                      {0}, {40000, 1}, {65535}, {5, 2, 3, 4}};
  for (const auto& q : queries) {
    cv::Mat expected = cv::Mat::zeros(ids.size(), CV_8UC1);
    for (uint16_t id : q)
      if (id != 0) expected |= (ids == id);
    const cv::Mat mask = index.Mask(q);
    if (cv::countNonZero(expected) == 0) {
      EXPECT_TRUE(mask.empty());
      EXPECT_EQ(index.Bounds(q).area(), 0);
      continue;
    }
    ASSERT_FALSE(mask.empty());
    EXPECT_EQ(cv::countNonZero(mask != expected), 0);
    EXPECT_EQ(index.Bounds(q), cv::boundingRect(expected));
  }
  for (const uint16_t id : {0, 1, 2, 3, 4, 5, 6, 7, 40000, 65535})
    EXPECT_EQ(index.Count(id), id == 0 ? 0u : static_cast<size_t>(cv::countNonZero(ids == id)));
  EXPECT_EQ(InstanceIndex(cv::Mat()).Count(1), 0u);
}

TEST(FrameCull, EveryDepthPixelOfATileCounts) {
  // A wall at 1 m with one pixel at 3 m, where a point 3 m away projects: that point is visible,
  // whichever pixel of its tile it is (101 columns: the last tile is partial); with the pixel
  // invalid it may not be called hidden either; with the wall there, it is.
  const FrameInfo info = CameraAt({0, 0, 0}, {0, 1, 0}, 101, 75);
  const dataset::ProjectionOptions o;
  for (int r : {0, 17, 74})
    for (int c = 0; c < 101; ++c) {
      const Eigen::Vector3d p = info.world_from_cam * BackProject(info.intrinsics, c, r, 3.0);
      const Eigen::AlignedBox3d box(p, p);
      cv::Mat depth(75, 101, CV_32FC1, cv::Scalar(1.0f));
      depth.at<float>(r, c) = 3.0f;
      ASSERT_FALSE(FrameCull(info, depth, o).Skip(box)) << "pixel " << c << "," << r;
      ASSERT_EQ(dataset::ProjectPointSet({p}, std::vector<uint32_t>{0}, info, depth, o).num_visible,
                1u);
      depth.at<float>(r, c) = std::numeric_limits<float>::quiet_NaN();
      ASSERT_FALSE(FrameCull(info, depth, o).Skip(box)) << "pixel " << c << "," << r;
      depth.at<float>(r, c) = 1.0f;
      ASSERT_TRUE(FrameCull(info, depth, o).Skip(box)) << "pixel " << c << "," << r;
    }
}

TEST(InstanceIndex, MasksEqualTheUnionOfComparisons) {
  std::mt19937 rng(5);
  // Small rectangles, and wide ones in an odd width (rows of 16 pixels at a time and the rest).
  for (const auto& [w, h, side] : {std::array{80, 60, 10}, std::array{83, 61, 40}})
    ExpectMasksEqualComparisons(RandomInstanceImage(w, h, side, rng));
}

}  // namespace
}  // namespace fungraph::detect
