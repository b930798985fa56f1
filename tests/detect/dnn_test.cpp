// OpenCV DNN detector: box decoding for every layout on hand-built outputs, NMS, SAHI grid,
// class names, and the real Yolo-Fastest model from ../shared (skipped when absent).
#include <gtest/gtest.h>
#include <tbb/parallel_for.h>

#include <filesystem>
#include <iostream>
#include <map>
#include <opencv2/core.hpp>

#include "fungraph/core/error.h"
#include "fungraph/detect/dnn_detector.h"
#include "fungraph/io/coco.h"
#include "fungraph/io/image.h"
#include "fungraph/io/rgbd_folder.h"
#include "support/test_support.h"

namespace fungraph::detect {
namespace {

namespace fs = std::filesystem;
using testing::TempDir;

TEST(DnnDecode, DarknetRowsAreNormalisedToTheInput) {
  // Plain resize of a 640x480 image to 320x320.
  InputMapping m;
  m.input_width = m.input_height = 320;
  m.scale_x = 320.0 / 640;
  m.scale_y = 320.0 / 480;
  cv::Mat out = (cv::Mat_<float>(2, 8) << 0.5, 0.5, 0.2, 0.4, 0.9, 0.1, 0.8, 0.05,  //
                 0.3, 0.3, 0.1, 0.1, 0.2, 0.1, 0.1, 0.1);
  const auto dets = DecodeYoloOutput(out, YoloLayout::kDarknet, 3, m, 0.25, "m.cfg");
  ASSERT_EQ(dets.size(), 1u);
  EXPECT_EQ(dets[0].class_idx, 1);
  EXPECT_FLOAT_EQ(dets[0].score, 0.8f);
  // Edges (0.5 - 0.1) * 640 = 256 ... (0.5 + 0.1) * 640 = 384, minus 0.5 for pixel centres.
  EXPECT_NEAR(dets[0].box_px.x_min, 255.5, 1e-4);
  EXPECT_NEAR(dets[0].box_px.x_max, 383.5, 1e-4);
  EXPECT_NEAR(dets[0].box_px.y_min, 0.3 * 480 - 0.5, 1e-4);
  EXPECT_NEAR(dets[0].box_px.y_max, 0.7 * 480 - 0.5, 1e-4);
}

TEST(DnnDecode, YoloV5MultipliesObjectness) {
  InputMapping m;
  m.scale_x = m.scale_y = 0.5;  // 640x640 image, 320x320 input
  const int sizes[] = {1, 2, 7};
  cv::Mat out(3, sizes, CV_32F, cv::Scalar(0));
  const float rows[2][7] = {{100, 50, 20, 10, 0.5f, 0.2f, 0.9f}, {10, 10, 4, 4, 0.1f, 0.9f, 0.1f}};
  std::memcpy(out.ptr<float>(), rows, sizeof(rows));
  EXPECT_EQ(GuessOnnxLayout(out, 2, "m.onnx"), YoloLayout::kYoloV5);
  const auto dets = DecodeYoloOutput(out, YoloLayout::kYoloV5, 2, m, 0.25, "m.onnx");
  ASSERT_EQ(dets.size(), 1u);  // second row: 0.1 * 0.9 < 0.25
  EXPECT_EQ(dets[0].class_idx, 1);
  EXPECT_NEAR(dets[0].score, 0.45, 1e-6);
  EXPECT_NEAR(dets[0].box_px.x_min, 90 / 0.5 - 0.5, 1e-4);
  EXPECT_NEAR(dets[0].box_px.y_max, 55 / 0.5 - 0.5, 1e-4);
}

TEST(DnnDecode, YoloV8TransposedAndLetterboxed) {
  // Letterbox of a 640x320 image into 320x320: scale 0.5, 80 px padding above and below.
  InputMapping m;
  m.scale_x = m.scale_y = 0.5;
  m.pad_y = 80;
  const int sizes[] = {1, 6, 3};  // 4 + 2 classes, 3 candidates as columns
  cv::Mat out(3, sizes, CV_32F, cv::Scalar(0));
  const float attrs[6][3] = {{160, 0, 0}, {160, 0, 0},        {40, 1, 1},
                             {20, 1, 1},  {0.1f, 0.1f, 0.1f}, {0.7f, 0.2f, 0.1f}};
  std::memcpy(out.ptr<float>(), attrs, sizeof(attrs));
  EXPECT_EQ(GuessOnnxLayout(out, 2, "m.onnx"), YoloLayout::kYoloV8);
  const auto dets = DecodeYoloOutput(out, YoloLayout::kYoloV8, 2, m, 0.25, "m.onnx");
  ASSERT_EQ(dets.size(), 1u);
  EXPECT_EQ(dets[0].class_idx, 1);
  EXPECT_NEAR(dets[0].box_px.x_min, (140) / 0.5 - 0.5, 1e-4);       // 279.5
  EXPECT_NEAR(dets[0].box_px.y_min, (150 - 80) / 0.5 - 0.5, 1e-4);  // 139.5
}

TEST(DnnDecode, ShapeErrorsNameTheShape) {
  const int sizes[] = {1, 10, 10};
  cv::Mat out(3, sizes, CV_32F, cv::Scalar(0));
  try {
    GuessOnnxLayout(out, 2, "model.onnx");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("[1, 10, 10]"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("model.onnx"), std::string::npos) << e.what();
  }
  cv::Mat darknet(4, 85, CV_32F, cv::Scalar(0));
  EXPECT_THROW(DecodeYoloOutput(darknet, YoloLayout::kDarknet, 3, {}, 0.25, "m.cfg"), Error);
}

TEST(DnnNms, PerClassAndAgnostic) {
  const std::vector<RawDetection> c = {{{0, 0, 10, 10}, 0, 0.6},
                                       {{1, 1, 11, 11}, 0, 0.9},
                                       {{1, 0, 10, 10}, 1, 0.7},
                                       {{50, 50, 60, 60}, 0, 0.3}};
  const auto per_class = NonMaximumSuppression(c, 0.5, false);
  ASSERT_EQ(per_class.size(), 3u);
  EXPECT_DOUBLE_EQ(per_class[0].score, 0.9);
  EXPECT_DOUBLE_EQ(per_class[1].score, 0.7);
  EXPECT_DOUBLE_EQ(per_class[2].score, 0.3);
  const auto agnostic = NonMaximumSuppression(c, 0.5, true);
  ASSERT_EQ(agnostic.size(), 2u);
  EXPECT_DOUBLE_EQ(agnostic[0].score, 0.9);
}

TEST(DnnClasses, ReadsNamesAndRejectsGaps) {
  TempDir dir;
  testing::WriteText(dir / "a.names", "person\n bicycle \ncar\n\n");
  EXPECT_EQ(ReadClassNames(dir / "a.names"),
            (std::vector<std::string>{"person", "bicycle", "car"}));
  testing::WriteText(dir / "b.names", "person\n\ncar\n");
  try {
    ReadClassNames(dir / "b.names");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("b.names:2"), std::string::npos) << e.what();
  }
  testing::WriteText(dir / "c.names", "\n\n");
  EXPECT_THROW(ReadClassNames(dir / "c.names"), Error);
  try {
    ReadClassNames(dir / "none.names");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kMissingInput);
  }
}

TEST(DnnDetectorErrors, BadModelFiles) {
  TempDir dir;
  testing::WriteText(dir / "coco.names", "person\n");
  testing::WriteText(dir / "m.txt", "x");
  try {
    DnnDetector(dir / "m.txt", {}, dir / "coco.names", {});
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("unknown model format"), std::string::npos);
  }
  testing::WriteText(dir / "m.cfg", "[net]\nwidth=320\n");
  try {
    DnnDetector(dir / "m.cfg", {}, dir / "coco.names", {});
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kMissingInput) << e.what();
  }
  testing::WriteText(dir / "m.onnx", "not a protobuf");
  try {
    DnnDetector(dir / "m.onnx", {}, dir / "coco.names", {});
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kBadInput) << e.what();
    EXPECT_NE(std::string(e.what()).find("m.onnx"), std::string::npos) << e.what();
  }
}

fs::path ModelDir() { return testing::SharedModelDir("yolo-fastest-1.1-coco"); }

std::unique_ptr<DnnDetector> YoloFastest(DnnOptions o = {}, dataset::SlicingOptions slicing = {}) {
  const fs::path d = ModelDir();
  return std::make_unique<DnnDetector>(d / "yolo-fastest-1.1.cfg", d / "yolo-fastest-1.1.weights",
                                       d / "coco.names", o, slicing);
}

// Best IoU of `box` (fungraph convention) with the COCO GT boxes.
double BestIoU(const Box2d& box, const io::CocoDataset& gt) {
  double best = 0;
  for (const auto& a : gt.annotations) {
    const Box2d g{a.bbox[0] - 0.5, a.bbox[1] - 0.5, a.bbox[0] + a.bbox[2] - 0.5,
                  a.bbox[1] + a.bbox[3] - 0.5};
    best = std::max(best, IoU(box, g));
  }
  return best;
}

TEST(DnnYoloFastest, FindsThePeopleOnTerrain1) {
  FUNGRAPH_REQUIRE_SHARED(ModelDir(), "models/yolo-fastest-1.1-coco");
  const fs::path data = testing::SharedDataDir("sahi-terrain1");
  FUNGRAPH_REQUIRE_SHARED(data, "data/sahi-terrain1");
  const auto gt = io::ReadCoco(data / "terrain1_coco.json");
  const cv::Mat image = io::ReadColorImage(data / "terrain1.jpg");
  for (const bool sahi : {false, true}) {
    DnnOptions o;
    o.sahi = sahi;
    dataset::SlicingOptions slicing;
    slicing.slice_width_px = slicing.slice_height_px = 512;
    const auto detector = YoloFastest(o, slicing);
    const auto dets = detector->DetectRaw(image);
    int people = 0, matched = 0;
    for (const auto& d : dets) {
      if (detector->class_names()[d.class_idx] != "person" || d.score < 0.5) continue;
      ++people;
      const double iou = BestIoU(d.box_px, gt);
      matched += iou >= 0.3;
      std::cout << (sahi ? "[sahi] " : "[full] ") << "person " << d.score << " box ["
                << d.box_px.x_min << ", " << d.box_px.y_min << ", " << d.box_px.x_max << ", "
                << d.box_px.y_max << "] best GT IoU " << iou << "\n";
    }
    std::cout << (sahi ? "[sahi] " : "[full] ") << dets.size() << " detections, " << people
              << " person >= 0.5, " << matched << " overlap a GT box (IoU >= 0.3) of "
              << gt.annotations.size() << "\n";
    EXPECT_GE(people, 3);
    EXPECT_GE(matched, 3);
    EXPECT_GE(matched * 10, people * 7);  // most person boxes are real people
    for (const auto& d : dets) EXPECT_LE(d.score, 1.0);
  }
}

// The SAHI slices come from the slicing group (dataset::SliceGrid): a slice as large as the image
// is the whole frame, so sliced inference without the full-frame pass equals a plain run; small
// slices find more.
TEST(DnnYoloFastest, SahiSlicesFollowTheSlicingGroup) {
  FUNGRAPH_REQUIRE_SHARED(ModelDir(), "models/yolo-fastest-1.1-coco");
  const fs::path data = testing::SharedDataDir("sahi-terrain1");
  FUNGRAPH_REQUIRE_SHARED(data, "data/sahi-terrain1");
  const cv::Mat image = io::ReadColorImage(data / "terrain1.jpg");
  const auto plain = YoloFastest()->DetectRaw(image);
  DnnOptions sliced;
  sliced.sahi = true;
  sliced.sahi_full_frame = false;
  dataset::SlicingOptions whole;
  whole.slice_width_px = whole.slice_height_px = 8192;
  const auto one_slice = YoloFastest(sliced, whole)->DetectRaw(image);
  ASSERT_EQ(one_slice.size(), plain.size());
  for (size_t i = 0; i < plain.size(); ++i) {
    EXPECT_EQ(one_slice[i].box_px, plain[i].box_px);
    EXPECT_EQ(one_slice[i].score, plain[i].score);
  }
  dataset::SlicingOptions small;
  small.slice_width_px = small.slice_height_px = 512;
  EXPECT_GT(YoloFastest(sliced, small)->DetectRaw(image).size(), plain.size());
}

TEST(DnnYoloFastest, KitchenFramesAreDeterministicWithAnyThreadCount) {
  FUNGRAPH_REQUIRE_SHARED(ModelDir(), "models/yolo-fastest-1.1-coco");
  const fs::path data = testing::SharedDataDir("7scenes-redkitchen");
  FUNGRAPH_REQUIRE_SHARED(data, "data/7scenes-redkitchen");
  const auto sequence = io::OpenRgbdFolder(data);
  ASSERT_GT(sequence->size(), 0u);
  const auto detector = YoloFastest();
  const size_t n = sequence->size();
  std::vector<Frame> frames(n);
  for (size_t i = 0; i < n; ++i) frames[i] = sequence->Load(i);
  std::vector<FrameDetections> serial(n), parallel(n);
  for (size_t i = 0; i < n; ++i) serial[i] = detector->Detect(frames[i], i);
  tbb::parallel_for(size_t{0}, n, [&](size_t i) { parallel[i] = detector->Detect(frames[i], i); });
  std::map<std::string, int> labels;
  size_t total = 0;
  for (size_t i = 0; i < n; ++i) {
    ASSERT_EQ(serial[i].detections.size(), parallel[i].detections.size()) << "frame " << i;
    EXPECT_EQ(serial[i].frame_id, frames[i].info.frame_id);
    for (size_t k = 0; k < serial[i].detections.size(); ++k) {
      const auto& a = serial[i].detections[k];
      const auto& b = parallel[i].detections[k];
      EXPECT_EQ(a.label, b.label);
      EXPECT_EQ(a.score, b.score);
      EXPECT_EQ(a.box_px, b.box_px);
      EXPECT_EQ(a.kind, DetectionKind::kObject);
      EXPECT_GE(a.box_px.x_min, -0.5);
      EXPECT_LE(a.box_px.x_max, frames[i].rgb.cols - 0.5);
      ++labels[a.label];
      ++total;
    }
  }
  std::cout << "7-Scenes redkitchen: " << n << " frames, " << total << " detections:";
  for (const auto& [l, c] : labels) std::cout << " " << l << "=" << c;
  std::cout << "\n";
  EXPECT_GT(total, 0u);
}

TEST(DnnYoloFastest, ElementClassesAndClassCountMismatch) {
  FUNGRAPH_REQUIRE_SHARED(ModelDir(), "models/yolo-fastest-1.1-coco");
  const fs::path data = testing::SharedDataDir("sahi-terrain1");
  FUNGRAPH_REQUIRE_SHARED(data, "data/sahi-terrain1");
  DnnOptions o;
  o.element_classes = {"person"};
  o.keep_classes = {"person"};
  Frame frame;
  frame.info.frame_id = "terrain1";
  frame.rgb = io::ReadColorImage(data / "terrain1.jpg");
  const auto dets = YoloFastest(o)->Detect(frame, 0);
  ASSERT_FALSE(dets.detections.empty());
  for (const auto& d : dets.detections) {
    EXPECT_EQ(d.kind, DetectionKind::kElement);
    EXPECT_EQ(d.label, "person");
    EXPECT_FALSE(d.affordance.has_value());
  }
  // A names file of the wrong length: the decoder refuses the output shape.
  TempDir dir;
  testing::WriteText(dir / "three.names", "a\nb\nc\n");
  const fs::path d = ModelDir();
  const DnnDetector wrong(d / "yolo-fastest-1.1.cfg", d / "yolo-fastest-1.1.weights",
                          dir / "three.names", {});
  try {
    wrong.DetectRaw(frame.rgb);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("does not fit the number of classes"), std::string::npos)
        << e.what();
  }
  o.element_classes = {"door handle"};
  EXPECT_THROW(YoloFastest(o), Error);
}

}  // namespace
}  // namespace fungraph::detect
