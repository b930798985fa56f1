// RecordingSource (detect/recording_source.h): forwards and records a source's detections, in
// frame order, from concurrent calls; and the exact replay the records rely on: a detections file
// gives back every box, score and feature bit for bit (box_px when box - 0.5 is inexact).
#include "fungraph/detect/recording_source.h"

#include <gtest/gtest.h>
#include <tbb/parallel_for.h>

#include <atomic>
#include <cmath>
#include <cstring>
#include <opencv2/core.hpp>

#include "fungraph/core/error.h"
#include "fungraph/core/random.h"
#include "fungraph/detect/detections_io.h"
#include "fungraph/detect/file_source.h"
#include "support/test_support.h"

namespace fungraph::detect {
namespace {

bool SameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// Bit-for-bit equality of two frames' detections (masks compared as "non-zero").
void ExpectIdentical(const FrameDetections& a, const FrameDetections& b) {
  EXPECT_EQ(a.frame_id, b.frame_id);
  EXPECT_EQ(a.image_width, b.image_width);
  EXPECT_EQ(a.image_height, b.image_height);
  ASSERT_EQ(a.detections.size(), b.detections.size()) << a.frame_id;
  for (size_t k = 0; k < a.detections.size(); ++k) {
    const Detection &x = a.detections[k], &y = b.detections[k];
    EXPECT_EQ(x.kind, y.kind);
    EXPECT_EQ(x.label, y.label);
    EXPECT_EQ(x.affordance, y.affordance);
    EXPECT_TRUE(SameBits(x.score, y.score)) << x.score << " vs " << y.score;
    EXPECT_TRUE(
        SameBits(x.box_px.x_min, y.box_px.x_min) && SameBits(x.box_px.y_min, y.box_px.y_min) &&
        SameBits(x.box_px.x_max, y.box_px.x_max) && SameBits(x.box_px.y_max, y.box_px.y_max))
        << a.frame_id << " detection " << k;
    ASSERT_EQ(x.feature.size(), y.feature.size());
    EXPECT_EQ(0, std::memcmp(x.feature.data(), y.feature.data(), x.feature.size() * sizeof(float)));
    ASSERT_EQ(x.mask.empty(), y.mask.empty());
    if (!x.mask.empty()) {
      EXPECT_EQ(cv::countNonZero((x.mask != 0) != (y.mask != 0)), 0);
    }
  }
}

// A source with awkward floating-point values: boxes whose edges lose a bit in box + 0.5 (1.7,
// 0.1, values just below a power of two), random scores and features; counts its calls.
class AwkwardSource : public DetectionSource {
 public:
  static constexpr int kWidth = 40, kHeight = 30;
  std::string name() const override { return "awkward"; }
  FrameDetections Detect(const Frame& frame, size_t frame_idx) const override {
    ++calls;
    FrameDetections out;
    out.frame_id = frame.info.frame_id;
    out.image_width = kWidth;
    out.image_height = kHeight;
    Rng rng(11, frame_idx);
    const int n = static_cast<int>(frame_idx % 4);
    for (int i = 0; i < n; ++i) {
      Detection d;
      d.kind = i % 2 ? DetectionKind::kElement : DetectionKind::kObject;
      d.label = i % 2 ? "hook_pull" : "cabinet";
      if (i % 2) d.affordance = Affordance::kHookPull;
      d.score = rng.Uniform();
      const double x0 = i == 0 ? 0.1 : i == 1 ? std::nextafter(1.5, 0.0) : rng.Uniform() * 10 - 0.5;
      const double y0 = i == 0 ? 1.7 : -0.5 + rng.Uniform() * 1e-9;
      d.box_px = {x0, y0, x0 + 5 + rng.Uniform() * 20, y0 + 3.3 + rng.Uniform() * 20};
      for (int f = 0; f < 8; ++f) d.feature.push_back(static_cast<float>(rng.Normal()));
      if (i == 2) {
        d.mask = cv::Mat::zeros(kHeight, kWidth, CV_8UC1);
        d.mask(cv::Rect(2, 3, 7, 5)).setTo(255);
      }
      out.detections.push_back(std::move(d));
    }
    return out;
  }
  mutable std::atomic<int> calls{0};
};

Frame MakeFrame(size_t i) {
  Frame f;
  f.info.frame_id = "f" + std::to_string(1000 + i);
  f.info.intrinsics.width = AwkwardSource::kWidth;
  f.info.intrinsics.height = AwkwardSource::kHeight;
  return f;
}

TEST(RecordingSource, ForwardsAndRecordsConcurrentCallsInFrameOrder) {
  const AwkwardSource inner;
  const RecordingSource rec(inner);
  EXPECT_EQ(rec.name(), "awkward");
  EXPECT_TRUE(rec.NeedsPixels());
  constexpr size_t kFrames = 64;
  std::vector<FrameDetections> direct(kFrames), forwarded(kFrames);
  for (size_t i = 0; i < kFrames; ++i) direct[i] = inner.Detect(MakeFrame(i), i);
  // Reverse order from several threads: the record is still in frame_idx order.
  tbb::parallel_for(size_t{0}, kFrames, [&](size_t k) {
    const size_t i = kFrames - 1 - k;
    forwarded[i] = rec.Detect(MakeFrame(i), i);
  });
  EXPECT_EQ(inner.calls.load(), static_cast<int>(2 * kFrames));
  EXPECT_EQ(rec.frame_count(), kFrames);
  for (size_t i = 0; i < kFrames; ++i) ExpectIdentical(direct[i], forwarded[i]);

  DetectionsHeader header;
  header.producer = "fungraph-build";
  header.extra["detector"] = "awkward";
  const DetectionsFile recorded = rec.Recorded(header);
  EXPECT_EQ(recorded.header.producer, "fungraph-build");
  ASSERT_EQ(recorded.frames.size(), kFrames);
  for (size_t i = 0; i < kFrames; ++i) ExpectIdentical(recorded.frames[i], direct[i]);

  // Write() equals WriteDetectionsFile(Recorded()) byte for byte, and reads back exactly.
  testing::TempDir dir;
  rec.Write(dir / "a.jsonl", header);
  WriteDetectionsFile(dir / "b.jsonl", recorded);
  EXPECT_EQ(testing::ReadText(dir / "a.jsonl"), testing::ReadText(dir / "b.jsonl"));
  const DetectionsFile back = ReadDetectionsFile(dir / "a.jsonl");
  EXPECT_EQ(back.header.extra.at("detector"), "awkward");
  ASSERT_EQ(back.frames.size(), kFrames);
  for (size_t i = 0; i < kFrames; ++i) ExpectIdentical(back.frames[i], direct[i]);
  // Served by the file source exactly as the recorded run saw them.
  const FileDetectionSource file(dir / "a.jsonl");
  for (size_t i = 0; i < kFrames; ++i) ExpectIdentical(file.Detect(MakeFrame(i), i), direct[i]);
}

TEST(RecordingSource, ChecksFramesThroughTheInnerSourceAndRecordsNothingOnError) {
  testing::TempDir dir;
  DetectionsFile f;
  f.header.producer = "test";
  f.frames.push_back(FrameDetections{"f1000", AwkwardSource::kWidth, AwkwardSource::kHeight, {}});
  f.frames.push_back(FrameDetections{"f1001", 7, 7, {}});  // wrong size: Detect throws
  WriteDetectionsFile(dir / "d.jsonl", f);
  const FileDetectionSource file(dir / "d.jsonl");
  const RecordingSource rec(file);
  EXPECT_FALSE(rec.NeedsPixels());
  EXPECT_NO_THROW(rec.CheckFrames({"f1000", "f1001"}));
  EXPECT_THROW(rec.CheckFrames({"f1000"}), Error);
  EXPECT_NO_THROW(rec.Detect(MakeFrame(0), 0));
  EXPECT_THROW(rec.Detect(MakeFrame(1), 1), Error);
  EXPECT_EQ(rec.frame_count(), 1u);
}

TEST(DetectionsFile, BoxesRoundTripExactlyThroughTheHalfPixelShift) {
  // 0.1 + 0.5 - 0.5 != 0.1 in binary floating point: the writer then adds "box_px", the exact
  // in-memory box; a box that survives the shift (half-integers, the common case) has none.
  FrameDetections f{"1", 40, 30, {}};
  Detection d;
  d.label = "cabinet";
  d.score = 0.1;
  d.box_px = {0.1, 1.7, 12.25, std::nextafter(16.0, 0.0) - 0.5};
  ASSERT_NE(0.1 + 0.5 - 0.5, 0.1);
  f.detections.push_back(d);
  d.box_px = {-0.5, 2.5, 10.5, 29.5};
  f.detections.push_back(d);
  const nlohmann::json j = FrameToJson(f);
  EXPECT_TRUE(j["detections"][0].contains("box_px"));
  EXPECT_FALSE(j["detections"][1].contains("box_px"));
  EXPECT_EQ(j["detections"][1]["box"], nlohmann::json({0.0, 3.0, 11.0, 30.0}));
  ExpectIdentical(FrameFromJson(nlohmann::json::parse(j.dump()), "test"), f);

  // A box_px that disagrees with box is refused; a reader that ignores box_px gets box - 0.5.
  nlohmann::json bad = j;
  bad["detections"][0]["box_px"][2] = 20.0;
  EXPECT_THROW(FrameFromJson(bad, "test"), Error);
  bad["detections"][0]["box_px"] = "x";
  EXPECT_THROW(FrameFromJson(bad, "test"), Error);
  nlohmann::json plain = j;
  plain["detections"][0].erase("box_px");
  EXPECT_NEAR(FrameFromJson(plain, "test").detections[0].box_px.x_min, 0.1, 1e-15);
}

}  // namespace
}  // namespace fungraph::detect
