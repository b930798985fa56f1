#include "fungraph/io/rgbd_folder.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>
#include <unordered_map>

#include "fungraph/io/image.h"
#include "io_test_util.h"
#include "support/test_support.h"

namespace fungraph::io {
namespace {
namespace fs = std::filesystem;
using fungraph::testing::ExpectError;
using fungraph::testing::TempDir;
using fungraph::testing::WriteText;

void WriteImages(const fs::path& rgb, const fs::path& depth, uint16_t depth_raw) {
  WriteColorImage(rgb, cv::Mat(6, 8, CV_8UC3, cv::Scalar(1, 2, 3)));
  if (!depth.empty())
    WriteDepthPngMm(depth, cv::Mat(6, 8, CV_32FC1, cv::Scalar(depth_raw / 1000.0)));
}

const char* kPose10 =
    "0.9999 0.0002 0 0.5\n"
    "-0.0002 1.0001 0 -0.25\n"
    "0 0 1 2\n"
    "0 0 0 1\n";

fs::path WriteSevenScenes(const TempDir& tmp) {
  const fs::path dir = tmp / "kitchen";
  fs::create_directories(dir);
  WriteText(dir / "camera-intrinsics.txt", "5.85e+00 0 4\n0 5.85e+00 3\n0 0 1\n");
  for (const std::string n : {"000000", "000010", "000020", "000030"}) {
    const std::string stem = (dir / ("frame-" + n)).string();
    WriteImages(stem + ".color.jpg", n == "000030" ? fs::path() : fs::path(stem + ".depth.png"),
                1500);
    if (n == "000000") WriteText(stem + ".pose.txt", "1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n");
    if (n == "000010" || n == "000030") WriteText(stem + ".pose.txt", kPose10);
  }
  return dir;
}

TEST(SevenScenesFolder, ReadsFramesIntrinsicsAndCameraToWorldPoses) {
  TempDir tmp;
  const fs::path dir = WriteSevenScenes(tmp);
  const auto seq = OpenRgbdFolder(dir);
  EXPECT_EQ(seq->name(), "kitchen/7scenes");
  ASSERT_EQ(seq->size(), 2u);
  EXPECT_EQ(seq->info(0).frame_id, "000000");
  EXPECT_EQ(seq->info(1).frame_id, "000010");
  EXPECT_DOUBLE_EQ(seq->info(1).timestamp_s, 10.0 / 30);
  const PinholeIntrinsics& k = seq->info(1).intrinsics;
  EXPECT_EQ(k.width, 8);  // from the first colour image
  EXPECT_EQ(k.height, 6);
  EXPECT_EQ(k.fx, 5.85);
  EXPECT_EQ(k.cx, 4);
  EXPECT_EQ(k.cy, 3);
  // Camera-to-world as stored; the rotation is re-orthonormalised by default.
  const Eigen::Isometry3d& pose = seq->info(1).world_from_cam;
  EXPECT_EQ(pose.translation(), Eigen::Vector3d(0.5, -0.25, 2));
  EXPECT_LT((pose.linear() * pose.linear().transpose() - Eigen::Matrix3d::Identity())
                .cwiseAbs()
                .maxCoeff(),
            1e-12);
  EXPECT_NEAR(pose.linear()(0, 1), 0.0002, 1e-4);
  EXPECT_EQ(seq->skipped().size(), 2u);
  EXPECT_EQ(seq->skipped()[0].frame_id, "000020");
  EXPECT_EQ(seq->skipped()[0].reason, "no pose");
  EXPECT_EQ(seq->skipped()[1].reason, "no depth");
  EXPECT_FLOAT_EQ(seq->Load(0).depth_m.at<float>(0, 0), 1.5f);

  RgbdFolderOptions raw;
  raw.orthonormalize_rotations = false;
  raw.depth_metres_per_unit = 0.0001;
  raw.intrinsics = PinholeIntrinsics{0, 0, 7, 7, 4, 3};
  const auto raw_seq = OpenRgbdFolder(dir, raw);
  EXPECT_EQ(raw_seq->info(1).world_from_cam.linear()(1, 1), 1.0001);
  EXPECT_EQ(raw_seq->info(1).intrinsics.fx, 7);
  EXPECT_EQ(raw_seq->info(1).intrinsics.width, 8);
  EXPECT_FLOAT_EQ(raw_seq->Load(0).depth_m.at<float>(0, 0), 0.15f);
}

TEST(SevenScenesFolder, BadPoseAndIntrinsicsNameFileAndValue) {
  TempDir tmp;
  const fs::path dir = WriteSevenScenes(tmp);
  WriteText(dir / "frame-000010.pose.txt", "1 0 0 0\n0 1 0 nan\n0 0 1 0\n0 0 0 1\n");
  ExpectError([&] { OpenRgbdFolder(dir); }, ErrorKind::kBadInput, {"frame-000010.pose.txt", "nan"});
  WriteText(dir / "frame-000010.pose.txt", "1 0 0 0\n0 1 0 0\n0 0 1 0\n");
  ExpectError([&] { OpenRgbdFolder(dir); }, ErrorKind::kBadInput,
              {"frame-000010.pose.txt", "16", "found 12"});
  WriteText(dir / "frame-000010.pose.txt", "2 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n");
  ExpectError([&] { OpenRgbdFolder(dir); }, ErrorKind::kBadInput,
              {"frame-000010.pose.txt", "not a rotation"});
  WriteText(dir / "frame-000010.pose.txt", kPose10);
  fs::remove(dir / "camera-intrinsics.txt");
  ExpectError([&] { OpenRgbdFolder(dir); }, ErrorKind::kMissingInput, {"camera-intrinsics.txt"});
  ExpectError([&] { OpenRgbdFolder(tmp / "nothing"); }, ErrorKind::kMissingInput, {"nothing"});
  fs::create_directories(tmp / "empty");
  ExpectError([&] { OpenRgbdFolder(tmp / "empty"); }, ErrorKind::kBadInput,
              {"empty", "7-Scenes", "TUM"});
}

TEST(TumFolder, AssociatesNearestTimestampsAndReadsQuaternionPoses) {
  TempDir tmp;
  const fs::path dir = tmp / "tum";
  fs::create_directories(dir / "rgb");
  fs::create_directories(dir / "depth");
  WriteText(dir / "rgb.txt",
            "# color images\n# file\n# timestamp filename\n"
            "1.000000 rgb/1.000000.png\n2.000000 rgb/2.000000.png\n3.000000 rgb/3.000000.png\n");
  WriteText(dir / "depth.txt",
            "# depth\n1.010000 depth/1.010000.png\n2.500000 depth/2.500000.png\n"
            "3.000000 depth/3.000000.png\n");
  // 90 degrees about z: q = (w, x, y, z) = (cos 45, 0, 0, sin 45), written tx ty tz qx qy qz qw.
  WriteText(dir / "groundtruth.txt",
            "# ground truth\n0.995 1 2 3 0 0 0.7071067811865476 0.7071067811865476\n"
            "2.001 0 0 0 0 0 0 1\n3.100 0 0 0 0 0 0 1\n");
  for (const std::string ts : {"1.000000", "2.000000", "3.000000"})
    WriteImages(dir / "rgb" / (ts + ".png"), {}, 0);
  for (const std::string ts : {"1.010000", "2.500000", "3.000000"})
    WriteDepthPngMm(dir / "depth" / (ts + ".png"), cv::Mat(6, 8, CV_32FC1, cv::Scalar(1.0)));
  ExpectError([&] { OpenRgbdFolder(dir); }, ErrorKind::kMissingInput,
              {"camera-intrinsics.txt", "TUM"});
  RgbdFolderOptions options;
  options.intrinsics = PinholeIntrinsics{0, 0, 525, 525, 319.5, 239.5};
  options.depth_metres_per_unit = 1.0 / 5000;
  const auto seq = OpenRgbdFolder(dir, options);
  EXPECT_EQ(seq->name(), "tum/tum");
  ASSERT_EQ(seq->size(), 1u);
  EXPECT_EQ(seq->info(0).frame_id, "1.000000");
  EXPECT_EQ(seq->info(0).depth_path, (dir / "depth/1.010000.png").string());
  const Eigen::Vector3d x_in_world = seq->info(0).world_from_cam * Eigen::Vector3d(1, 0, 0);
  EXPECT_NEAR((x_in_world - Eigen::Vector3d(1, 3, 3)).norm(), 0, 1e-12);
  ASSERT_EQ(seq->skipped().size(), 2u);
  EXPECT_EQ(seq->skipped()[0].reason, "no depth");                       // nearest depth 0.5 s away
  EXPECT_EQ(seq->skipped()[1].reason, "no pose");                        // nearest pose 0.1 s away
  EXPECT_FLOAT_EQ(seq->Load(0).depth_m.at<float>(0, 0), 1000 / 5000.f);  // 1000 stored units
  WriteText(dir / "groundtruth.txt", "0.995 1 2 3 0 0 0\n");
  ExpectError([&] { OpenRgbdFolder(dir, options); }, ErrorKind::kBadInput,
              {"groundtruth.txt:1", "8 columns"});
}

// Median distance from each point of `a` to its nearest neighbour in `b` (grid of `cell_m`; points
// with no neighbour within one cell count as `cell_m`).
double MedianNearestDistance(const std::vector<Eigen::Vector3d>& a,
                             const std::vector<Eigen::Vector3d>& b, double cell_m) {
  const auto key = [&](const Eigen::Vector3d& p, int dx, int dy, int dz) {
    const int64_t x = static_cast<int64_t>(std::floor(p.x() / cell_m)) + dx;
    const int64_t y = static_cast<int64_t>(std::floor(p.y() / cell_m)) + dy;
    const int64_t z = static_cast<int64_t>(std::floor(p.z() / cell_m)) + dz;
    return (x * 73856093) ^ (y * 19349663) ^ (z * 83492791);
  };
  std::unordered_multimap<int64_t, size_t> grid;
  for (size_t i = 0; i < b.size(); ++i) grid.emplace(key(b[i], 0, 0, 0), i);
  std::vector<double> d;
  for (const auto& p : a) {
    double best = cell_m;
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          const auto range = grid.equal_range(key(p, dx, dy, dz));
          for (auto it = range.first; it != range.second; ++it)
            best = std::min(best, (b[it->second] - p).norm());
        }
    d.push_back(best);
  }
  std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
  return d[d.size() / 2];
}

TEST(RealSevenScenes, FramesZeroAndTenOverlapInTheWorld) {
  const auto dir = fungraph::testing::SharedDataDir("7scenes-redkitchen");
  FUNGRAPH_REQUIRE_SHARED(dir, "7scenes-redkitchen");
  const auto seq = OpenRgbdFolder(dir);
  ASSERT_EQ(seq->size(), 50u);
  EXPECT_TRUE(seq->skipped().empty());
  EXPECT_EQ(seq->info(1).frame_id, "000010");
  const PinholeIntrinsics& k = seq->info(0).intrinsics;
  EXPECT_EQ(k, (PinholeIntrinsics{640, 480, 585, 585, 320, 240}));
  const Frame f0 = seq->Load(0), f10 = seq->Load(1);
  EXPECT_EQ(f0.depth_m.size(), cv::Size(640, 480));
  EXPECT_EQ(f0.rgb.size(), cv::Size(640, 480));
  EXPECT_EQ(cv::countNonZero(f0.depth_m == 0), 33257);  // SOURCES.md: frame 0 has 33,257 zeros
  const auto p0 = DepthToWorldPoints(f0.depth_m, k, f0.info.world_from_cam, cv::Mat(), 8);
  const auto p10 = DepthToWorldPoints(f10.depth_m, k, f10.info.world_from_cam, cv::Mat(), 2);
  ASSERT_GT(p0.size(), 1000u);
  const double median = MedianNearestDistance(p0, p10, 0.1);
  EXPECT_LT(median, 0.03) << "median nearest-neighbour distance " << median << " m";
  // Control: the inverse pose interpretation must not overlap as well.
  const auto q0 = DepthToWorldPoints(f0.depth_m, k, f0.info.world_from_cam.inverse(), cv::Mat(), 8);
  const auto q10 =
      DepthToWorldPoints(f10.depth_m, k, f10.info.world_from_cam.inverse(), cv::Mat(), 2);
  const double wrong = MedianNearestDistance(q0, q10, 0.1);
  EXPECT_GT(wrong, median * 2) << "inverse poses give " << wrong << " m, correct " << median
                               << " m";
}

}  // namespace
}  // namespace fungraph::io
