// The oracle on a generated synthetic scene (tiny preset), the factory, and the figure the issue
// asks for: how well the weight-free box segmenter reproduces the oracle's masks.
#include <gtest/gtest.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "fungraph/core/error.h"
#include "fungraph/detect/box_segmenter.h"
#include "fungraph/detect/detections_io.h"
#include "fungraph/detect/file_source.h"
#include "fungraph/detect/oracle.h"
#include "fungraph/detect/recording_source.h"
#include "fungraph/io/scenefun3d_scene.h"
#include "fungraph/io/synthetic_gt.h"
#include "fungraph/synth/generate.h"
#include "support/test_support.h"

namespace fungraph::detect {
namespace {

namespace fs = std::filesystem;

class SyntheticOracle : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new testing::TempDir();
    synth::SynthOptions o;
    o.preset = "tiny";
    visit_ = new fs::path(synth::GenerateScene(o, dir_->path()));
    const io::SceneFun3DScene scene(*visit_);
    video_ = new std::string(scene.video_ids().at(0));
    auto sequence = scene.OpenVideo(*video_);
    frames_ = new std::vector<Frame>();
    for (size_t i = 0; i < sequence->size(); ++i) frames_->push_back(sequence->Load(i));
  }
  static void TearDownTestSuite() {
    delete frames_;
    delete video_;
    delete visit_;
    delete dir_;
  }
  static std::unique_ptr<OracleDetector> Oracle(OracleOptions o = {}) {
    // The tiny preset's 320x240 frames: theta_area follows the frame size by default (the paper's
    // 800 px^2 at 1920x1440 is 22.2 px^2 here).
    const dataset::ProjectionOptions projection;
    return std::make_unique<OracleDetector>(LoadOracleGroundTruth(*visit_, *video_), o, projection);
  }
  static testing::TempDir* dir_;
  static fs::path* visit_;
  static std::string* video_;
  static std::vector<Frame>* frames_;
};
testing::TempDir* SyntheticOracle::dir_ = nullptr;
fs::path* SyntheticOracle::visit_ = nullptr;
std::string* SyntheticOracle::video_ = nullptr;
std::vector<Frame>* SyntheticOracle::frames_ = nullptr;

bool SameDetections(const FrameDetections& a, const FrameDetections& b) {
  if (a.detections.size() != b.detections.size() || a.frame_id != b.frame_id) return false;
  for (size_t k = 0; k < a.detections.size(); ++k) {
    const auto &x = a.detections[k], &y = b.detections[k];
    if (x.label != y.label || x.score != y.score || !(x.box_px == y.box_px) ||
        x.feature != y.feature || x.mask.empty() != y.mask.empty())
      return false;
    if (!x.mask.empty() && cv::countNonZero(x.mask != y.mask) != 0) return false;
  }
  return true;
}

TEST_F(SyntheticOracle, DetectsObjectsAndElementsWithValidMasks) {
  const auto oracle = Oracle();
  size_t objects = 0, elements = 0;
  for (size_t i = 0; i < frames_->size(); ++i) {
    const Frame& f = (*frames_)[i];
    const auto dets = oracle->Detect(f, i);
    EXPECT_EQ(dets.frame_id, f.info.frame_id);
    for (const auto& d : dets.detections) {
      (d.kind == DetectionKind::kObject ? objects : elements)++;
      ASSERT_EQ(d.mask.size(), cv::Size(dets.image_width, dets.image_height));
      ASSERT_GT(cv::countNonZero(d.mask), 0);
      const cv::Rect r = cv::boundingRect(d.mask);
      EXPECT_GE(r.x, d.box_px.x_min);
      EXPECT_LE(r.x + r.width - 1, d.box_px.x_max);
      if (d.kind == DetectionKind::kElement) {
        EXPECT_TRUE(d.affordance.has_value());
      }
    }
  }
  std::printf("tiny synthetic scene, %zu frames: %zu object and %zu element detections\n",
              frames_->size(), objects, elements);
  EXPECT_GT(objects, 0u);
  EXPECT_GT(elements, 0u);
}

TEST_F(SyntheticOracle, ObjectMasksIncludeTheirElements) {
  // A detector's mask of a cabinet covers its knobs: the oracle's object ground truth holds the
  // object's own vertices and its elements' (parts stick out of the bare body).
  const OracleGroundTruth gt = LoadOracleGroundTruth(*visit_, *video_);
  size_t objects_with_parts = 0;
  for (const auto& obj : gt.scan_objects) {
    if (obj.part_instance_ids.empty()) continue;
    ++objects_with_parts;
    EXPECT_TRUE(std::is_sorted(obj.scan_indices.begin(), obj.scan_indices.end()));
    for (uint16_t part : obj.part_instance_ids) {
      const auto it =
          std::find(gt.element_instance_ids.begin(), gt.element_instance_ids.end(), part);
      ASSERT_NE(it, gt.element_instance_ids.end());
      for (uint32_t v : gt.annotations.annotations[it - gt.element_instance_ids.begin()].indices)
        EXPECT_TRUE(std::binary_search(obj.scan_indices.begin(), obj.scan_indices.end(), v));
    }
  }
  EXPECT_GT(objects_with_parts, 0u);
  // In the frames, an element's mask pixels lie inside the mask of the object it belongs to.
  const auto oracle = Oracle();
  size_t checked = 0;
  for (size_t i = 0; i < frames_->size(); ++i) {
    const cv::Mat ids =
        ReadInstanceImage(io::SyntheticInstancePath(*visit_, *video_, (*frames_)[i].info.frame_id));
    if (ids.empty()) continue;
    const auto truth = GroundTruthInFrame(gt, (*frames_)[i].info, (*frames_)[i].depth_m, ids,
                                          dataset::ProjectionOptions{}, OracleOptions{});
    for (const auto& obj : gt.scan_objects)
      for (uint16_t part : obj.part_instance_ids) {
        const cv::Mat part_px = ids == part;
        if (cv::countNonZero(part_px) == 0) continue;
        for (const auto& t : truth) {
          if (t.kind != DetectionKind::kObject || t.label != obj.label) continue;
          cv::Mat outside;
          cv::bitwise_and(part_px, ~t.mask, outside);
          if (cv::countNonZero(t.mask & (ids == obj.instance_id)) == 0) continue;  // another one
          EXPECT_EQ(cv::countNonZero(outside), 0) << obj.label << " frame " << i;
          ++checked;
        }
      }
  }
  EXPECT_GT(checked, 0u);
}

TEST_F(SyntheticOracle, NoisyOutputIsIdenticalWithOneOrManyThreads) {
  OracleOptions o;
  o.miss_rate = 0.2;
  o.box_jitter = 0.05;
  o.false_positives_per_frame = 1;
  o.feature_noise = 0.3;
  o.mask_morph_sigma_px = 1;
  o.seed = 3;
  const auto oracle = Oracle(o);
  const size_t n = frames_->size();
  std::vector<FrameDetections> serial(n), parallel(n);
  for (size_t i = 0; i < n; ++i) serial[i] = oracle->Detect((*frames_)[i], i);
  tbb::parallel_for(size_t{0}, n,
                    [&](size_t i) { parallel[i] = oracle->Detect((*frames_)[i], i); });
  for (size_t i = 0; i < n; ++i) EXPECT_TRUE(SameDetections(serial[i], parallel[i])) << i;
  // And a written file serves exactly the same detections back.
  testing::TempDir out;
  DetectionsFile file;
  file.frames = serial;
  WriteDetectionsFile(out / "d.jsonl", file);
  const FileDetectionSource source(out / "d.jsonl");
  std::vector<std::string> ids;
  for (const auto& f : *frames_) ids.push_back(f.info.frame_id);
  source.CheckFrames(ids);
  for (size_t i = 0; i < n; ++i)
    EXPECT_TRUE(SameDetections(serial[i], source.Detect((*frames_)[i], i))) << i;
}

// Recorded through RecordingSource (what fungraph-build --save-detections writes), the noisy
// oracle replays exactly from the file; a file recorded for one stride or video is refused by
// CheckFrames when the run selects other frames.
TEST_F(SyntheticOracle, RecordedDetectionsReplayExactlyAndOnlyForTheirFrames) {
  OracleOptions o;
  o.box_jitter = 0.05;
  o.false_positives_per_frame = 1;
  o.feature_noise = 0.3;
  o.score_min = 0.3;
  o.seed = 9;
  const auto oracle = Oracle(o);
  const RecordingSource recorder(*oracle);
  const size_t n = frames_->size();
  std::vector<FrameDetections> direct(n);
  tbb::parallel_for(size_t{0}, n, [&](size_t i) { direct[i] = recorder.Detect((*frames_)[i], i); });
  testing::TempDir out;
  DetectionsHeader header;
  header.producer = "fungraph-build";
  header.extra["video"] = *video_;
  recorder.Write(out / "d.jsonl", header);
  const FileDetectionSource source(out / "d.jsonl");
  EXPECT_EQ(source.header().extra.at("video"), *video_);
  std::vector<std::string> ids, every_other;
  for (size_t i = 0; i < n; ++i) {
    ids.push_back((*frames_)[i].info.frame_id);
    if (i % 2 == 0) every_other.push_back(ids.back());
  }
  source.CheckFrames(ids);
  for (size_t i = 0; i < n; ++i)
    EXPECT_TRUE(SameDetections(direct[i], source.Detect((*frames_)[i], i))) << i;
  auto refused = [&](const std::vector<std::string>& run_ids) {
    try {
      source.CheckFrames(run_ids);
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), ErrorKind::kBadInput);
      return std::string(e.what()).find("not in the sequence") != std::string::npos;
    }
    return false;
  };
  EXPECT_TRUE(refused(every_other));  // a stride-1 file for a --frame-stride 2 run
  std::vector<std::string> other_video;
  for (size_t i = 0; i < n; ++i) other_video.push_back(std::to_string(5000 + i) + ".000");
  EXPECT_TRUE(refused(other_video));
}

// The figure: IoU of the depth box segmenter's masks (prompted with the oracle's exact boxes)
// against the oracle's masks (the synthetic instance images), per kind.
TEST_F(SyntheticOracle, BoxSegmenterAgainstOracleMasks) {
  const auto oracle = Oracle();
  double iou_sum[2] = {0, 0};
  size_t count[2] = {0, 0}, good[2] = {0, 0};
  for (size_t i = 0; i < frames_->size(); ++i) {
    const auto dets = oracle->Detect((*frames_)[i], i);
    for (const auto& d : dets.detections) {
      const cv::Mat m = SegmentBoxFromDepth((*frames_)[i].depth_m, d.box_px, dets.image_width,
                                            dets.image_height, {});
      const double iou = MaskIoU(m, d.mask);
      const int k = d.kind == DetectionKind::kObject ? 0 : 1;
      iou_sum[k] += iou;
      good[k] += iou >= 0.5;
      ++count[k];
    }
  }
  ASSERT_GT(count[0], 0u);
  ASSERT_GT(count[1], 0u);
  std::printf(
      "box segmenter vs oracle masks: objects mean IoU %.3f (%zu/%zu >= 0.5), "
      "elements mean IoU %.3f (%zu/%zu >= 0.5)\n",
      iou_sum[0] / count[0], good[0], count[0], iou_sum[1] / count[1], good[1], count[1]);
  EXPECT_GT(iou_sum[0] / count[0], 0.5);
  EXPECT_GT(iou_sum[1] / count[1], 0.3);
}

// Real scenes have no instance images: the oracle then closes the projected scan points. Measure
// that path against the exact instance masks (same instances, same order: visibility is decided
// by the projection in both cases).
TEST_F(SyntheticOracle, ProjectedMasksAgainstInstanceMasks) {
  OracleOptions o;
  o.point_spacing_m = 0.05;  // the tiny preset's scan spacing (elements are denser)
  const dataset::ProjectionOptions projection;  // theta_area scaled to 320x240
  OracleGroundTruth exact = LoadOracleGroundTruth(*visit_, *video_);
  ASSERT_TRUE(exact.has_instance_images);
  OracleGroundTruth projected = exact;
  projected.has_instance_images = false;
  const OracleDetector with_ids(exact, o, projection), without_ids(projected, o, projection);
  double sum[2] = {0, 0};
  size_t n[2] = {0, 0};
  for (size_t i = 0; i < frames_->size(); ++i) {
    const auto a = with_ids.Detect((*frames_)[i], i), b = without_ids.Detect((*frames_)[i], i);
    ASSERT_EQ(a.detections.size(), b.detections.size());
    for (size_t k = 0; k < a.detections.size(); ++k) {
      ASSERT_EQ(a.detections[k].label, b.detections[k].label);
      const int kind = a.detections[k].kind == DetectionKind::kObject ? 0 : 1;
      sum[kind] += MaskIoU(a.detections[k].mask, b.detections[k].mask);
      ++n[kind];
    }
  }
  ASSERT_GT(n[0] * n[1], 0u);
  std::printf(
      "projected-point masks vs instance masks: objects mean IoU %.3f (%zu), elements "
      "%.3f (%zu)\n",
      sum[0] / n[0], n[0], sum[1] / n[1], n[1]);
  EXPECT_GT(sum[0] / n[0], 0.5);
  EXPECT_GT(sum[1] / n[1], 0.3);
}

TEST_F(SyntheticOracle, FactoryBuildsEachSourceAndNamesBadRequests) {
  Config config;
  SourceSpec spec;
  spec.detector = "oracle";
  const auto oracle = MakeDetectionSource(spec, {*visit_, *video_}, config);
  EXPECT_EQ(oracle->name(), "oracle");
  EXPECT_TRUE(config.Used().contains("oracle"));
  EXPECT_TRUE(config.Used().contains("projection"));
  spec.detector = "magic";
  try {
    MakeDetectionSource(spec, {}, config);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kUsage);
    EXPECT_NE(std::string(e.what()).find("magic"), std::string::npos);
  }
  spec.detector = "file";
  EXPECT_THROW(MakeDetectionSource(spec, {}, config), Error);
  spec.detections_path = dir_->path() / "absent.jsonl";
  try {
    MakeDetectionSource(spec, {}, config);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kMissingInput);
  }
  spec.detector = "oracle";
  try {
    MakeDetectionSource(spec, {}, config);  // an RGB-D folder has no ground truth
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kConfig);
  }
  spec.detector = "dnn";
  EXPECT_THROW(MakeDetectionSource(spec, {}, config), Error);
  // Bad oracle options are a config error naming the key.
  Config bad = Config::FromJson({{"oracle", {{"miss_rate", 2.0}}}}, "test.json");
  try {
    MakeDetectionSource(SourceSpec{}, {*visit_, *video_}, bad);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("oracle.miss_rate"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace fungraph::detect
