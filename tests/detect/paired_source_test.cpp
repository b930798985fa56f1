// Pairing an element detector with an object detector (detect/paired_source.h), and the
// object-detector choices of MakeDetectionSource.
#include "fungraph/detect/paired_source.h"

#include <gtest/gtest.h>

#include <functional>
#include <memory>

#include "fungraph/core/error.h"
#include "fungraph/detect/coco_inference.h"
#include "support/test_support.h"

namespace fungraph::detect {
namespace {

// A source that returns fixed detections for every frame.
class FixedSource : public DetectionSource {
 public:
  FixedSource(std::string name, std::vector<Detection> detections, int width = 640)
      : name_(std::move(name)), detections_(std::move(detections)), width_(width) {}
  std::string name() const override { return name_; }
  FrameDetections Detect(const Frame& frame, size_t) const override {
    return {frame.info.frame_id, width_, 480, detections_};
  }
  void CheckFrames(const std::vector<std::string>& ids) const override { checked += ids.size(); }
  bool NeedsPixels() const override { return name_ != "file"; }
  mutable size_t checked = 0;

 private:
  std::string name_;
  std::vector<Detection> detections_;
  int width_;
};

Detection Make(DetectionKind kind, const std::string& label, double score) {
  Detection d;
  d.kind = kind;
  d.label = label;
  d.score = score;
  d.box_px = {10, 10, 50, 40};
  return d;
}

TEST(PairedSource, ObjectsFromOneElementsFromTheOther) {
  auto elements = std::make_unique<FixedSource>(
      "dnn:m.onnx", std::vector{Make(DetectionKind::kElement, "rotate", 0.9),
                                Make(DetectionKind::kObject, "person", 0.8)});
  auto objects = std::make_unique<FixedSource>(
      "oracle", std::vector{Make(DetectionKind::kObject, "cabinet", 1.0),
                            Make(DetectionKind::kElement, "hook_pull", 1.0)});
  const FixedSource* e = elements.get();
  const FixedSource* o = objects.get();
  const PairedSource paired(std::move(elements), std::move(objects));
  EXPECT_EQ(paired.name(), "elements=dnn:m.onnx+objects=oracle");
  Frame frame;
  frame.info.frame_id = "12.5";
  const FrameDetections d = paired.Detect(frame, 0);
  EXPECT_EQ(d.frame_id, "12.5");
  EXPECT_EQ(d.image_width, 640);
  ASSERT_EQ(d.detections.size(), 2u);
  EXPECT_EQ(d.detections[0].label, "cabinet");  // the oracle's object
  EXPECT_EQ(d.detections[1].label, "rotate");   // the model's element
  paired.CheckFrames({"1", "2"});
  EXPECT_EQ(e->checked, 2u);
  EXPECT_EQ(o->checked, 2u);
  EXPECT_TRUE(paired.NeedsPixels());
}

TEST(PairedSource, DifferentImageSizesAreAnError) {
  const PairedSource paired(std::make_unique<FixedSource>("a", std::vector<Detection>{}, 640),
                            std::make_unique<FixedSource>("b", std::vector<Detection>{}, 320));
  Frame frame;
  frame.info.frame_id = "1";
  const Error e = testing::CatchError([&] { paired.Detect(frame, 0); });
  EXPECT_EQ(e.kind(), ErrorKind::kBadInput);
  EXPECT_NE(std::string(e.what()).find("disagree on the image size"), std::string::npos);
  EXPECT_NE(e.value().find("640x480 (a) vs 320x480 (b)"), std::string::npos);
}

TEST(PairedSource, MakeDetectionSourceRejectsPairsThatCannotAct) {
  Config config;
  const SourceContext context;
  auto make = [&](SourceSpec spec) { return MakeDetectionSource(spec, context, config); };
  SourceSpec self;
  self.detector = "oracle";
  self.object_detector = "oracle";
  EXPECT_EQ(testing::CatchError([&] { make(self); }).kind(), ErrorKind::kUsage);
  SourceSpec unused;  // --object-detections without --object-detector file
  unused.detector = "file";
  unused.detections_path = "d.jsonl";
  unused.object_detections_path = "o.jsonl";
  EXPECT_EQ(testing::CatchError([&] { make(unused); }).kind(), ErrorKind::kUsage);
  SourceSpec second_model;
  second_model.detector = "file";
  second_model.detections_path = "d.jsonl";
  second_model.object_detector = "dnn";
  const Error e = testing::CatchError([&] { make(second_model); });
  EXPECT_EQ(e.kind(), ErrorKind::kUsage);
  EXPECT_EQ(e.value(), "dnn");
  SourceSpec no_file;
  no_file.detector = "file";
  no_file.detections_path = "d.jsonl";
  no_file.object_detector = "file";
  EXPECT_EQ(testing::CatchError([&] { make(no_file); }).kind(), ErrorKind::kUsage);
}

TEST(CocoInference, ModelClassesMapToCategoriesByName) {
  io::CocoDataset gt;
  gt.categories = {{5, "rotate", ""}, {2, "key_press", ""}};
  EXPECT_EQ(CategoryIdsOfClasses({"key_press", "rotate"}, gt, "gt.json"),
            (std::vector<int64_t>{2, 5}));
  const Error e = testing::CatchError([&] {
    CategoryIdsOfClasses({"rotate", "person"}, gt, "gt.json");
  });
  EXPECT_EQ(e.kind(), ErrorKind::kBadInput);
  EXPECT_EQ(e.file(), "gt.json");
  EXPECT_EQ(e.value(), "person");
}

}  // namespace
}  // namespace fungraph::detect
