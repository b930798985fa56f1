#include "fungraph/io/scenefun3d_scene.h"

#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include "fungraph/io/camera_files.h"
#include "fungraph/io/image.h"
#include "fungraph/io/npy.h"
#include "fungraph/io/ply.h"
#include "io_test_util.h"
#include "support/test_support.h"

namespace fungraph::io {
namespace {
namespace fs = std::filesystem;
using fungraph::testing::ExpectError;
using fungraph::testing::TempDir;

const std::string kVisit = "420673";
const std::string kVideo = "42445198";

Eigen::Isometry3d Pose(double angle, const Eigen::Vector3d& t) {
  return IsometryFromAxisAngle(Eigen::Vector3d(0.3, -0.5, 0.8).normalized() * angle, t);
}

// arkit_from_laser, the content of <video>_transform.npy.
Eigen::Isometry3d ArkitFromLaser() { return Pose(0.7, {3, -90, 1.5}); }

void WriteFrame(const fs::path& video_dir, const std::string& sub, const std::string& ts,
                const std::string& ext, float depth_m) {
  cv::Mat bgr(6, 8, CV_8UC3, cv::Scalar(10, 20, 30));
  WriteColorImage(video_dir / sub / (kVideo + "_" + ts + ext), bgr);
  if (depth_m > 0) {
    const std::string depth_sub = sub == "hires_wide" ? "hires_depth" : "lowres_depth";
    WriteDepthPngMm(video_dir / depth_sub / (kVideo + "_" + ts + ".png"),
                    cv::Mat(6, 8, CV_32FC1, cv::Scalar(depth_m)));
  }
}

void WriteIntrinsics(const fs::path& video_dir, const std::string& sub, const std::string& ts,
                     double fx) {
  WritePincam(video_dir / sub / (kVideo + "_" + ts + ".pincam"),
              PinholeIntrinsics{8, 6, fx, fx, 4, 3});
}

TrajPose Row(const std::string& ts, const Eigen::Isometry3d& cam_from_world) {
  TrajPose p;
  p.timestamp_text = ts;
  p.timestamp_s = std::stod(ts);
  p.cam_from_world = cam_from_world;
  return p;
}

// A visit written with our writers in the layout of FORMATS.md §1.
fs::path WriteVisit(const fs::path& root) {
  const fs::path visit = root / kVisit;
  PointCloud scan;
  for (int i = 0; i < 20; ++i) scan.positions.emplace_back(i, 0.5 * i, 90 + 0.1 * i);
  WritePly(visit / (kVisit + "_laser_scan.ply"), scan);
  SceneAnnotations a;
  a.visit_id = kVisit;
  a.annotations.push_back({"a1", {1, 2, 3}, Affordance::kHookPull});
  a.annotations.push_back({"a2", {19}, Affordance::kExclude});
  WriteAnnotations(visit / (kVisit + "_annotations.json"), a);
  WriteDescriptions(visit / (kVisit + "_descriptions.json"),
                    {kVisit, {{"d1", {"a1"}, "Open the drawer"}}});
  std::vector<uint8_t> crop(20, 1);
  crop[0] = 0;
  WriteNpyMask(visit / (kVisit + "_crop_mask.npy"), crop);

  const fs::path video = visit / kVideo;
  fs::create_directories(video);
  // hires: exact timestamp strings.
  //   10.000 complete; 10.100 no depth; 10.200 no pose; 10.300 no intrinsics; 10.400 pose row
  //   written "10.4" (not the same string: no pose); 10.500 complete.
  for (const std::string ts : {"10.500", "10.000", "10.100", "10.200", "10.300", "10.400"})
    WriteFrame(video, "hires_wide", ts, ".jpg", ts == "10.100" ? 0.f : 1.5f);
  for (const std::string ts : {"10.000", "10.100", "10.200", "10.400", "10.500"})
    WriteIntrinsics(video, "hires_wide_intrinsics", ts, 5.0);
  WriteTraj(video / "hires_poses.traj",
            {Row("10.000", Pose(0.1, {1, 2, 3})), Row("10.100", Pose(0.2, {1, 2, 3})),
             Row("10.300", Pose(0.3, {1, 2, 3})), Row("10.4", Pose(0.4, {1, 2, 3})),
             Row("10.500", Pose(0.5, {4, 5, 6}))});
  // lowres (ARKit): rows rounded to 3 decimals; intrinsics may be named 1 ms off.
  //   20.000 pose 20.0004, intrinsics exact; 20.017 pose 20.0166, intrinsics at 20.016;
  //   20.033 no pose; 20.050 intrinsics only at 20.052 (2 ms off: no intrinsics);
  //   20.067 pose 20.067, intrinsics at 20.068.
  for (const std::string ts : {"20.000", "20.017", "20.033", "20.050", "20.067"})
    WriteFrame(video, "lowres_wide", ts, ".png", 2.0f);
  WriteIntrinsics(video, "lowres_wide_intrinsics", "20.000", 2.0);
  WriteIntrinsics(video, "lowres_wide_intrinsics", "20.016", 2.5);
  WriteIntrinsics(video, "lowres_wide_intrinsics", "20.033", 2.0);
  WriteIntrinsics(video, "lowres_wide_intrinsics", "20.052", 2.0);
  WriteIntrinsics(video, "lowres_wide_intrinsics", "20.068", 3.0);
  WriteTraj(video / "lowres_poses.traj",
            {Row("20.0004", Pose(0.6, {0, 1, 0})), Row("20.0166", Pose(0.7, {0, 1, 1})),
             Row("20.0500", Pose(0.8, {0, 0, 1})), Row("20.067", Pose(0.9, {1, 0, 1}))});
  WriteNpyMatrix4d(video / (kVideo + "_transform.npy"), ArkitFromLaser().matrix());
  ObjectBox box;
  box.label = "cabinet";
  box.box.world_from_box.translation() = Eigen::Vector3d(1, 2, 3);
  box.box.extent_m = {1, 2, 3};
  Write3dodAnnotation(video / (kVideo + "_3dod_annotation.json"), {box});
  fs::create_directories(visit / "notavideo");
  return visit;
}

std::vector<std::string> Reasons(const Sequence& s) {
  std::vector<std::string> out;
  for (const auto& k : s.skipped()) out.push_back(k.frame_id + ":" + k.reason);
  return out;
}

bool Near(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return (a.matrix() - b.matrix()).cwiseAbs().maxCoeff() < 1e-7;
}

TEST(SceneFun3DScene, ReadsSceneAssets) {
  TempDir tmp;
  WriteVisit(tmp.path());
  const SceneFun3DScene scene = SceneFun3DScene::Open(tmp.path(), kVisit);
  EXPECT_EQ(scene.visit_id(), kVisit);
  EXPECT_EQ(scene.video_ids(), std::vector<std::string>{kVideo});
  EXPECT_EQ(scene.LaserScanVertexCount(), 20u);
  EXPECT_EQ(scene.ReadLaserScan().positions[3], Eigen::Vector3d(3, 1.5, 90.3));
  const auto crop = scene.ReadCropMask(20);
  EXPECT_EQ(crop[0], 0);
  EXPECT_EQ(crop[1], 1);
  ExpectError([&] { scene.ReadCropMask(21); }, ErrorKind::kBadInput,
              {"420673_crop_mask.npy", "20", "21"});
  const auto annotations = scene.ReadAnnotations(20);
  ASSERT_EQ(annotations.annotations.size(), 2u);
  EXPECT_EQ(annotations.annotations[0].label, Affordance::kHookPull);
  ExpectError([&] { scene.ReadAnnotations(19); }, ErrorKind::kBadInput,
              {"420673_annotations.json", "a2", "19"});
  EXPECT_EQ(scene.ReadDescriptions().descriptions.at(0).text, "Open the drawer");
  EXPECT_FALSE(scene.HasMotions());
  EXPECT_TRUE(Near(scene.LaserFromArkit(kVideo), ArkitFromLaser().inverse()));
  const auto boxes = scene.ReadObjectBoxes(kVideo);
  ASSERT_EQ(boxes.size(), 1u);
  EXPECT_NEAR(
      (boxes[0].box.center() - ArkitFromLaser().inverse() * Eigen::Vector3d(1, 2, 3)).norm(), 0,
      1e-9);
}

TEST(SceneFun3DScene, HiresMatchesExactTimestampStringsAndSkipsIncompleteFrames) {
  TempDir tmp;
  const SceneFun3DScene scene(WriteVisit(tmp.path()));
  const auto seq = scene.OpenVideo(kVideo, FrameStream::kHires);
  EXPECT_EQ(seq->name(), "420673/42445198/hires");
  ASSERT_EQ(seq->size(), 2u);
  EXPECT_EQ(seq->info(0).frame_id, "10.000");  // sorted by time, not directory order
  EXPECT_EQ(seq->info(1).frame_id, "10.500");
  EXPECT_DOUBLE_EQ(seq->info(1).timestamp_s, 10.5);
  // hires poses are already in the laser frame: world_from_cam = inverse of the traj row.
  EXPECT_TRUE(Near(seq->info(0).world_from_cam, Pose(0.1, {1, 2, 3}).inverse()));
  EXPECT_TRUE(Near(seq->info(1).world_from_cam, Pose(0.5, {4, 5, 6}).inverse()));
  EXPECT_EQ(seq->info(0).intrinsics.fx, 5.0);
  EXPECT_EQ(Reasons(*seq), (std::vector<std::string>{"10.100:no depth", "10.200:no pose",
                                                     "10.300:no intrinsics", "10.400:no pose"}));
  const Frame frame = seq->Load(1);
  EXPECT_EQ(frame.rgb.size(), cv::Size(8, 6));
  EXPECT_FLOAT_EQ(frame.depth_m.at<float>(2, 3), 1.5f);
}

TEST(SceneFun3DScene, LowresRoundsTimestampsTriesNeighbourIntrinsicsAndUsesTransform) {
  TempDir tmp;
  const SceneFun3DScene scene(WriteVisit(tmp.path()));
  const auto seq = scene.OpenVideo(kVideo, FrameStream::kLowres);
  ASSERT_EQ(seq->size(), 3u);
  EXPECT_EQ(seq->info(0).frame_id, "20.000");
  EXPECT_EQ(seq->info(1).frame_id, "20.017");
  EXPECT_EQ(seq->info(2).frame_id, "20.067");
  EXPECT_EQ(seq->info(0).intrinsics.fx, 2.0);
  EXPECT_EQ(seq->info(1).intrinsics.fx, 2.5);  // named 20.016 (ts - 0.001)
  EXPECT_EQ(seq->info(2).intrinsics.fx, 3.0);  // named 20.068 (ts + 0.001)
  // world_from_cam(laser) = inv(T) * world_from_cam(arkit).
  const Eigen::Isometry3d laser_from_arkit = ArkitFromLaser().inverse();
  EXPECT_TRUE(Near(seq->info(0).world_from_cam, laser_from_arkit * Pose(0.6, {0, 1, 0}).inverse()));
  EXPECT_TRUE(Near(seq->info(1).world_from_cam, laser_from_arkit * Pose(0.7, {0, 1, 1}).inverse()));
  EXPECT_EQ(Reasons(*seq), (std::vector<std::string>{"20.033:no pose", "20.050:no intrinsics"}));
  EXPECT_FLOAT_EQ(seq->Load(0).depth_m.at<float>(0, 0), 2.0f);
}

TEST(SceneFun3DScene, MismatchedFrameAndPoseTimestampsNameTrajAndExamples) {
  TempDir tmp;
  const fs::path visit = WriteVisit(tmp.path());
  const fs::path video = visit / kVideo;
  // Replace the hires poses with rows of another video.
  WriteTraj(video / "hires_poses.traj",
            {Row("700.000", Pose(0.1, {0, 0, 0})), Row("700.100", Pose(0.1, {0, 0, 0}))});
  const SceneFun3DScene scene(visit);
  ExpectError([&] { scene.OpenVideo(kVideo); }, ErrorKind::kBadInput,
              {"hires_poses.traj", "no frame timestamp matches", "10.000", "700.000"});
  fs::remove(video / "lowres_poses.traj");
  ExpectError([&] { scene.OpenVideo(kVideo, FrameStream::kLowres); }, ErrorKind::kMissingInput,
              {"lowres_poses.traj"});
  ExpectError([&] { scene.OpenVideo("99999999"); }, ErrorKind::kMissingInput, {"99999999"});
}

TEST(SceneFun3DScene, MissingVisitOrScanIsMissingInput) {
  TempDir tmp;
  ExpectError([&] { SceneFun3DScene::Open(tmp.path(), "123456"); }, ErrorKind::kMissingInput,
              {"123456"});
  fs::create_directories(tmp / "123456");
  ExpectError([&] { SceneFun3DScene::Open(tmp.path(), "123456"); }, ErrorKind::kMissingInput,
              {"123456_laser_scan.ply"});
}

TEST(SkyDirection, LooksUpVideosInMetadataCsv) {
  TempDir tmp;
  fungraph::testing::WriteText(
      tmp / "metadata.csv",
      "video_id,visit_id,sky_direction,fold\n1,NA,Up,Training\n2,5,Left,Validation\n");
  EXPECT_EQ(LookupSkyDirection(tmp / "metadata.csv", "2"), SkyDirection::kLeft);
  EXPECT_EQ(LookupSkyDirection(tmp / "metadata.csv", "1"), SkyDirection::kUp);
  EXPECT_EQ(LookupSkyDirection(tmp / "metadata.csv", "3"), SkyDirection::kUnknown);
  const auto lists = fungraph::testing::SharedDataDir("scenefun3d-file-lists");
  FUNGRAPH_REQUIRE_SHARED(lists, "scenefun3d-file-lists");
  const fs::path real = lists / "arkitscenes" / "metadata.csv";
  EXPECT_EQ(LookupSkyDirection(real, "42445198"), SkyDirection::kDown);  // toolkit sample video
  EXPECT_EQ(LookupSkyDirection(real, "42445137"), SkyDirection::kLeft);
  EXPECT_EQ(LookupSkyDirection(real, "40753679"), SkyDirection::kUp);
}

}  // namespace
}  // namespace fungraph::io
