#include "fungraph/io/camera_files.h"

#include <gtest/gtest.h>

#include <cmath>
#include <sstream>

#include "io_test_util.h"
#include "support/eigen_matchers.h"
#include "support/test_support.h"

namespace fungraph::io {
namespace {
using fungraph::testing::EigenNear;
using fungraph::testing::ExpectError;
using fungraph::testing::IsometryNear;

TEST(Traj, ParsesWorldToCameraPoses) {
  // Rotation of +90 degrees about z, then translation (1, 2, 3): p_cam = R p_world + t.
  std::istringstream in("3081.960 0 0 1.5707963267948966 1 2 3\n\n  3082.060 0 0 0 0 0 0  \r\n");
  const auto poses = ReadTraj(in, "hires_poses.traj");
  ASSERT_EQ(poses.size(), 2u);
  EXPECT_EQ(poses[0].timestamp_text, "3081.960");
  EXPECT_DOUBLE_EQ(poses[0].timestamp_s, 3081.96);
  const Eigen::Vector3d p_cam = poses[0].cam_from_world * Eigen::Vector3d(1, 0, 0);
  EXPECT_THAT(p_cam, EigenNear(Eigen::Vector3d(1, 3, 3), 1e-12));
  // Camera centre in the world: -R^T t = -(2, -1, 3).
  const Eigen::Vector3d centre = poses[0].cam_from_world.inverse().translation();
  EXPECT_THAT(centre, EigenNear(Eigen::Vector3d(-2, 1, -3), 1e-12));
  EXPECT_EQ(poses[1].timestamp_text, "3082.060");
  EXPECT_THAT(poses[1].cam_from_world, IsometryNear(Eigen::Isometry3d::Identity(), 1e-12));
}

TEST(Traj, RoundTripsThroughStreamAndFile) {
  std::vector<TrajPose> poses(3);
  for (int i = 0; i < 3; ++i) {
    poses[i].timestamp_text = FormatTimestamp(100 + 0.1 * i);
    poses[i].timestamp_s = 100 + 0.1 * i;
    poses[i].cam_from_world =
        IsometryFromAxisAngle({0.1 * i, -0.2, 0.3 + i}, {90.5, -3.25, 0.125 * i});
  }
  poses[0].timestamp_text = "100.000";  // trailing zeros kept
  std::stringstream s;
  WriteTraj(s, poses);
  const auto back = ReadTraj(s, "s");
  ASSERT_EQ(back.size(), 3u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(back[i].timestamp_text, poses[i].timestamp_text);
    EXPECT_NEAR(
        (back[i].cam_from_world.matrix() - poses[i].cam_from_world.matrix()).cwiseAbs().maxCoeff(),
        0, 1e-8);
  }
  fungraph::testing::TempDir dir;
  WriteTraj(dir / "p.traj", poses);
  EXPECT_EQ(ReadTraj(dir / "p.traj").size(), 3u);
}

TEST(Traj, WrongColumnCountNamesFileLineAndText) {
  std::istringstream in("1.000 0 0 0 0 0 0\n2.000 0 0 0 0 0\n");
  ExpectError([&] { ReadTraj(in, "lowres_poses.traj"); }, ErrorKind::kBadInput,
              {"lowres_poses.traj:2", "7 columns", "found 6", "2.000 0 0 0 0 0"});
}

TEST(Traj, NonFiniteAndGarbageNumbersNameFileLineAndToken) {
  std::istringstream nan_in("1.000 0 0 0 0 0 0\n\n2.000 0 nan 0 0 0 0\n");
  ExpectError([&] { ReadTraj(nan_in, "hires_poses.traj"); }, ErrorKind::kBadInput,
              {"hires_poses.traj:3", "non-finite", "nan"});
  std::istringstream inf_in("1.000 0 0 0 0 0 inf\n");
  ExpectError([&] { ReadTraj(inf_in, "hires_poses.traj"); }, ErrorKind::kBadInput,
              {"hires_poses.traj:1", "inf"});
  std::istringstream bad_in("1.000 0 0 0 0 0 1.2.3\n");
  ExpectError([&] { ReadTraj(bad_in, "hires_poses.traj"); }, ErrorKind::kBadInput,
              {"hires_poses.traj:1", "1.2.3"});
  ExpectError([] { ReadTraj(std::filesystem::path("/nonexistent/hires_poses.traj")); },
              ErrorKind::kMissingInput, {"/nonexistent/hires_poses.traj"});
}

TEST(Traj, EmptyFilesAndAbsurdValuesAreBadInput) {
  std::istringstream empty("# only a comment\n\n");
  ExpectError([&] { ReadTraj(empty, "hires_poses.traj"); }, ErrorKind::kBadInput,
              {"hires_poses.traj", "no pose rows"});
  std::istringstream far("1.0 0 0 0 1e300 0 0\n");
  ExpectError([&] { ReadTraj(far, "hires_poses.traj"); }, ErrorKind::kBadInput,
              {"hires_poses.traj:1", "column 5", "1e300"});
  // The timestamp column is not a coordinate: large values are fine.
  std::istringstream late("2000000000.5 0 0 0 1 2 3\n");
  EXPECT_EQ(ReadTraj(late, "t.traj").size(), 1u);
}

TEST(Pincam, ParsesAndRoundTrips) {
  std::istringstream in("1920 1440 1439.5 1440.25 959.5 719.75\n");
  const PinholeIntrinsics k = ReadPincam(in, "a.pincam");
  EXPECT_EQ(k.width, 1920);
  EXPECT_EQ(k.height, 1440);
  EXPECT_EQ(k.fx, 1439.5);
  EXPECT_EQ(k.fy, 1440.25);
  EXPECT_EQ(k.cx, 959.5);
  EXPECT_EQ(k.cy, 719.75);
  std::istringstream float_sizes("256.0 192.0 211.9 211.9 127.7 95.3");
  EXPECT_EQ(ReadPincam(float_sizes, "b.pincam").width, 256);
  PinholeIntrinsics odd{256, 192, 211.94823, 211.9 + 1e-9, 0.1 + 0.2, 95.3};
  std::stringstream s;
  WritePincam(s, odd);
  EXPECT_EQ(ReadPincam(s, "s"), odd);  // shortest round-trip formatting is exact
}

TEST(Pincam, ErrorsNameFileAndValue) {
  std::istringstream five("1920 1440 1 1 1");
  ExpectError([&] { ReadPincam(five, "v_1.000.pincam"); }, ErrorKind::kBadInput,
              {"v_1.000.pincam", "6 numbers", "found 5"});
  std::istringstream nan_in("1920 1440 nan 1 1 1");
  ExpectError([&] { ReadPincam(nan_in, "v_1.000.pincam"); }, ErrorKind::kBadInput,
              {"v_1.000.pincam", "nan"});
  std::istringstream frac("1920.5 1440 1 1 1 1");
  ExpectError([&] { ReadPincam(frac, "v_1.000.pincam"); }, ErrorKind::kBadInput,
              {"v_1.000.pincam", "width", "1920.5"});
}

TEST(Timestamps, FormatKeepsThreeDecimalsAndTrailingZeros) {
  EXPECT_EQ(FormatTimestamp(3081.96), "3081.960");
  EXPECT_EQ(FormatTimestamp(12.0), "12.000");
  EXPECT_EQ(FormatTimestamp(0.0005 + 1e-12), "0.001");
}

}  // namespace
}  // namespace fungraph::io
