// Oracle detector on a hand-built scene (plane of scan points in front of an identity camera),
// where every box and mask is known by hand, and its noise model.
#include "fungraph/detect/oracle.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/core.hpp>

namespace fungraph::detect {
namespace {

// Cosine of two feature vectors (the builder's theta_sem lives in graph, above this room).
double CosineSimilarity(const std::vector<float>& a, const std::vector<float>& b) {
  double dot = 0, na = 0, nb = 0;
  for (size_t i = 0; i < a.size() && i < b.size(); ++i) {
    dot += double{a[i]} * b[i];
    na += double{a[i]} * a[i];
    nb += double{b[i]} * b[i];
  }
  return na > 0 && nb > 0 ? dot / std::sqrt(na * nb) : 0.0;
}

// Camera at the origin looking along +z, 64x48, f = 100 px, principal point (32, 24).
// Scan: a plane at z = 2 m, points every 0.02 m (1 px) for x = i / 50, y = j / 50, |i| <= 20,
// |j| <= 15, so point (i, j) lands exactly in pixel (32 + i, 24 + j).
struct HandScene {
  OracleGroundTruth gt;
  Frame frame;
  dataset::ProjectionOptions projection;

  HandScene() {
    frame.info.frame_id = "10.000";
    frame.info.intrinsics = {64, 48, 100, 100, 32, 24};
    frame.depth_m = cv::Mat(48, 64, CV_32FC1, cv::Scalar(2.0f));
    projection.min_box_area_px2 = 10;
    Annotation element;
    element.annot_id = "e1";
    element.label = Affordance::kHookPull;
    OracleGroundTruth::ScanObject cabinet{"cabinet", {}, 0, {}};
    for (int j = -15; j <= 15; ++j)
      for (int i = -20; i <= 20; ++i) {
        const uint32_t idx = static_cast<uint32_t>(gt.scan_points_world.size());
        gt.scan_points_world.emplace_back(i / 50.0, j / 50.0, 2.0);
        cabinet.scan_indices.push_back(idx);
        if (i >= 0 && i <= 5 && j >= 0 && j <= 5) element.indices.push_back(idx);
      }
    gt.annotations.annotations = {element};
    gt.element_instance_ids = {0};
    gt.scan_objects = {cabinet};
    gt.source = "hand scene";
  }
};

OracleOptions NoMaskClosing() {
  OracleOptions o;
  o.point_spacing_m = 0;  // points are 1 px apart already
  return o;
}

const Detection* Find(const FrameDetections& f, const std::string& label) {
  for (const auto& d : f.detections)
    if (d.label == label) return &d;
  return nullptr;
}

TEST(OracleGroundTruth, ProjectsElementsAndScanObjectsByHand) {
  HandScene s;
  const auto truth = GroundTruthInFrame(s.gt, s.frame.info, s.frame.depth_m, cv::Mat(),
                                        s.projection, NoMaskClosing());
  ASSERT_EQ(truth.size(), 2u);
  // Objects first.
  EXPECT_EQ(truth[0].kind, DetectionKind::kObject);
  EXPECT_EQ(truth[0].label, "cabinet");
  EXPECT_EQ(truth[0].box_px, (Box2d{11.5, 8.5, 52.5, 39.5}));  // cols 12..52, rows 9..39
  EXPECT_EQ(cv::countNonZero(truth[0].mask), 41 * 31);
  EXPECT_EQ(truth[1].kind, DetectionKind::kElement);
  EXPECT_EQ(truth[1].label, "hook_pull");
  EXPECT_EQ(truth[1].affordance, Affordance::kHookPull);
  EXPECT_EQ(truth[1].box_px, (Box2d{31.5, 23.5, 37.5, 29.5}));  // cols 32..37, rows 24..29
  EXPECT_EQ(cv::countNonZero(truth[1].mask), 36);
  EXPECT_EQ(truth[1].mask.at<uint8_t>(24, 32), 255);
  EXPECT_EQ(truth[1].mask.at<uint8_t>(23, 32), 0);
}

TEST(OracleGroundTruth, AreaThresholdFollowsTheFrameSize) {
  // theta_area for this 64x48 frame (3072 px) = min_box_area_px2_at_1920x1440 * 3072 / 2764800
  // = reference / 900. The cabinet's box is 41 x 31 = 1271 px^2, the element's 6 x 6 = 36 px^2.
  HandScene s;
  auto labels = [&](const dataset::ProjectionOptions& p) {
    std::vector<std::string> out;
    for (const auto& g :
         GroundTruthInFrame(s.gt, s.frame.info, s.frame.depth_m, cv::Mat(), p, NoMaskClosing()))
      out.push_back(g.label);
    return out;
  };
  using V = std::vector<std::string>;
  dataset::ProjectionOptions p;  // scaled (min_box_area_px2 = -1)
  p.min_box_area_px2_at_1920x1440 = 36 * 900;
  EXPECT_EQ(dataset::MinBoxAreaPx2(p, 64, 48), 36.0);
  EXPECT_EQ(labels(p), (V{"cabinet", "hook_pull"}));  // inclusive bound
  p.min_box_area_px2_at_1920x1440 = 37 * 900;
  EXPECT_EQ(labels(p), (V{"cabinet"}));
  p.min_box_area_px2_at_1920x1440 = 1271 * 900;
  EXPECT_EQ(labels(p), (V{"cabinet"}));
  p.min_box_area_px2_at_1920x1440 = 1272 * 900;
  EXPECT_EQ(labels(p), V{});
  // The paper's 800 px^2 at 1920x1440 is 0.89 px^2 here: both pass.
  EXPECT_EQ(labels(dataset::ProjectionOptions{}), (V{"cabinet", "hook_pull"}));
  // An absolute value wins over the reference.
  p.min_box_area_px2 = 37;
  EXPECT_EQ(labels(p), (V{"cabinet"}));
  p.min_box_area_px2 = 36;
  EXPECT_EQ(labels(p), (V{"cabinet", "hook_pull"}));
}

TEST(OracleGroundTruth, OccludedElementIsNotDetected) {
  HandScene s;
  // Something at 1 m in front of the element's pixels: the depth test fails for all its points.
  s.frame.depth_m(cv::Rect(30, 22, 10, 10)).setTo(1.0f);
  const auto truth = GroundTruthInFrame(s.gt, s.frame.info, s.frame.depth_m, cv::Mat(),
                                        s.projection, NoMaskClosing());
  ASSERT_EQ(truth.size(), 1u);
  EXPECT_EQ(truth[0].label, "cabinet");
}

TEST(OracleGroundTruth, MaskClosingFillsGapsBetweenSparsePoints) {
  HandScene s;
  // Keep every other point of the element only: gaps of 1 px between its points.
  auto& idx = s.gt.annotations.annotations[0].indices;
  std::vector<uint32_t> sparse;
  for (uint32_t i : idx) {
    const auto& p = s.gt.scan_points_world[i];
    if (std::lround(p.x() * 50) % 2 == 0 && std::lround(p.y() * 50) % 2 == 0) sparse.push_back(i);
  }
  idx = sparse;  // (i, j) in {0, 2, 4}^2: 9 pixels of the 5x5 block cols 32..36, rows 24..28
  OracleOptions o;
  o.objects = false;
  o.point_spacing_m = 0.02;  // 1 px at 2 m -> closing radius 1 (3x3 square)
  const auto closed =
      GroundTruthInFrame(s.gt, s.frame.info, s.frame.depth_m, cv::Mat(), s.projection, o);
  ASSERT_EQ(closed.size(), 1u);
  EXPECT_EQ(cv::countNonZero(closed[0].mask), 25);
  o.point_spacing_m = 0;
  const auto raw =
      GroundTruthInFrame(s.gt, s.frame.info, s.frame.depth_m, cv::Mat(), s.projection, o);
  EXPECT_EQ(cv::countNonZero(raw[0].mask), 9);
}

TEST(OracleGroundTruth, InstanceImageGivesExactMasks) {
  HandScene s;
  s.gt.scan_objects[0].instance_id = 1;
  s.gt.element_instance_ids = {2};
  cv::Mat ids = cv::Mat::zeros(48, 64, CV_16UC1);
  ids(cv::Rect(10, 10, 20, 5)).setTo(1);
  ids(cv::Rect(33, 25, 3, 2)).setTo(2);
  const auto truth =
      GroundTruthInFrame(s.gt, s.frame.info, s.frame.depth_m, ids, s.projection, NoMaskClosing());
  ASSERT_EQ(truth.size(), 2u);
  EXPECT_EQ(cv::countNonZero(truth[0].mask), 100);
  EXPECT_EQ(truth[0].box_px, (Box2d{9.5, 9.5, 29.5, 14.5}));
  EXPECT_EQ(cv::countNonZero(truth[1].mask), 6);
  EXPECT_EQ(truth[1].box_px, (Box2d{32.5, 24.5, 35.5, 26.5}));
  // An image of the wrong size is bad input naming the frame.
  EXPECT_THROW(GroundTruthInFrame(s.gt, s.frame.info, s.frame.depth_m,
                                  cv::Mat::zeros(10, 10, CV_16UC1), s.projection, NoMaskClosing()),
               Error);
}

TEST(OracleGroundTruth, ThreeDodBoxByHand) {
  HandScene s;
  s.gt.scan_objects.clear();
  ObjectBox box;
  box.label = "table";
  box.box.world_from_box.translation() = Eigen::Vector3d(0, 0, 2);
  box.box.extent_m = Eigen::Vector3d(0.4, 0.4, 0.2);
  s.gt.box_objects = {box};
  OracleOptions o = NoMaskClosing();
  o.elements = false;
  o.object_min_mask_px = 100;
  const auto truth =
      GroundTruthInFrame(s.gt, s.frame.info, s.frame.depth_m, cv::Mat(), s.projection, o);
  ASSERT_EQ(truth.size(), 1u);
  // Nearest corners at z = 1.9 m: u = 32 +- 100 * 0.2 / 1.9.
  const double half = 100 * 0.2 / 1.9;
  EXPECT_NEAR(truth[0].box_px.x_min, 32 - half, 1e-9);
  EXPECT_NEAR(truth[0].box_px.x_max, 32 + half, 1e-9);
  EXPECT_NEAR(truth[0].box_px.y_min, 24 - half, 1e-9);
  // The plane at 2 m is inside the box (with margin) wherever the box projects: pixel centres
  // 22..42 x 14..34.
  EXPECT_EQ(cv::countNonZero(truth[0].mask), 21 * 21);
  // Seen from behind (box behind the camera): nothing.
  s.gt.box_objects[0].box.world_from_box.translation() = Eigen::Vector3d(0, 0, -2);
  EXPECT_TRUE(
      GroundTruthInFrame(s.gt, s.frame.info, s.frame.depth_m, cv::Mat(), s.projection, o).empty());
}

TEST(OracleNoise, NoiseFreeByDefault) {
  HandScene s;
  const OracleDetector oracle(s.gt, NoMaskClosing(), s.projection);
  const auto f = oracle.Detect(s.frame, 3);
  ASSERT_EQ(f.detections.size(), 2u);
  EXPECT_EQ(f.frame_id, "10.000");
  EXPECT_EQ(f.image_width, 64);
  for (const auto& d : f.detections) {
    EXPECT_EQ(d.score, 1.0);
    ASSERT_EQ(d.feature.size(), 64u);
    EXPECT_NEAR(CosineSimilarity(d.feature, LabelEmbedding(d.label, 64)), 1.0, 1e-6);
  }
  EXPECT_EQ(Find(f, "hook_pull")->box_px, (Box2d{31.5, 23.5, 37.5, 29.5}));
  EXPECT_EQ(cv::countNonZero(Find(f, "hook_pull")->mask), 36);
}

TEST(OracleNoise, LabelEmbeddingsAreUnitDeterministicAndDistinct) {
  const auto a = LabelEmbedding("cabinet", 128), b = LabelEmbedding("cabinet", 128);
  const auto c = LabelEmbedding("refrigerator", 128);
  EXPECT_EQ(a, b);
  double n = 0;
  for (float v : a) n += v * v;
  EXPECT_NEAR(n, 1.0, 1e-5);
  EXPECT_LT(std::abs(CosineSimilarity(a, c)), 0.4);  // ~N(0, 1/128): 0.4 is 4.5 sigma
  EXPECT_TRUE(LabelEmbedding("x", 0).empty());
}

std::vector<GroundTruthInstance> Truth() {
  HandScene s;
  return GroundTruthInFrame(s.gt, s.frame.info, s.frame.depth_m, cv::Mat(), s.projection,
                            NoMaskClosing());
}

TEST(OracleNoise, MissRateDropsAboutThatFraction) {
  const auto truth = Truth();
  OracleOptions o = NoMaskClosing();
  o.miss_rate = 0.3;
  size_t kept = 0;
  const size_t frames = 500;
  for (size_t i = 0; i < frames; ++i)
    kept +=
        ApplyOracleNoise(truth, "f", 64, 48, i, o, {"cabinet"}, {"hook_pull"}).detections.size();
  const double fraction = static_cast<double>(kept) / (frames * truth.size());
  EXPECT_NEAR(fraction, 0.7, 0.05);  // binomial sigma 0.014
  o.miss_rate = 1;
  EXPECT_TRUE(ApplyOracleNoise(truth, "f", 64, 48, 0, o, {}, {}).detections.empty());
}

TEST(OracleNoise, DeterministicPerFrameAndIndependentAcrossKnobs) {
  const auto truth = Truth();
  OracleOptions o = NoMaskClosing();
  o.box_jitter = 0.1;
  o.seed = 42;
  const auto a = ApplyOracleNoise(truth, "f", 64, 48, 5, o, {}, {});
  const auto b = ApplyOracleNoise(truth, "f", 64, 48, 5, o, {}, {});
  const auto c = ApplyOracleNoise(truth, "f", 64, 48, 6, o, {}, {});
  ASSERT_EQ(a.detections.size(), 2u);
  EXPECT_EQ(a.detections[0].box_px, b.detections[0].box_px);
  EXPECT_NE(a.detections[0].box_px, c.detections[0].box_px);
  EXPECT_NE(a.detections[0].box_px, truth[0].box_px);
  // Turning on misses leaves the jitter of the surviving detections unchanged.
  o.miss_rate = 0.5;
  for (size_t frame = 0; frame < 20; ++frame) {
    o.miss_rate = 0;
    const auto full = ApplyOracleNoise(truth, "f", 64, 48, frame, o, {}, {});
    o.miss_rate = 0.5;
    const auto some = ApplyOracleNoise(truth, "f", 64, 48, frame, o, {}, {});
    for (const auto& d : some.detections) EXPECT_EQ(Find(full, d.label)->box_px, d.box_px);
  }
}

TEST(OracleNoise, BoxJitterHasTheRequestedSpread) {
  const auto truth = Truth();  // cabinet box 41 px wide
  OracleOptions o = NoMaskClosing();
  o.box_jitter = 0.05;  // sigma 2.05 px per edge
  double sum = 0, sum2 = 0;
  const int n = 400;
  for (int i = 0; i < n; ++i) {
    const double dx =
        ApplyOracleNoise(truth, "f", 64, 48, i, o, {}, {}).detections[0].box_px.x_min -
        truth[0].box_px.x_min;
    sum += dx;
    sum2 += dx * dx;
  }
  const double mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
  EXPECT_NEAR(mean, 0.0, 0.4);
  EXPECT_NEAR(sd, 0.05 * 41, 0.3);
}

TEST(OracleNoise, MasksErodeAndStayInsideTheBox) {
  const auto truth = Truth();
  OracleOptions o = NoMaskClosing();
  o.mask_dilate_px = -1;  // 3x3 cross: the 6x6 block loses its border ring
  EXPECT_EQ(
      cv::countNonZero(Find(ApplyOracleNoise(truth, "f", 64, 48, 0, o, {}, {}), "hook_pull")->mask),
      16);
  o.mask_dilate_px = 3;  // dilation is clipped to the (unjittered) box
  EXPECT_EQ(
      cv::countNonZero(Find(ApplyOracleNoise(truth, "f", 64, 48, 0, o, {}, {}), "hook_pull")->mask),
      36);
  o.mask_dilate_px = -4;  // eroded away: the detection disappears, never an empty mask
  EXPECT_EQ(Find(ApplyOracleNoise(truth, "f", 64, 48, 0, o, {}, {}), "hook_pull"), nullptr);
  o.mask_dilate_px = 0;
  o.masks = false;
  for (const auto& d : ApplyOracleNoise(truth, "f", 64, 48, 0, o, {}, {}).detections)
    EXPECT_TRUE(d.mask.empty());
}

// A moved-in truth lends its masks (cleared outside the box in place); a shared one is copied.
// Both give the same pixels, and the shared truth is left as it was.
TEST(OracleNoise, MovedTruthGivesTheSameMasksAsASharedOne) {
  OracleOptions o = NoMaskClosing();
  o.box_jitter = 0.2;  // boxes that cut into the masks
  for (size_t frame = 0; frame < 20; ++frame) {
    const auto truth = Truth();
    std::vector<cv::Mat> before;
    for (const auto& g : truth) before.push_back(g.mask.clone());
    const auto shared = ApplyOracleNoise(truth, "f", 64, 48, frame, o, {}, {});
    const auto moved = ApplyOracleNoise(Truth(), "f", 64, 48, frame, o, {}, {});
    ASSERT_EQ(shared.detections.size(), moved.detections.size());
    for (size_t i = 0; i < shared.detections.size(); ++i) {
      const cv::Mat& a = shared.detections[i].mask;
      const cv::Mat& b = moved.detections[i].mask;
      ASSERT_EQ(a.size(), b.size());
      EXPECT_EQ(cv::countNonZero(a != b), 0) << "frame " << frame << " detection " << i;
    }
    for (size_t i = 0; i < truth.size(); ++i)
      EXPECT_EQ(cv::countNonZero(truth[i].mask != before[i]), 0) << "truth " << i << " changed";
  }
}

TEST(OracleNoise, LabelConfusionPicksAnotherLabelOfTheSameKind) {
  const auto truth = Truth();
  OracleOptions o = NoMaskClosing();
  o.label_confusion = 1;
  const auto f =
      ApplyOracleNoise(truth, "f", 64, 48, 0, o, {"cabinet", "sink"}, {"hook_pull", "rotate"});
  ASSERT_EQ(f.detections.size(), 2u);
  EXPECT_EQ(f.detections[0].label, "sink");
  EXPECT_EQ(f.detections[1].label, "rotate");
  EXPECT_EQ(f.detections[1].affordance, Affordance::kRotate);
  // The feature still describes what is there (a CLIP crop of the true object).
  EXPECT_NEAR(CosineSimilarity(f.detections[0].feature, LabelEmbedding("cabinet", 64)), 1.0, 1e-6);
}

TEST(OracleNoise, ScoresFeaturesAndFalsePositives) {
  const auto truth = Truth();
  OracleOptions o = NoMaskClosing();
  o.score_min = 0.5;
  o.score_max = 0.7;
  o.feature_noise = 0.5;
  o.false_positives_per_frame = 1.5;
  o.fp_score_min = 0.3;
  o.fp_score_max = 0.35;
  double cos_sum = 0;
  size_t cos_n = 0, fps = 0;
  const size_t frames = 400;
  for (size_t i = 0; i < frames; ++i) {
    const auto f = ApplyOracleNoise(truth, "f", 64, 48, i, o, {"cabinet"}, {"hook_pull"});
    ASSERT_GE(f.detections.size(), 3u);
    for (size_t k = 0; k < f.detections.size(); ++k) {
      const auto& d = f.detections[k];
      const bool fp = k >= 2;
      fps += fp;
      EXPECT_GE(d.score, fp ? 0.3 : 0.5);
      EXPECT_LE(d.score, fp ? 0.35 : 0.7);
      EXPECT_GE(d.box_px.x_min, -0.5);
      EXPECT_LE(d.box_px.x_max, 63.5);
      EXPECT_FALSE(d.box_px.empty());
      if (fp) {
        EXPECT_GT(cv::countNonZero(d.mask), 0);
      }
      cos_sum += CosineSimilarity(d.feature, LabelEmbedding(d.label, 64));
      ++cos_n;
    }
  }
  EXPECT_NEAR(static_cast<double>(fps) / frames, 1.5, 0.1);
  EXPECT_NEAR(cos_sum / cos_n, 1 / std::sqrt(1 + 0.25), 0.03);
}

TEST(OracleOptionsTable, NamesAndChecks) {
  OracleOptions o;
  o.miss_rate = 1.5;
  const auto v = OracleOptions::Table().Violations(o);
  ASSERT_EQ(v.size(), 1u);
  EXPECT_NE(v[0].find("oracle.miss_rate"), std::string::npos);
}

}  // namespace
}  // namespace fungraph::detect
