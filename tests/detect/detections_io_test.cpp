// Detections file (docs/detections.md): round trip, box convention, every reader error, and the
// file-backed DetectionSource.
#include "fungraph/detect/detections_io.h"

#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "fungraph/core/error.h"
#include "fungraph/core/scene_types.h"
#include "fungraph/detect/file_source.h"
#include "support/test_support.h"

namespace fungraph::detect {
namespace {

using nlohmann::json;
using testing::TempDir;

const std::string kHeader =
    R"({"format": "fungraph-detections", "version": 1, "producer": "test"})";

// One frame line of a 4x3 image with one detection; `det` overrides keys of the detection.
std::string FrameLine(const std::string& frame_id, const json& det_overrides = json::object()) {
  json det = {{"kind", "object"}, {"label", "cabinet"}, {"score", 0.5}, {"box", {0, 0, 2, 2}}};
  for (const auto& [k, v] : det_overrides.items()) det[k] = v;
  return json{
      {"frame_id", frame_id}, {"image_width", 4}, {"image_height", 3}, {"detections", {det}}}
      .dump();
}

std::filesystem::path WriteLines(const TempDir& dir, const std::vector<std::string>& lines) {
  std::string text;
  for (const auto& l : lines) text += l + "\n";
  const auto path = dir / "dets.jsonl";
  testing::WriteText(path, text);
  return path;
}

// Expects ReadDetectionsFile to throw kBadInput with every fragment in the message.
void ExpectBad(const std::vector<std::string>& lines, const std::vector<std::string>& fragments) {
  TempDir dir;
  const auto path = WriteLines(dir, lines);
  try {
    ReadDetectionsFile(path);
    FAIL() << "no error for " << lines.back();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kBadInput) << e.what();
    const std::string msg = e.what();
    EXPECT_NE(msg.find(path.string()), std::string::npos) << msg;
    for (const auto& f : fragments) EXPECT_NE(msg.find(f), std::string::npos) << f << " in " << msg;
  }
}

TEST(DetectionsFile, RoundTripKeepsEveryField) {
  FrameDetections f;
  f.frame_id = "3081.960";
  f.image_width = 5;
  f.image_height = 4;
  Detection obj;
  obj.kind = DetectionKind::kObject;
  obj.label = "refrigerator";
  obj.score = 0.875;
  obj.box_px = {-0.5, 0.5, 2.5, 3.5};
  obj.mask = cv::Mat::zeros(4, 5, CV_8UC1);
  obj.mask.at<uint8_t>(1, 0) = 255;
  obj.mask.at<uint8_t>(2, 2) = 255;
  obj.mask.at<uint8_t>(3, 4) = 255;
  obj.feature = {0.25f, -0.5f, 0.1f};
  Detection el;
  el.kind = DetectionKind::kElement;
  el.label = "hook_pull";
  el.affordance = Affordance::kHookPull;
  el.score = 0.41;
  el.box_px = {1.25, 0.75, 3.5, 2.0};
  f.detections = {obj, el};
  FrameDetections g;
  g.frame_id = "3082.060";
  g.image_width = 5;
  g.image_height = 4;

  TempDir dir;
  DetectionsFile file;
  file.header.producer = "unit test";
  file.header.extra["video"] = "42445198";
  file.frames = {f, g};
  WriteDetectionsFile(dir / "d.jsonl", file);
  const DetectionsFile back = ReadDetectionsFile(dir / "d.jsonl");
  EXPECT_EQ(back.header.producer, "unit test");
  EXPECT_EQ(back.header.extra.at("video"), "42445198");
  ASSERT_EQ(back.frames.size(), 2u);
  EXPECT_EQ(back.frames[1].frame_id, "3082.060");
  EXPECT_TRUE(back.frames[1].detections.empty());
  const auto& d = back.frames[0].detections;
  ASSERT_EQ(d.size(), 2u);
  EXPECT_EQ(d[0].kind, DetectionKind::kObject);
  EXPECT_EQ(d[0].label, "refrigerator");
  EXPECT_FALSE(d[0].affordance.has_value());
  EXPECT_DOUBLE_EQ(d[0].score, 0.875);
  EXPECT_EQ(d[0].box_px, obj.box_px);
  ASSERT_EQ(d[0].mask.size(), cv::Size(5, 4));
  EXPECT_EQ(cv::countNonZero(d[0].mask != obj.mask), 0);
  EXPECT_EQ(d[0].feature, obj.feature);
  EXPECT_EQ(d[1].kind, DetectionKind::kElement);
  EXPECT_EQ(d[1].affordance, Affordance::kHookPull);
  EXPECT_TRUE(d[1].mask.empty());
  EXPECT_TRUE(d[1].feature.empty());
  EXPECT_EQ(d[1].box_px, el.box_px);
}

TEST(DetectionsFile, BoxesUsePixelEdgesOnDiskAndCentresInMemory) {
  // The whole 4x3 image on disk is [0, 4] x [0, 3]; in memory [-0.5, 3.5] x [-0.5, 2.5].
  TempDir dir;
  const auto path = WriteLines(dir, {kHeader, FrameLine("1", {{"box", {0, 0, 4, 3}}})});
  const auto f = ReadDetectionsFile(path).frames.at(0);
  EXPECT_EQ(f.detections.at(0).box_px, (Box2d{-0.5, -0.5, 3.5, 2.5}));
  // And the writer puts them back.
  const json line = FrameToJson(f);
  EXPECT_EQ(line["detections"][0]["box"], json({0.0, 0.0, 4.0, 3.0}));
}

TEST(DetectionsFile, MaskIsCocoRleColumnMajor) {
  // pycocotools: a 3x4 (h x w) mask with only pixel (row 0, col 1) set is, column-major,
  // 3 zeros, 1 one, 8 zeros.
  FrameDetections f;
  f.frame_id = "1";
  f.image_width = 4;
  f.image_height = 3;
  Detection d;
  d.label = "x";
  d.score = 1;
  d.box_px = {0.5, -0.5, 1.5, 0.5};
  d.mask = cv::Mat::zeros(3, 4, CV_8UC1);
  d.mask.at<uint8_t>(0, 1) = 1;
  f.detections = {d};
  const json j = FrameToJson(f);
  EXPECT_EQ(j["detections"][0]["mask"]["size"], json({3, 4}));
  // counts [3, 1, 8]; pycocotools stores deltas only from the 4th count on: "3", "1", "8".
  EXPECT_EQ(j["detections"][0]["mask"]["counts"], "318");
}

TEST(DetectionsFile, ElementLabelThatIsAnAffordanceSetsIt) {
  TempDir dir;
  const auto path = WriteLines(
      dir, {kHeader, FrameLine("1", {{"kind", "element"}, {"label", "rotate"}}),
            FrameLine("2", {{"kind", "element"}, {"label", "knob"}, {"affordance", "rotate"}})});
  const auto file = ReadDetectionsFile(path);
  EXPECT_EQ(file.frames[0].detections[0].affordance, Affordance::kRotate);
  EXPECT_EQ(file.frames[1].detections[0].label, "knob");
  EXPECT_EQ(file.frames[1].detections[0].affordance, Affordance::kRotate);
}

TEST(DetectionsFile, HeaderErrors) {
  ExpectBad({R"({"format": "fungraph-detections", "version": 2})", FrameLine("1")},
            {":1", "unsupported detections format version", "2", "reads version 1"});
  ExpectBad({R"({"format": "coco", "version": 1})"},
            {":1", "not a fungraph detections file", "coco"});
  ExpectBad({R"({"format": "fungraph-detections"})"}, {":1", "'version' is missing"});
  ExpectBad({"{not json"}, {":1", "not valid JSON"});
}

TEST(DetectionsFile, EmptyFileIsAnError) { ExpectBad({}, {"no header line"}); }

TEST(DetectionsFile, DetectionErrorsNameLineAndValue) {
  ExpectBad({kHeader, FrameLine("7", {{"box", {0, 0, 5, 2}}})},
            {":2", "frame 7", "box lies outside the image", "[0,0,5,2]", "[0, 4] x [0, 3]"});
  ExpectBad({kHeader, FrameLine("7", {{"box", {-1, 0, 2, 2}}})}, {":2", "outside the image"});
  ExpectBad({kHeader, FrameLine("7", {{"box", {2, 0, 1, 2}}})}, {"x_min < x_max", "[2,0,1,2]"});
  ExpectBad({kHeader, FrameLine("7", {{"box", {0, 0, 2}}})}, {"box must be"});
  ExpectBad({kHeader, FrameLine("7", {{"kind", "thing"}})}, {"unknown detection kind", "thing"});
  ExpectBad({kHeader, FrameLine("7", {{"score", 1.5}})}, {"score must be in [0, 1]", "1.5"});
  ExpectBad({kHeader, FrameLine("7", {{"label", ""}})}, {"label must be a non-empty string"});
  ExpectBad({kHeader, FrameLine("7", {{"affordance", "twist"}})}, {"twist"});
  ExpectBad({kHeader, FrameLine("7", {{"feature", {1.0, "a"}}})},
            {"feature value must be a number"});
  // An all-zero 3x4 mask is the single run "<12>", pycocotools string "<".
  ExpectBad({kHeader, FrameLine("7", {{"mask", {{"size", {3, 4}}, {"counts", "<"}}}})},
            {":2", "mask is empty", "<"});
  ExpectBad({kHeader, FrameLine("7", {{"mask", {{"size", {4, 3}}, {"counts", "<"}}}})},
            {"mask size must be the image size", "[4,3]", "expected [3, 4]"});
}

TEST(DetectionsFile, FileLevelErrors) {
  ExpectBad({kHeader, FrameLine("7"), FrameLine("7")}, {":3", "duplicate frame_id", "7"});
  ExpectBad({kHeader, FrameLine("1", {{"feature", {1.0, 0.0}}}),
             FrameLine("2", {{"feature", {1.0, 0.0, 0.0}}})},
            {":3", "feature length differs", "3", "expected 2"});
  try {
    ReadDetectionsFile("/nonexistent/dets.jsonl");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kMissingInput);
    EXPECT_NE(std::string(e.what()).find("/nonexistent/dets.jsonl"), std::string::npos);
  }
}

TEST(DetectionsFile, WriterRefusesMaskOfWrongSize) {
  FrameDetections f;
  f.frame_id = "1";
  f.image_width = 4;
  f.image_height = 3;
  Detection d;
  d.label = "x";
  d.mask = cv::Mat::ones(2, 2, CV_8UC1);
  f.detections = {d};
  TempDir dir;
  DetectionsFile file;
  file.frames = {f};
  EXPECT_THROW(WriteDetectionsFile(dir / "d.jsonl", file), Error);
  EXPECT_FALSE(std::filesystem::exists(dir / "d.jsonl"));
}

Frame MakeFrame(const std::string& id, int w, int h) {
  Frame f;
  f.info.frame_id = id;
  f.info.intrinsics = {w, h, 10, 10, w / 2.0, h / 2.0};
  return f;
}

TEST(FileDetectionSource, ServesFramesAndChecksThem) {
  TempDir dir;
  const auto path = WriteLines(dir, {kHeader, FrameLine("a"), FrameLine("b", {{"label", "sink"}})});
  const FileDetectionSource source(path);
  EXPECT_FALSE(source.NeedsPixels());
  EXPECT_EQ(source.name(), "file:" + path.string());
  EXPECT_EQ(source.Detect(MakeFrame("b", 4, 3), 1).detections.at(0).label, "sink");
  // A frame the file does not mention has no detections.
  const auto none = source.Detect(MakeFrame("c", 4, 3), 2);
  EXPECT_TRUE(none.detections.empty());
  EXPECT_EQ(none.frame_id, "c");
  EXPECT_NO_THROW(source.CheckFrames({"a", "b", "c"}));
  try {
    source.CheckFrames({"a", "x"});
    FAIL();
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_EQ(e.kind(), ErrorKind::kBadInput);
    EXPECT_NE(msg.find(path.string() + ":3"), std::string::npos) << msg;
    EXPECT_NE(msg.find("not in the sequence"), std::string::npos) << msg;
    EXPECT_NE(msg.find("'b'"), std::string::npos) << msg;
  }
  // Same frame id, other image size: detections written for another stream.
  try {
    source.Detect(MakeFrame("a", 8, 6), 0);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("4x3"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("8x6"), std::string::npos) << e.what();
  }
}

TEST(FileDetectionSource, ValidatesWholeFileWhenOpened) {
  TempDir dir;
  const auto path =
      WriteLines(dir, {kHeader, FrameLine("a"), FrameLine("b", {{"box", {0, 0, 9, 9}}})});
  EXPECT_THROW(FileDetectionSource{path}, Error);
}

}  // namespace
}  // namespace fungraph::detect
