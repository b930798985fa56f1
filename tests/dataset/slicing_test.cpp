// SAHI slicing: the grid and slice_coco expectations published in SAHI's tests/test_slicing.py on
// the real terrain1 fixture (shared/data/sahi-terrain1, SOURCES.md §4), plus hand-computed
// polygon clipping cases.

#include "fungraph/dataset/slicing.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "fungraph/core/error.h"
#include "fungraph/dataset/dataset_io.h"
#include "fungraph/io/files.h"
#include "support/test_support.h"

namespace fungraph::dataset {
namespace {
namespace fs = std::filesystem;

// A reader independent of io::ReadCoco, so these checks do not share its code.
io::CocoDataset ParseFixture(const std::filesystem::path& path) {
  std::ifstream in(path);
  const auto j = nlohmann::json::parse(in);
  io::CocoDataset d;
  for (const auto& im : j["images"])
    d.images.push_back({im["id"], im["file_name"], im["width"], im["height"]});
  for (const auto& c : j["categories"])
    d.categories.push_back({c["id"], c["name"], c["supercategory"]});
  for (const auto& a : j["annotations"]) {
    io::CocoAnnotation x;
    x.id = a["id"];
    x.image_id = a["image_id"];
    x.category_id = a["category_id"];
    for (int i = 0; i < 4; ++i) x.bbox[i] = a["bbox"][i];
    x.area = a["area"];
    x.iscrowd = a["iscrowd"];
    x.segmentation = a["segmentation"];
    d.annotations.push_back(x);
  }
  return d;
}

SlicingOptions SahiTestOptions() {
  SlicingOptions o;
  o.slice_width_px = 512;
  o.slice_height_px = 512;
  o.overlap_height_ratio = 0.1;
  o.overlap_width_ratio = 0.4;
  o.min_area_ratio = 0.1;
  return o;
}

TEST(SliceGrid, SahiPublishedCheck) {
  const auto boxes = SliceGrid(2048, 1365, 512, 512, 0.4, 0.1);
  ASSERT_EQ(boxes.size(), 18u);
  EXPECT_EQ(boxes[3], (SliceBox{924, 0, 1436, 512}));
  // Hand-derived: x steps of 512 - int(0.4 * 512) = 308, y steps of 512 - 51 = 461; the last
  // column/row is shifted back inside.
  EXPECT_EQ(boxes[0], (SliceBox{0, 0, 512, 512}));
  EXPECT_EQ(boxes[5], (SliceBox{1536, 0, 2048, 512}));
  EXPECT_EQ(boxes[6], (SliceBox{0, 461, 512, 973}));
  EXPECT_EQ(boxes[17], (SliceBox{1536, 853, 2048, 1365}));
}

TEST(SliceGrid, EdgeCases) {
  // Exact fit: no shifted slice.
  EXPECT_EQ(SliceGrid(1024, 512, 512, 512, 0, 0),
            (std::vector<SliceBox>{{0, 0, 512, 512}, {512, 0, 1024, 512}}));
  // Image smaller than a slice: one slice of the image's size.
  EXPECT_EQ(SliceGrid(300, 200, 640, 640, 0.2, 0.2), (std::vector<SliceBox>{{0, 0, 300, 200}}));
  // int() truncation of the overlap: 0.2 * 641 = 128.2 -> 128, step 513.
  const auto b = SliceGrid(1920, 641, 641, 641, 0.2, 0.2);
  ASSERT_EQ(b.size(), 4u);
  EXPECT_EQ(b[1], (SliceBox{513, 0, 1154, 641}));
  EXPECT_EQ(b[3], (SliceBox{1279, 0, 1920, 641}));
  EXPECT_THROW(SliceGrid(100, 100, 0, 10, 0.2, 0.2), Error);
  EXPECT_THROW(SliceGrid(100, 100, 10, 10, 1.0, 0.2), Error);
  EXPECT_THROW(SliceGrid(0, 100, 10, 10, 0.2, 0.2), Error);
}

TEST(ClipPolygonToRect, ShapelyAreasOnHandCases) {
  const Polygon2d square = {{0, 0}, {10, 0}, {10, 10}, {0, 10}};
  EXPECT_DOUBLE_EQ(PolygonArea(square), 100);
  EXPECT_DOUBLE_EQ(PolygonArea(ClipPolygonToRect(square, 5, 5, 20, 20)), 25);
  EXPECT_DOUBLE_EQ(PolygonArea(ClipPolygonToRect(square, 20, 20, 30, 30)), 0);
  EXPECT_DOUBLE_EQ(PolygonArea(ClipPolygonToRect(square, -1, -1, 11, 11)), 100);
  // Triangle (0,0) (10,0) (0,10) clipped to x <= 5: trapezoid of area 50 - 12.5 = 37.5.
  const Polygon2d tri = {{0, 0}, {10, 0}, {0, 10}};
  const auto t = ClipPolygonToRect(tri, 0, 0, 5, 10);
  EXPECT_DOUBLE_EQ(PolygonArea(t), 37.5);
  EXPECT_EQ(t.size(), 4u);
  // Non-convex "U" (100 - 6 x 8 = 52) clipped to y >= 5: two 2x5 arms -> area 20.
  const Polygon2d u = {{0, 0}, {10, 0}, {10, 10}, {8, 10}, {8, 2}, {2, 2}, {2, 10}, {0, 10}};
  EXPECT_DOUBLE_EQ(PolygonArea(u), 52);
  EXPECT_DOUBLE_EQ(PolygonArea(ClipPolygonToRect(u, 0, 5, 10, 10)), 20);
}

TEST(SliceCoco, SahiPublishedChecksOnTerrain1) {
  const auto dir = testing::SharedDataDir("sahi-terrain1");
  FUNGRAPH_REQUIRE_SHARED(dir, "SAHI terrain1 fixture");
  const auto input = ParseFixture(dir / "terrain1_coco.json");
  ASSERT_EQ(input.annotations.size(), 7u);
  const auto r = SliceCoco(input, SahiTestOptions(), "terrain1_coco.json");
  EXPECT_TRUE(r.problems.empty());
  ASSERT_EQ(r.coco.images.size(), 18u);
  EXPECT_EQ(r.slices[3].box, (SliceBox{924, 0, 1436, 512}));
  EXPECT_EQ(r.coco.images[3].file_name, "terrain1_0_924_0_1436_512.jpg");
  EXPECT_EQ(r.coco.images[3].width, 512);
  ASSERT_EQ(r.coco.annotations.size(), 14u);
  const auto& a2 = r.coco.annotations[2];
  EXPECT_EQ(a2.id, 3);
  EXPECT_EQ(a2.image_id, 14);
  EXPECT_EQ((std::array<double, 4>{a2.bbox[0], a2.bbox[1], a2.bbox[2], a2.bbox[3]}),
            (std::array<double, 4>{340, 204, 73, 171}));
  EXPECT_DOUBLE_EQ(a2.area, 12483);
  // Slice 0 holds no annotation; slice 15's second annotation (SAHI's slice_image check).
  for (const auto& a : r.coco.annotations) EXPECT_NE(a.image_id, 1);
  std::vector<io::CocoAnnotation> in15;
  for (const auto& a : r.coco.annotations)
    if (a.image_id == 16) in15.push_back(a);
  ASSERT_GE(in15.size(), 2u);
  EXPECT_EQ(
      (std::array<double, 4>{in15[1].bbox[0], in15[1].bbox[1], in15[1].bbox[2], in15[1].bbox[3]}),
      (std::array<double, 4>{17, 186, 48, 152}));
  EXPECT_DOUBLE_EQ(in15[1].area, 7296);
  // Segmentation: the clipped rectangle's corners relative to the slice, no closing point.
  ASSERT_EQ(a2.segmentation.size(), 1u);
  EXPECT_EQ(a2.segmentation[0].size(), 8u);

  // ignore_negative_samples leaves 5 images and renumbers: annotation 2 is then in image 2.
  auto o = SahiTestOptions();
  o.ignore_negative_samples = true;
  const auto rn = SliceCoco(input, o, "terrain1_coco.json");
  EXPECT_EQ(rn.coco.images.size(), 5u);
  ASSERT_EQ(rn.coco.annotations.size(), 14u);
  EXPECT_EQ(rn.coco.annotations[2].image_id, 2);
}

TEST(SliceCoco, MinAreaRatioAndTruncation) {
  io::CocoDataset d;
  d.images.push_back({7, "img.png", 100, 50});
  d.categories.push_back({3, "tip_push", ""});
  io::CocoAnnotation a;
  a.id = 11;
  a.image_id = 7;
  a.category_id = 3;
  // Box from x 40.5 to 60.5 (20 x 10 = 200 px^2), no segmentation: SAHI rounds the bbox (half
  // to even: 40.5 -> 40, 20 -> 20) before slicing.
  a.bbox[0] = 40.5;
  a.bbox[1] = 10;
  a.bbox[2] = 20;
  a.bbox[3] = 10;
  a.segmentation = nullptr;
  d.annotations.push_back(a);
  SlicingOptions o;
  o.slice_width_px = 50;
  o.slice_height_px = 50;
  o.overlap_width_ratio = 0;
  o.overlap_height_ratio = 0;
  o.min_area_ratio = 0.5;
  // Slices [0,50) and [50,100): the box 40..60 splits 10/10 -> both halves (100 / 200 = 0.5).
  auto r = SliceCoco(d, o, "mem");
  ASSERT_EQ(r.coco.images.size(), 2u);
  ASSERT_EQ(r.coco.annotations.size(), 2u);
  EXPECT_EQ(r.coco.images[0].file_name, "img_0_0_0_50_50.png");
  EXPECT_DOUBLE_EQ(r.coco.annotations[0].bbox[0], 40);
  EXPECT_DOUBLE_EQ(r.coco.annotations[0].bbox[2], 10);
  EXPECT_DOUBLE_EQ(r.coco.annotations[1].bbox[0], 0);
  EXPECT_DOUBLE_EQ(r.coco.annotations[1].area, 100);
  o.min_area_ratio = 0.51;
  EXPECT_TRUE(SliceCoco(d, o, "mem").coco.annotations.empty());

  // A triangle whose piece has a fractional area: int() truncates (12.5 -> 12).
  d.annotations[0].segmentation = nlohmann::json::array({{45, 0, 55, 0, 45, 10}});  // area 50
  o.min_area_ratio = 0.1;
  r = SliceCoco(d, o, "mem");
  ASSERT_EQ(r.coco.annotations.size(), 2u);
  EXPECT_DOUBLE_EQ(r.coco.annotations[0].area, 37);  // 37.5 -> 37
  EXPECT_DOUBLE_EQ(r.coco.annotations[1].area, 12);  // 12.5 -> 12
  // Clipped piece (50,0) (55,0) (50,5), shifted by the slice origin (50, 0).
  EXPECT_EQ(r.coco.annotations[1].segmentation, nlohmann::json::parse("[[0,0,5,0,0,5]]"));
}

TEST(SliceCoco, MalformedAnnotationsAreReportedNotFatal) {
  io::CocoDataset d;
  d.images.push_back({1, "a.jpg", 100, 100});
  d.images.push_back({2, "b.jpg", 0, 0});
  io::CocoAnnotation bad;
  bad.id = 5;
  bad.image_id = 1;
  bad.segmentation = nlohmann::json::array({{1, 2, 3}});
  d.annotations.push_back(bad);
  io::CocoAnnotation zero;
  zero.id = 6;
  zero.image_id = 1;
  d.annotations.push_back(zero);  // bbox all 0
  const auto r = SliceCoco(d, SlicingOptions{}, "in.json");
  EXPECT_EQ(r.coco.images.size(), 1u);
  EXPECT_TRUE(r.coco.annotations.empty());
  ASSERT_EQ(r.problems.size(), 3u);
  EXPECT_THAT(r.problems[0], ::testing::HasSubstr("in.json"));
  EXPECT_THAT(r.problems[0], ::testing::HasSubstr("annotation 5"));
  EXPECT_THAT(r.problems[1], ::testing::HasSubstr("annotation 6"));
  EXPECT_THAT(r.problems[2], ::testing::HasSubstr("b.jpg"));
  EXPECT_EQ(r.num_degenerate, 1u);
}

TEST(SliceCocoFiles, WritesSlicesAndReportsUnreadableImages) {
  const auto dir = testing::SharedDataDir("sahi-terrain1");
  FUNGRAPH_REQUIRE_SHARED(dir, "SAHI terrain1 fixture");
  testing::TempDir tmp;
  // terrain1 plus a second image whose file is missing.
  auto j = io::ReadJsonFile(dir / "terrain1_coco.json");
  j["images"].push_back({{"id", 2}, {"file_name", "gone.jpg"}, {"width", 800}, {"height", 600}});
  io::WriteJsonAtomically(tmp / "in.json", j);
  fs::copy_file(dir / "terrain1.jpg", tmp / "terrain1.jpg");
  const auto s = SliceCocoFiles(tmp / "in.json", tmp.path(), tmp / "out", "t", SahiTestOptions(),
                                /*write_yolo=*/true);
  EXPECT_EQ(s.images_in, 2u);
  EXPECT_EQ(s.slices, 18u);
  EXPECT_EQ(s.annotations, 14u);
  ASSERT_EQ(s.problems.size(), 1u);
  EXPECT_THAT(s.problems[0], ::testing::HasSubstr("gone.jpg"));
  const auto out = io::ReadCoco(tmp / "out" / "t_coco.json");
  ASSERT_EQ(out.images.size(), 18u);
  EXPECT_EQ(out.annotations[2].image_id, 14);
  // The slice pixels are the source's crop (JPEG re-encoding: compare loosely).
  const cv::Mat src = cv::imread((dir / "terrain1.jpg").string());
  const cv::Mat s13 = cv::imread((tmp / "out" / "images" / out.images[13].file_name).string());
  ASSERT_EQ(s13.size(), cv::Size(512, 512));
  EXPECT_LT(cv::norm(src(cv::Rect(308, 853, 512, 512)), s13, cv::NORM_L1) / (512.0 * 512 * 3), 4.0);
  const auto label = testing::ReadText(
      tmp / "out" / "labels" / (fs::path(out.images[13].file_name).stem().string() + ".txt"));
  // Annotation id 3 in image 14: bbox [340, 204, 73, 171] in a 512x512 slice.
  EXPECT_THAT(label, ::testing::HasSubstr("0 0.735352 0.565430 0.142578 0.333984"));
  EXPECT_TRUE(fs::exists(tmp / "out" / "problems.json"));
}

}  // namespace
}  // namespace fungraph::dataset
