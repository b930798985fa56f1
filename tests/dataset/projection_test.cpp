// Projection and occlusion on hand-built frames: every expected box and count below is worked out
// by hand from the pixel a point was placed on.

#include "fungraph/dataset/projection.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "fungraph/core/error.h"
#include "support/test_support.h"

namespace fungraph::dataset {
namespace {

// 100x80 image, f = 50 px, principal point (50, 40).
FrameInfo MakeInfo(const Eigen::Isometry3d& world_from_cam = Eigen::Isometry3d::Identity()) {
  FrameInfo info;
  info.frame_id = "12.500";
  info.intrinsics = {100, 80, 50, 50, 50, 40};
  info.world_from_cam = world_from_cam;
  info.rgb_path = "scene/video/hires_wide/video_12.500.jpg";
  info.depth_path = "scene/video/hires_depth/video_12.500.png";
  return info;
}

// World point that lands exactly on pixel centre (col, row) at camera depth z.
Eigen::Vector3d At(const FrameInfo& info, double col, double row, double z) {
  return info.world_from_cam * BackProject(info.intrinsics, col, row, z);
}

cv::Mat Depth(float value, int w = 100, int h = 80) { return cv::Mat(h, w, CV_32FC1, value); }

std::vector<uint32_t> Iota(uint32_t n, uint32_t start = 0) {
  std::vector<uint32_t> v(n);
  for (uint32_t i = 0; i < n; ++i) v[i] = start + i;
  return v;
}

TEST(ProjectPointSet, BoxCoversThePixelsOfVisiblePoints) {
  const FrameInfo info = MakeInfo();
  // Points on pixels (10, 20), (30, 25), (19, 5).
  std::vector<Eigen::Vector3d> pts = {At(info, 10, 20, 2), At(info, 30, 25, 2), At(info, 19, 5, 2)};
  const auto p = ProjectPointSet(pts, Iota(3), info, Depth(2.0f), {}, true);
  EXPECT_EQ(p.num_points, 3u);
  EXPECT_EQ(p.num_visible, 3u);
  EXPECT_DOUBLE_EQ(p.visible_fraction, 1.0);
  EXPECT_EQ(p.box_px, (Box2d{9.5, 4.5, 30.5, 25.5}));
  EXPECT_DOUBLE_EQ(p.box_px.area(), 21.0 * 21.0);
  const auto coco = CocoBboxFromBox(p.box_px);
  EXPECT_EQ(coco, (std::array<double, 4>{10, 5, 21, 21}));
  EXPECT_EQ(BoxFromCocoBbox(coco), p.box_px);
  ASSERT_EQ(p.visible_pixels.size(), 3u);  // sorted by row, then column
  EXPECT_EQ(p.visible_pixels[0], Eigen::Vector2i(19, 5));
  EXPECT_EQ(p.visible_pixels[1], Eigen::Vector2i(10, 20));
  EXPECT_EQ(p.visible_pixels[2], Eigen::Vector2i(30, 25));
}

TEST(ProjectPointSet, RoundsToThePixelWhoseCellHoldsThePoint) {
  const FrameInfo info = MakeInfo();
  // u = 10.49 -> pixel 10; u = 10.5 -> pixel 11 (cells are [c - 0.5, c + 0.5)).
  std::vector<Eigen::Vector3d> pts = {At(info, 10.49, 3.2, 2), At(info, 10.5, 3.5, 2)};
  const auto p = ProjectPointSet(pts, Iota(2), info, Depth(2.0f), {}, true);
  ASSERT_EQ(p.visible_pixels.size(), 2u);
  EXPECT_EQ(p.visible_pixels[0], Eigen::Vector2i(10, 3));
  EXPECT_EQ(p.visible_pixels[1], Eigen::Vector2i(11, 4));
  // A single pixel gives a 1x1 box.
  const std::vector<uint32_t> one = {0};
  EXPECT_DOUBLE_EQ(ProjectPointSet(pts, one, info, Depth(2.0f), {}).box_px.area(), 1.0);
}

TEST(ProjectPointSet, DropsPointsBehindTheCameraAndOutsideTheImage) {
  const FrameInfo info = MakeInfo();
  std::vector<Eigen::Vector3d> pts = {
      At(info, 10, 10, 2),        // visible
      {0.1, 0.1, -1.0},           // behind
      {0.0, 0.0, 0.0},            // on the camera centre
      At(info, 99.49, 79.49, 2),  // last pixel (99, 79): inside
      At(info, 99.5, 10, 2),      // right edge: outside
      At(info, -0.51, 10, 2),     // left of pixel 0: outside
      At(info, 5, -0.5, 2),       // top edge -0.5 belongs to row 0: inside
      At(info, 1e9, 1e9, 2),      // far outside (no integer overflow)
  };
  const auto p = ProjectPointSet(pts, Iota(8), info, Depth(2.0f), {});
  EXPECT_EQ(p.num_points, 8u);
  EXPECT_EQ(p.num_in_front, 6u);
  EXPECT_EQ(p.num_in_image, 3u);
  EXPECT_EQ(p.num_visible, 3u);
  EXPECT_DOUBLE_EQ(p.visible_fraction, 3.0 / 8.0);
  EXPECT_EQ(p.box_px, (Box2d{4.5, -0.5, 99.5, 79.5}));
}

TEST(ProjectPointSet, DepthDisagreementMeansOccluded) {
  const FrameInfo info = MakeInfo();
  cv::Mat depth = Depth(2.0f);
  depth.at<float>(20, 10) = 1.0f;   // an occluder 1 m in front of the point at (10, 20)
  depth.at<float>(21, 10) = 2.09f;  // within 0.10 m
  depth.at<float>(22, 10) = 2.11f;  // beyond 0.10 m (a point in front of the surface)
  std::vector<Eigen::Vector3d> pts = {At(info, 10, 20, 2), At(info, 10, 21, 2), At(info, 10, 22, 2),
                                      At(info, 40, 40, 2)};
  const auto p = ProjectPointSet(pts, Iota(4), info, depth, {}, true);
  EXPECT_EQ(p.num_in_image, 4u);
  EXPECT_EQ(p.num_visible, 2u);
  EXPECT_EQ(p.box_px, (Box2d{9.5, 20.5, 40.5, 40.5}));

  ProjectionOptions loose;
  loose.depth_tolerance_m = 1.5;
  EXPECT_EQ(ProjectPointSet(pts, Iota(4), info, depth, loose).num_visible, 4u);
  ProjectionOptions strict;
  strict.depth_tolerance_m = 0.05;
  EXPECT_EQ(ProjectPointSet(pts, Iota(4), info, depth, strict).num_visible, 1u);
}

TEST(ProjectPointSet, InvalidDepthIsNotVisibleUnlessAsked) {
  const FrameInfo info = MakeInfo();
  cv::Mat depth = Depth(2.0f);
  depth.at<float>(10, 10) = 0.0f;
  depth.at<float>(10, 11) = std::numeric_limits<float>::quiet_NaN();
  std::vector<Eigen::Vector3d> pts = {At(info, 10, 10, 2), At(info, 11, 10, 2),
                                      At(info, 12, 10, 2)};
  EXPECT_EQ(ProjectPointSet(pts, Iota(3), info, depth, {}).num_visible, 1u);
  ProjectionOptions accept;
  accept.invalid_depth_is_visible = true;
  EXPECT_EQ(ProjectPointSet(pts, Iota(3), info, depth, accept).num_visible, 3u);
}

TEST(ProjectPointSet, OutOfRangeIndicesAreCountedNotProjected) {
  const FrameInfo info = MakeInfo();
  std::vector<Eigen::Vector3d> pts = {At(info, 10, 10, 2), At(info, 20, 10, 2)};
  const std::vector<uint32_t> idx = {0, 1, 2, 4000000000u};
  const auto p = ProjectPointSet(pts, idx, info, Depth(2.0f), {});
  EXPECT_EQ(p.num_out_of_range, 2u);
  EXPECT_EQ(p.num_points, 2u);
  EXPECT_EQ(p.num_visible, 2u);
  EXPECT_DOUBLE_EQ(p.visible_fraction, 1.0);
}

TEST(ProjectPointSet, EmptyAndInvisibleSetsHaveEmptyBoxes) {
  const FrameInfo info = MakeInfo();
  std::vector<Eigen::Vector3d> pts = {At(info, 10, 10, 2)};
  const auto empty = ProjectPointSet(pts, {}, info, Depth(2.0f), {});
  EXPECT_EQ(empty.num_points, 0u);
  EXPECT_DOUBLE_EQ(empty.visible_fraction, 0.0);
  EXPECT_TRUE(empty.box_px.empty());
  EXPECT_FALSE(PassesThresholds(empty, ProjectionOptions{0, 0, 0, 0}, 100, 80));
  const auto hidden = ProjectPointSet(pts, Iota(1), info, Depth(1.0f), {});
  EXPECT_EQ(hidden.num_visible, 0u);
  EXPECT_TRUE(hidden.box_px.empty());
}

TEST(ProjectPointSet, UsesThePoseCameraFromWorld) {
  // Camera 5 m along +x, looking along world +y (camera z = world y, camera x = world -x... built
  // from explicit axes so the expected pixel is known by hand).
  Eigen::Matrix3d r;  // columns: camera x, y, z axes in the world
  r.col(0) = Eigen::Vector3d(0, 0, -1);
  r.col(1) = Eigen::Vector3d(-1, 0, 0);
  r.col(2) = Eigen::Vector3d(0, 1, 0);
  Eigen::Isometry3d world_from_cam = Eigen::Isometry3d::Identity();
  world_from_cam.linear() = r;
  world_from_cam.translation() = Eigen::Vector3d(5, 0, 90);  // scans sit ~90 m from the origin
  const FrameInfo info = MakeInfo(world_from_cam);
  // World point (5 - 0.4, 2, 90 - 0.2): p_cam = R^T (p - t) = (0.2, 0.4, 2) -> u = 55, v = 50.
  std::vector<Eigen::Vector3d> pts = {{4.6, 2, 89.8}, {5, -2, 90}};  // 2nd is behind
  const auto p = ProjectPointSet(pts, Iota(2), info, Depth(2.0f), {}, true);
  EXPECT_EQ(p.num_in_front, 1u);
  ASSERT_EQ(p.visible_pixels.size(), 1u);
  EXPECT_EQ(p.visible_pixels[0], Eigen::Vector2i(55, 50));
}

TEST(ProjectPointSet, ScalesLookupsToASmallerDepthImage) {
  const FrameInfo info = MakeInfo();
  // 50x40 depth for a 100x80 image: image pixel (c, r) reads depth pixel (c / 2, r / 2).
  cv::Mat depth = Depth(2.0f, 50, 40);
  depth.at<float>(10, 5) = 0.5f;  // covers image pixels (10..11, 20..21)
  std::vector<Eigen::Vector3d> pts = {At(info, 10, 20, 2), At(info, 11, 21, 2), At(info, 12, 21, 2),
                                      At(info, 9, 19, 2)};
  const auto p = ProjectPointSet(pts, Iota(4), info, depth, {}, true);
  EXPECT_EQ(p.num_visible, 2u);
  ASSERT_EQ(p.visible_pixels.size(), 2u);
  EXPECT_EQ(p.visible_pixels[0], Eigen::Vector2i(9, 19));
  EXPECT_EQ(p.visible_pixels[1], Eigen::Vector2i(12, 21));
}

TEST(ProjectPointSet, ErrorsNameTheDepthFile) {
  const FrameInfo info = MakeInfo();
  std::vector<Eigen::Vector3d> pts = {At(info, 10, 10, 2)};
  try {
    ProjectPointSet(pts, Iota(1), info, cv::Mat(), {});
    FAIL() << "expected an Error";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kBadInput);
    EXPECT_THAT(e.what(), ::testing::HasSubstr("hires_depth/video_12.500.png"));
  }
  try {
    ProjectPointSet(pts, Iota(1), info, cv::Mat(80, 100, CV_16UC1, cv::Scalar(2000)), {});
    FAIL() << "expected an Error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("CV_32FC1"));
  }
}

TEST(PassesThresholds, AreaAndFractionBoundsAreInclusive) {
  const FrameInfo info = MakeInfo();
  // A 40x20 block of visible points (area 800) plus hidden points to set the fraction.
  std::vector<Eigen::Vector3d> pts;
  for (int r = 10; r < 30; ++r)
    for (int c = 10; c < 50; ++c) pts.push_back(At(info, c, r, 2));
  const size_t visible = pts.size();                                       // 800
  for (size_t i = 0; i < visible * 2 / 3; ++i) pts.push_back({0, 0, -1});  // 533 behind
  const auto p =
      ProjectPointSet(pts, Iota(static_cast<uint32_t>(pts.size())), info, Depth(2.0f), {});
  EXPECT_DOUBLE_EQ(p.box_px.area(), 800.0);
  EXPECT_NEAR(p.visible_fraction, 800.0 / 1333.0, 1e-12);  // 0.60015
  // The paper's theta_area at 1920x1440 (default: scaled by the frame area, here the reference).
  EXPECT_TRUE(PassesThresholds(p, {}, 1920, 1440));
  EXPECT_TRUE(PassesThresholds(p, {}, 1440, 1920));
  EXPECT_FALSE(PassesThresholds(p, {}, 1920, 1441));  // theta_area 800.56
  ProjectionOptions o;
  o.min_box_area_px2 = 800;  // absolute: the frame size no longer matters
  EXPECT_TRUE(PassesThresholds(p, o, 100, 80));
  EXPECT_TRUE(PassesThresholds(p, o, 4000, 3000));
  o.min_box_area_px2 = 801;
  EXPECT_FALSE(PassesThresholds(p, o, 1920, 1440));
  o = {};
  o.min_box_area_px2_at_1920x1440 = 801;
  EXPECT_FALSE(PassesThresholds(p, o, 1920, 1440));
  o = {};
  o.min_visible_fraction = 0.61;
  EXPECT_FALSE(PassesThresholds(p, o, 1920, 1440));
}

TEST(MinBoxAreaPx2, ScalesThePapersValueWithTheFrameArea) {
  const ProjectionOptions o;  // min_box_area_px2 = -1, min_box_area_px2_at_1920x1440 = 800
  EXPECT_EQ(o.min_box_area_px2, -1);
  EXPECT_EQ(o.min_box_area_px2_at_1920x1440, 800);
  // By hand: 800 * (W * H) / (1920 * 1440) = 800 * W * H / 2764800.
  EXPECT_EQ(MinBoxAreaPx2(o, 1920, 1440), 800.0);            // the paper's frames
  EXPECT_EQ(MinBoxAreaPx2(o, 1440, 1920), 800.0);            // portrait: same area
  EXPECT_DOUBLE_EQ(MinBoxAreaPx2(o, 960, 720), 200.0);       // 1/4 of the area
  EXPECT_DOUBLE_EQ(MinBoxAreaPx2(o, 640, 480), 800.0 / 9);   // 88.89: 1/9 of the area
  EXPECT_DOUBLE_EQ(MinBoxAreaPx2(o, 480, 640), 800.0 / 9);   // portrait
  EXPECT_DOUBLE_EQ(MinBoxAreaPx2(o, 320, 240), 800.0 / 36);  // 22.22
  EXPECT_DOUBLE_EQ(MinBoxAreaPx2(o, 256, 192), 800.0 * 256 * 192 / 2764800);  // lowres: 14.22
  EXPECT_DOUBLE_EQ(MinBoxAreaPx2(o, 3840, 2880), 3200.0);                     // 4x the area
  ProjectionOptions ref = o;
  ref.min_box_area_px2_at_1920x1440 = 400;
  EXPECT_DOUBLE_EQ(MinBoxAreaPx2(ref, 640, 480), 400.0 / 9);
  EXPECT_DOUBLE_EQ(MinBoxAreaPx2(ref, 1440, 1920), 400.0);
}

TEST(MinBoxAreaPx2, AnAbsoluteValueIsUsedAsIsForEveryFrameSize) {
  ProjectionOptions o;
  o.min_box_area_px2 = 89;  // what `--set projection.min_box_area_px2=89` always meant
  for (const auto& [w, h] : {std::pair{640, 480}, {480, 640}, {1920, 1440}, {1440, 1920}, {0, 0}})
    EXPECT_EQ(MinBoxAreaPx2(o, w, h), 89.0) << w << "x" << h;
  o.min_box_area_px2_at_1920x1440 = 5;  // ignored when the absolute value is set
  EXPECT_EQ(MinBoxAreaPx2(o, 1920, 1440), 89.0);
  o.min_box_area_px2 = 0;  // 0 is absolute too: keep every box
  EXPECT_EQ(MinBoxAreaPx2(o, 1920, 1440), 0.0);
  // Scaled without a frame size is a bad input.
  EXPECT_THROW(MinBoxAreaPx2(ProjectionOptions{}, 0, 480), Error);
}

TEST(MinBoxAreaPx2, ProjectAnnotationsKeepsByTheFramesThreshold) {
  // A 10x10 block (100 px^2) in a 100x80 frame: scaled theta_area is 800 * 8000 / 2764800 = 2.3.
  const FrameInfo info = MakeInfo();
  std::vector<Eigen::Vector3d> pts;
  for (int r = 0; r < 10; ++r)
    for (int c = 0; c < 10; ++c) pts.push_back(At(info, c, r, 2));
  SceneAnnotations annots;
  std::vector<uint32_t> idx(100);
  for (uint32_t i = 0; i < 100; ++i) idx[i] = i;
  annots.annotations.push_back({"a", idx, Affordance::kRotate});
  EXPECT_TRUE(ProjectAnnotations(pts, annots, info, Depth(2.0f), {}).at(0).kept);
  ProjectionOptions absolute;
  absolute.min_box_area_px2 = 101;
  EXPECT_FALSE(ProjectAnnotations(pts, annots, info, Depth(2.0f), absolute).at(0).kept);
  ProjectionOptions scaled;
  scaled.min_box_area_px2_at_1920x1440 = 100.0 * 2764800 / 8000 + 1;  // scaled: 100.003
  EXPECT_FALSE(ProjectAnnotations(pts, annots, info, Depth(2.0f), scaled).at(0).kept);
}

TEST(MinBoxAreaPx2, OptionKeysAndChecks) {
  Config config = Config::FromJson(
      nlohmann::json{{"projection", {{"min_box_area_px2_at_1920x1440", 400}}}}, "c.json");
  EXPECT_EQ(MinBoxAreaPx2(config.Get(ProjectionOptions::Table()), 640, 480), 400.0 / 9);
  for (const double bad : {-2.0, -0.5}) {
    Config c =
        Config::FromJson(nlohmann::json{{"projection", {{"min_box_area_px2", bad}}}}, "bad.json");
    EXPECT_THROW(c.Get(ProjectionOptions::Table()), Error) << bad;
  }
  Config c = Config::FromJson(
      nlohmann::json{{"projection", {{"min_box_area_px2_at_1920x1440", -1}}}}, "bad.json");
  EXPECT_THROW(c.Get(ProjectionOptions::Table()), Error);
}

TEST(ProjectAnnotations, OneEntryPerVisibleAnnotationWithItsLabel) {
  const FrameInfo info = MakeInfo();
  std::vector<Eigen::Vector3d> pts;
  for (int r = 0; r < 30; ++r)
    for (int c = 0; c < 30; ++c) pts.push_back(At(info, c, r, 2));  // idx = r * 30 + c
  pts.push_back({0, 0, -5});                                        // idx 900, behind
  SceneAnnotations annots;
  annots.visit_id = "420673";
  auto block = [](int c0, int r0, int w, int h) {
    std::vector<uint32_t> idx;
    for (int r = r0; r < r0 + h; ++r)
      for (int c = c0; c < c0 + w; ++c) idx.push_back(static_cast<uint32_t>(r * 30 + c));
    return idx;
  };
  annots.annotations.push_back({"a", block(0, 0, 30, 30), Affordance::kHookPull});  // 900 px
  annots.annotations.push_back({"b", {900}, Affordance::kRotate});                  // invisible
  annots.annotations.push_back({"c", block(2, 3, 4, 5), Affordance::kTipPush});     // too small
  annots.annotations.push_back({"d", block(0, 0, 30, 30), std::nullopt});           // no label
  annots.annotations.push_back({"e", block(0, 0, 30, 30), Affordance::kExclude});
  ProjectionOptions paper;
  paper.min_box_area_px2 = 800;  // absolute: "c" (20 px^2) is too small, "a" (900) passes
  const auto out = ProjectAnnotations(pts, annots, info, Depth(2.0f), paper);
  ASSERT_EQ(out.size(), 4u);
  EXPECT_EQ(out[0].annotation_idx, 0u);
  EXPECT_EQ(out[0].label, Affordance::kHookPull);
  EXPECT_TRUE(out[0].has_label);
  EXPECT_TRUE(out[0].kept);
  EXPECT_EQ(out[0].box_px, (Box2d{-0.5, -0.5, 29.5, 29.5}));
  EXPECT_EQ(out[1].annotation_idx, 2u);
  EXPECT_FALSE(out[1].kept);
  EXPECT_EQ(out[1].box_px, (Box2d{1.5, 2.5, 5.5, 7.5}));
  EXPECT_EQ(out[2].annotation_idx, 3u);
  EXPECT_FALSE(out[2].has_label);
  EXPECT_EQ(out[2].label, Affordance::kExclude);
  EXPECT_EQ(out[3].label, Affordance::kExclude);
  EXPECT_TRUE(out[3].has_label);
}

TEST(ProjectionOptions, LoadsThePaperConfigAndOverrides) {
  Config config = Config::FromFile(testing::SourceDir() / "configs/paper.json");
  config.AddOverrides({"projection.depth_tolerance_m=0.2"});
  const auto o = config.Get(ProjectionOptions::Table());
  EXPECT_DOUBLE_EQ(o.depth_tolerance_m, 0.2);
  // theta_area at 1920x1440 is the paper's 800 px^2 whether paper.json sets it as the absolute
  // min_box_area_px2 (before the key min_box_area_px2_at_1920x1440 existed) or as the reference.
  EXPECT_DOUBLE_EQ(MinBoxAreaPx2(o, 1920, 1440), 800);
  EXPECT_DOUBLE_EQ(o.min_visible_fraction, 0.6);

  Config bad =
      Config::FromJson(nlohmann::json{{"projection", {{"min_visible_fraction", 1.5}}}}, "bad.json");
  try {
    bad.Get(ProjectionOptions::Table());
    FAIL() << "expected an Error";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kConfig);
    EXPECT_THAT(e.what(), ::testing::HasSubstr("min_visible_fraction"));
    EXPECT_THAT(e.what(), ::testing::HasSubstr("1.5"));
  }
}

}  // namespace
}  // namespace fungraph::dataset
