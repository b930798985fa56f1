// Per-frame stages (filters, association, lifting) and the pure merge decisions.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <limits>

#include "fungraph/core/camera.h"
#include "fungraph/core/random.h"
#include "fungraph/graph/association.h"
#include "fungraph/graph/detection_filter.h"
#include "fungraph/graph/lifting.h"
#include "fungraph/graph/merge.h"
#include "fungraph/graph/options.h"
#include "support/test_support.h"

namespace fungraph::graph {
namespace {

using V = Eigen::Vector3d;

Detection Det(DetectionKind kind, const std::string& label, double score, Box2d box) {
  Detection d;
  d.kind = kind;
  d.label = label;
  d.score = score;
  d.box_px = box;
  return d;
}

TEST(DetectionFilter, AppliesThetaBboxAndThetaRareaAndClipsBoxes) {
  DetectionFilterOptions o;  // 0.4 and 0.7
  const std::vector<Detection> in = {
      Det(DetectionKind::kObject, "a", 0.4, {0, 0, 10, 10}),             // kept: score == 0.4
      Det(DetectionKind::kObject, "b", 0.39, {0, 0, 10, 10}),            // low confidence
      Det(DetectionKind::kObject, "c", 0.9, {0, 0, 100, 70}),            // area ratio 0.7: kept
      Det(DetectionKind::kObject, "d", 0.9, {0, 0, 100, 71}),            // 0.71 > 0.7: dropped
      Det(DetectionKind::kObject, "e", 0.9, {200, 200, 300, 300}),       // outside the image
      Det(DetectionKind::kElement, "f", 0.9, {90, 90, 120, 130}),        // clipped to 90..100
      Det(DetectionKind::kObject, "g", 0.9, {std::nan(""), 0, 10, 10}),  // not finite
      Det(DetectionKind::kObject, "h", std::nan(""), {0, 0, 10, 10}),    // NaN score
  };
  const FilteredDetections out = FilterDetections(in, 100, 100, o);
  ASSERT_EQ(out.kept.size(), 3u);
  EXPECT_EQ(out.kept[0].label, "a");
  EXPECT_EQ(out.kept[1].label, "c");
  EXPECT_EQ(out.kept[2].label, "f");
  EXPECT_EQ(out.kept[2].box_px, (Box2d{90, 90, 100, 100}));
  EXPECT_EQ(out.counts.in, 8u);
  EXPECT_EQ(out.counts.low_confidence, 2u);
  EXPECT_EQ(out.counts.too_large, 1u);
  EXPECT_EQ(out.counts.outside_image, 2u);
  EXPECT_EQ(out.counts.kept, 3u);
}

TEST(DetectionFilter, ThetaBboxPerKindAndObjectOnlyGraphs) {
  DetectionFilterOptions o;
  o.min_object_confidence = 0.5;
  o.min_element_confidence = 0.3;
  const std::vector<Detection> in = {
      Det(DetectionKind::kObject, "a", 0.45, {0, 0, 10, 10}),        // object below 0.5
      Det(DetectionKind::kObject, "b", 0.5, {0, 0, 10, 10}),         // kept
      Det(DetectionKind::kElement, "c", 0.35, {1, 1, 5, 5}),         // element above 0.3: kept
      Det(DetectionKind::kElement, "d", 0.25, {1, 1, 5, 5}),         // element below 0.3
      Det(DetectionKind::kElement, "e", 0.9, {200, 200, 300, 300}),  // outside the image
  };
  FilteredDetections out = FilterDetections(in, 100, 100, o);
  ASSERT_EQ(out.kept.size(), 2u);
  EXPECT_EQ(out.kept[0].label, "b");
  EXPECT_EQ(out.kept[1].label, "c");
  EXPECT_EQ(out.kept_index, (std::vector<size_t>{1, 2}));
  EXPECT_EQ(out.counts.low_confidence, 2u);
  EXPECT_EQ(out.counts.low_confidence_objects, 1u);
  EXPECT_EQ(out.counts.low_confidence_elements, 1u);
  EXPECT_EQ(out.counts.elements_dropped, 0u);
  EXPECT_EQ(out.counts.outside_image, 1u);
  // keep_elements = false: every element inside the image is dropped (whatever its score) and
  // counted apart; the one outside the image still counts as outside.
  o.keep_elements = false;
  out = FilterDetections(in, 100, 100, o);
  ASSERT_EQ(out.kept.size(), 1u);
  EXPECT_EQ(out.kept[0].label, "b");
  EXPECT_EQ(out.counts.elements_dropped, 2u);
  EXPECT_EQ(out.counts.low_confidence, 1u);
  EXPECT_EQ(out.counts.low_confidence_elements, 0u);
  EXPECT_EQ(out.counts.outside_image, 1u);
  EXPECT_EQ(out.counts.in, 5u);
  FilterCounts sum = out.counts;
  sum += out.counts;
  EXPECT_EQ(sum.elements_dropped, 4u);
  EXPECT_EQ(sum.low_confidence_objects, 2u);
}

TEST(Association, ElementGoesToTheSmallestObjectContainingItFully) {
  AssociationOptions o;  // theta_rel = 1.0
  const std::vector<Detection> d = {
      Det(DetectionKind::kObject, "kitchen unit", 0.9, {0, 0, 100, 100}),
      Det(DetectionKind::kObject, "oven", 0.9, {10, 10, 50, 50}),
      Det(DetectionKind::kElement, "rotate", 0.9, {20, 20, 30, 30}),     // in both: oven
      Det(DetectionKind::kElement, "hook_pull", 0.9, {60, 60, 70, 70}),  // in the unit only
      Det(DetectionKind::kElement, "tip_push", 0.9, {95, 50, 105, 60}),  // half out: orphan
  };
  const auto best = [&] {
    std::vector<int> parent;
    for (const auto& c : ElementParentCandidates(d, o)) parent.push_back(c.empty() ? -1 : c[0]);
    return parent;
  };
  EXPECT_EQ(best(), (std::vector<int>{-1, -1, 1, 0, -1}));
  o.min_fraction_inside = 0.5;  // now half inside is enough
  EXPECT_EQ(best()[4], 0);
}

TEST(Association, CandidatesBestFirstAndTheTouchingOneWins) {
  AssociationOptions o;
  const std::vector<Detection> d = {
      Det(DetectionKind::kObject, "kitchen unit", 0.9, {0, 0, 100, 100}),
      Det(DetectionKind::kObject, "oven", 0.9, {10, 10, 50, 50}),
      Det(DetectionKind::kObject, "stove", 0.9, {10, 0, 60, 40}),
      Det(DetectionKind::kElement, "rotate", 0.9, {20, 20, 30, 30}),
  };
  // All three hold the knob fully: smallest box first (oven 1600 < stove 2000 < unit).
  const auto c = ElementParentCandidates(d, o);
  EXPECT_EQ(c[3], (std::vector<int>{1, 2, 0}));
  EXPECT_TRUE(c[0].empty());
  // In 3D the knob sits on the stove's strip, 5 cm above the oven: the stove wins at 3 cm.
  Points knob, oven, stove;
  for (int i = 0; i < 10; ++i) {
    knob.push_back(V(0.01 * i, 0.81, 0.02));
    oven.push_back(V(0.01 * i, 0.70, 0.0));
    stove.push_back(V(0.01 * i, 0.81, 0.0));
  }
  const PointGrid oven_grid(oven, 0.03), stove_grid(stove, 0.03), unit_grid(oven, 0.03);
  EXPECT_EQ(ChooseParentByContact(knob, {&oven_grid, &stove_grid, &unit_grid}, 0.03), 1);
  // Touching nothing: no parent (the floor below a socket); contact off: the 2D order decides.
  EXPECT_EQ(ChooseParentByContact(knob, {&oven_grid, &unit_grid}, 0.03), -1);
  EXPECT_EQ(ChooseParentByContact(knob, {&oven_grid}, 0.03), -1);
  EXPECT_EQ(ChooseParentByContact(knob, {&oven_grid, &stove_grid}, 0.0), 0);
  // Equal contact: the earlier candidate.
  EXPECT_EQ(ChooseParentByContact(knob, {&stove_grid, &stove_grid}, 0.03), 0);
  EXPECT_EQ(ChooseParentByContact(knob, {}, 0.03), -1);
}

// A fronto-parallel plane at 2 m seen by a 100x80 camera at the world origin.
struct PlaneFrame {
  PinholeIntrinsics k{100, 80, 50, 50, 49.5, 39.5};
  cv::Mat depth = cv::Mat(80, 100, CV_32FC1, cv::Scalar(2.0f));
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
};

TEST(Lifting, BackProjectsMaskPixelsInsideTheBox) {
  PlaneFrame f;
  f.pose.translation() = V(90, 0, 0);  // far from the origin, like a laser scan
  LiftingOptions o;
  o.object_voxel_m = 0;
  o.min_points = 1;
  o.dbscan_min_points = 1;
  o.element_dbscan_eps_m = o.object_dbscan_eps_m = 0.1;  // pixels are 4-8 cm apart here
  Detection d = Det(DetectionKind::kElement, "rotate", 0.9,
                    {9.5, 9.5, 12.5, 11.5});            // pixels 10..12 x 10..11
  d.mask = cv::Mat(80, 100, CV_8UC1, cv::Scalar(255));  // the box limits it
  const LiftResult r = LiftDetection(d, f.depth, f.k, f.pose, o);
  ASSERT_EQ(r.outcome, LiftOutcome::kOk);
  ASSERT_EQ(r.segment.points_m.size(), 6u);
  // Pixel (10, 10): x = (10 - 49.5) * 2 / 50 = -1.58, y = (10 - 39.5) * 2 / 50 = -1.18.
  EXPECT_NEAR(r.segment.points_m[0].x(), 90 - 1.58, 1e-12);
  EXPECT_NEAR(r.segment.points_m[0].y(), -1.18, 1e-12);
  EXPECT_NEAR(r.segment.points_m[0].z(), 2.0, 1e-12);
  EXPECT_EQ(r.segment.label, "rotate");
}

TEST(Lifting, HandlesEmptyMasksNanDepthOtherDepthSizeAndOutsideBoxes) {
  PlaneFrame f;
  LiftingOptions o;
  o.min_points = 1;
  o.dbscan_min_points = 1;
  o.element_dbscan_eps_m = o.object_dbscan_eps_m = 0.1;  // pixels are 4-8 cm apart here
  o.object_voxel_m = 0;
  Detection d = Det(DetectionKind::kElement, "rotate", 0.9, {10, 10, 20, 20});
  d.mask = cv::Mat(80, 100, CV_8UC1, cv::Scalar(0));
  EXPECT_EQ(LiftDetection(d, f.depth, f.k, f.pose, o).outcome, LiftOutcome::kEmptyMask);
  d.mask = cv::Mat();  // no mask, no segmenter: the whole box
  cv::Mat nan_depth(80, 100, CV_32FC1, cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
  EXPECT_EQ(LiftDetection(d, nan_depth, f.k, f.pose, o).outcome, LiftOutcome::kNoValidDepth);
  // Half NaN, half valid: only valid pixels are lifted.
  nan_depth(cv::Rect(0, 0, 15, 80)).setTo(2.0f);
  const LiftResult half = LiftDetection(d, nan_depth, f.k, f.pose, o);
  ASSERT_EQ(half.outcome, LiftOutcome::kOk);
  for (const auto& p : half.segment.points_m) EXPECT_TRUE(p.allFinite());
  EXPECT_EQ(half.segment.points_m.size(), 5u * 10u);  // columns 10..14, rows 10..19
  // Depth at half resolution: the same box lands on 5 x 5 depth pixels, points still on the plane.
  cv::Mat small(40, 50, CV_32FC1, cv::Scalar(2.0f));
  const LiftResult s = LiftDetection(d, small, f.k, f.pose, o);
  ASSERT_EQ(s.outcome, LiftOutcome::kOk);
  EXPECT_EQ(s.segment.points_m.size(), 25u);
  // Depth pixel (5, 5) covers rgb pixels 10..11: centre 10.5 -> x = (10.5 - 49.5) * 2 / 50.
  EXPECT_NEAR(s.segment.points_m[0].x(), (10.5 - 49.5) * 2 / 50, 1e-9);
  // A box outside the image and a mask of the wrong size.
  Detection out = Det(DetectionKind::kObject, "cabinet", 0.9, {150, 150, 160, 160});
  EXPECT_EQ(LiftDetection(out, f.depth, f.k, f.pose, o).outcome, LiftOutcome::kEmptyMask);
  d.mask = cv::Mat(10, 10, CV_8UC1, cv::Scalar(255));
  EXPECT_EQ(LiftDetection(d, f.depth, f.k, f.pose, o).outcome, LiftOutcome::kEmptyMask);
  // Too far: ignored.
  d.mask = cv::Mat();
  o.max_depth_m = 1.5;
  EXPECT_EQ(LiftDetection(d, f.depth, f.k, f.pose, o).outcome, LiftOutcome::kNoValidDepth);
}

// The reference: the region pass of the code before (a region on the stride grid, a mask with
// the box's mask pixels, too-far depth masked out by a Mat comparison, DepthToWorldPoints with the
// region's camera), then voxels for objects and the largest DBSCAN cluster.
Points ReferenceLift(const Detection& d, const cv::Mat& depth, const PinholeIntrinsics& k,
                     const Eigen::Isometry3d& pose, const LiftingOptions& o) {
  const int c0 = std::max(0, static_cast<int>(std::ceil(d.box_px.x_min)));
  const int r0 = std::max(0, static_cast<int>(std::ceil(d.box_px.y_min)));
  const int c1 = std::min(k.width, static_cast<int>(std::ceil(d.box_px.x_max)));
  const int r1 = std::min(k.height, static_cast<int>(std::ceil(d.box_px.y_max)));
  const cv::Rect box(c0, r0, c1 - c0, r1 - r0);
  const bool object = d.kind == DetectionKind::kObject;
  const int stride = object ? o.object_pixel_stride : o.element_pixel_stride;
  const int rc0 = box.x - box.x % stride, rr0 = box.y - box.y % stride;
  const cv::Rect region(rc0, rr0, box.x + box.width - rc0, box.y + box.height - rr0);
  cv::Mat mask(region.size(), CV_8UC1, cv::Scalar(0));
  d.mask(box).copyTo(mask(cv::Rect(box.x - rc0, box.y - rr0, box.width, box.height)));
  const cv::Mat depth_region = depth(region);
  mask.setTo(0, depth_region > o.max_depth_m);
  PinholeIntrinsics rk = k;
  rk.width = region.width;
  rk.height = region.height;
  rk.cx -= rc0;
  rk.cy -= rr0;
  Points pts = DepthToWorldPoints(depth_region, rk, pose, mask, stride);
  if (object && o.object_voxel_m > 0) pts = VoxelDownsample(pts, o.object_voxel_m);
  return LargestCluster(pts, object ? o.object_dbscan_eps_m : o.element_dbscan_eps_m,
                        static_cast<size_t>(o.dbscan_min_points));
}

// Random frames, boxes, masks and strides: every lifted point is the reference's, bit for bit.
TEST(Lifting, GivesTheRegionPassPointsBitForBit) {
  Rng rng(29, 0);
  const PinholeIntrinsics k{160, 120, 151.3, 149.7, 80.37, 59.61};
  for (int trial = 0; trial < 40; ++trial) {
    cv::Mat depth(120, 160, CV_32FC1);
    for (int r = 0; r < depth.rows; ++r)
      for (int c = 0; c < depth.cols; ++c) {
        const double u = rng.Uniform(0, 1);
        depth.at<float>(r, c) = u < 0.05  ? std::numeric_limits<float>::quiet_NaN()
                                : u < 0.1 ? 0.f
                                : u < 0.15
                                    ? 9.f
                                    : static_cast<float>(1.5 + 0.002 * c + 0.01 * rng.Normal());
      }
    const Eigen::Isometry3d pose =
        IsometryFromAxisAngle(V(rng.Uniform(-1, 1), rng.Uniform(-1, 1), rng.Uniform(-1, 1)),
                              V(rng.Uniform(-90, 90), rng.Uniform(-90, 90), rng.Uniform(0, 3)));
    LiftingOptions o;
    o.object_pixel_stride = 1 + static_cast<int>(rng.Index(3));
    o.element_pixel_stride = 1 + static_cast<int>(rng.Index(2));
    o.max_depth_m = rng.Uniform(1.6, 8.5);
    o.min_points = 1;
    o.object_voxel_m = trial % 4 == 0 ? 0.0 : rng.Uniform(0.003, 0.02);
    const double x0 = rng.Uniform(-5, 120), y0 = rng.Uniform(-5, 90);
    Detection d = Det(trial % 2 ? DetectionKind::kObject : DetectionKind::kElement, "x", 0.9,
                      {x0, y0, x0 + rng.Uniform(3, 60), y0 + rng.Uniform(3, 50)});
    d.mask = cv::Mat(120, 160, CV_8UC1);
    for (int r = 0; r < 120; ++r)
      for (int c = 0; c < 160; ++c) d.mask.at<uint8_t>(r, c) = rng.Uniform(0, 1) < 0.8 ? 255 : 0;
    const LiftResult got = LiftDetection(d, depth, k, pose, o);
    const Points want = ReferenceLift(d, depth, k, pose, o);
    if (want.empty()) {
      EXPECT_NE(got.outcome, LiftOutcome::kOk) << "trial " << trial;
      continue;
    }
    ASSERT_EQ(got.outcome, LiftOutcome::kOk) << "trial " << trial;
    ASSERT_EQ(got.segment.points_m.size(), want.size()) << "trial " << trial;
    for (size_t i = 0; i < want.size(); ++i)
      ASSERT_EQ(got.segment.points_m[i], want[i]) << "trial " << trial << " point " << i;
  }
}

TEST(Lifting, UsesTheSegmenterForDetectionsWithoutMaskAndDropsSmallSegments) {
  PlaneFrame f;
  LiftingOptions o;
  o.object_voxel_m = 0;
  o.dbscan_min_points = 1;
  o.element_dbscan_eps_m = o.object_dbscan_eps_m = 0.1;  // pixels are 4-8 cm apart here
  o.min_points = 5;
  Detection d = Det(DetectionKind::kElement, "rotate", 0.9, {10, 10, 20, 20});
  int calls = 0;
  const BoxSegmenter seg = [&](const Detection&, const cv::Mat&, int w, int h) {
    ++calls;
    cv::Mat m(h, w, CV_8UC1, cv::Scalar(0));
    m(cv::Rect(12, 12, 2, 2)).setTo(255);  // 4 pixels < min_points
    return m;
  };
  EXPECT_EQ(LiftDetection(d, f.depth, f.k, f.pose, o, seg).outcome, LiftOutcome::kTooFewPoints);
  EXPECT_EQ(calls, 1);
}

// --- merge decisions -----------------------------------------------------------------------

struct Cloud {
  Points pts;
  PointGrid grid;
  Eigen::AlignedBox3d box;
  std::vector<float> feature;
  Cloud(Points p, double r, std::vector<float> f = {}) : pts(std::move(p)), feature(std::move(f)) {
    grid = PointGrid(pts, r);
    box = Bounds(pts);
  }
  MergeView View(const std::string& label) const { return {&pts, &grid, box, feature, label}; }
};

Points Line(double x0, int n, double step = 0.01, double y = 0) {
  Points p;
  for (int i = 0; i < n; ++i) p.emplace_back(x0 + step * i, y, 0);
  return p;
}

TEST(MergeDecisions, ObjectMergeNeedsBothTestsAndTakesTheHighestSum) {
  ObjectMergeOptions o;  // geo 0.5, sem 0.6, radius 0.025
  const Cloud seg(Line(0, 10), o.overlap_radius_m);
  const Cloud half(Line(0.05, 10), o.overlap_radius_m);  // overlap(seg, half) = 7/10, reverse 7/10
  const Cloud full(Line(0, 10), o.overlap_radius_m);
  const Cloud far(Line(5, 10), o.overlap_radius_m);
  // Label agreement stands in for features: all "cabinet".
  auto d = DecideObjectMerge(seg.View("cabinet"),
                             {far.View("cabinet"), half.View("cabinet"), full.View("cabinet")}, o);
  EXPECT_EQ(d.candidate_idx, 2);
  EXPECT_DOUBLE_EQ(d.geometric, 1.0);
  EXPECT_DOUBLE_EQ(d.semantic, 1.0);
  // The full overlap has another label: semantic 0 < 0.6, the half overlap wins.
  d = DecideObjectMerge(seg.View("cabinet"), {half.View("cabinet"), full.View("table")}, o);
  EXPECT_EQ(d.candidate_idx, 0);
  EXPECT_NEAR(d.geometric, 0.7, 1e-12);
  // Geometry below theta_geo: a new node.
  o.min_geometric_similarity = 0.75;
  EXPECT_EQ(DecideObjectMerge(seg.View("cabinet"), {half.View("cabinet")}, o).candidate_idx, -1);
}

TEST(MergeDecisions, FeaturesUseCosine) {
  ObjectMergeOptions o;
  const Cloud seg(Line(0, 10), o.overlap_radius_m, {1, 0});
  const Cloud close(Line(0, 10), o.overlap_radius_m, {0.8f, 0.6f});  // cosine 0.8
  const Cloud orth(Line(0, 10), o.overlap_radius_m, {0, 1});         // cosine 0
  // Labels disagree but features decide.
  EXPECT_EQ(DecideObjectMerge(seg.View("a"), {orth.View("a"), close.View("b")}, o).candidate_idx,
            1);
}

TEST(MergeDecisions, ElementSegmentJoinsEveryPassingNode) {
  ElementMergeOptions o;  // 0.6, radius 0.01
  const Cloud seg(Line(0, 10), o.overlap_radius_m);
  const Cloud left(Line(0, 5), o.overlap_radius_m);      // overlap(left, seg) = 1
  const Cloud right(Line(0.05, 5), o.overlap_radius_m);  // 1 as well
  const Cloud off(Line(0, 10, 0.01, 0.5), o.overlap_radius_m);
  EXPECT_EQ(
      DecideElementMerge(seg.View("rotate"), {left.View(""), off.View(""), right.View("")}, o),
      (std::vector<int>{0, 2}));
  EXPECT_TRUE(DecideElementMerge(seg.View(""), {off.View("")}, o).empty());
}

TEST(MergeDecisions, BatchMergeGroupsTransitively) {
  ObjectMergeOptions o;
  const Cloud a(Line(0, 10), o.overlap_radius_m), b(Line(0.05, 10), o.overlap_radius_m),
      c(Line(0.1, 10), o.overlap_radius_m), d(Line(3, 10), o.overlap_radius_m);
  // a~b, b~c, a!~c directly (overlap 0.2 + margin) but transitively one group; d alone.
  const auto groups =
      DecideObjectBatchMerge({a.View("x"), d.View("x"), b.View("x"), c.View("x")}, o);
  ASSERT_EQ(groups.size(), 1u);
  EXPECT_EQ(groups[0], (std::vector<int>{0, 2, 3}));
  // Different labels never merge.
  EXPECT_TRUE(DecideObjectBatchMerge({a.View("x"), b.View("y")}, o).empty());
  ElementMergeOptions e;
  EXPECT_EQ(DecideElementBatchMerge({a.View(""), a.View("")}, e).size(), 1u);
}

TEST(MergeDecisions, ObjectMergeRejectsDistantBoxesWithoutBuildingTheirGrid) {
  ObjectMergeOptions o;
  const Cloud seg(Line(0, 10), o.overlap_radius_m), far(Line(5, 10), o.overlap_radius_m);
  int grids_built = 0;
  MergeView lazy = far.View("cabinet");
  lazy.grid = GridRef([&]() -> const PointGrid& {
    ++grids_built;
    return far.grid;
  });
  EXPECT_EQ(DecideObjectMerge(seg.View("cabinet"), {lazy}, o).candidate_idx, -1);
  EXPECT_EQ(grids_built, 0);
  // Another label: rejected by the semantic test, also before any grid.
  MergeView near = seg.View("table");
  near.grid = lazy.grid;
  EXPECT_EQ(DecideObjectMerge(seg.View("cabinet"), {near}, o).candidate_idx, -1);
  EXPECT_EQ(grids_built, 0);
}

TEST(MergeDecisions, ElementSurvivorIsUnderTheParentMostDetectionsChose) {
  // Parent 4 has 2 + 3 = 5 detections, parent 1 has 4: the first member under 4 survives.
  EXPECT_EQ(ChooseElementSurvivor(std::vector<ElementGroupMember>{{1, 4}, {4, 2}, {-1, 9}, {4, 3}}),
            1u);
  // A tie goes to the older (lower) parent node.
  EXPECT_EQ(ChooseElementSurvivor(std::vector<ElementGroupMember>{{7, 2}, {3, 2}}), 1u);
  // Orphans only: the first one.
  EXPECT_EQ(ChooseElementSurvivor(std::vector<ElementGroupMember>{{-1, 1}, {-1, 5}}), 0u);
  // Orphan detections do not count towards a parent.
  EXPECT_EQ(ChooseElementSurvivor(std::vector<ElementGroupMember>{{-1, 9}, {2, 1}}), 1u);
}

TEST(MergeDecisions, VotesAndRunningMean) {
  EXPECT_EQ(MajorityLabel({{"cabinet", 2}, {"table", 3}}), "table");
  EXPECT_EQ(MajorityLabel({{"b", 2}, {"a", 2}}), "a");  // tie: alphabetical
  EXPECT_EQ(MajorityLabel({}), "");
  std::vector<float> f;
  UpdateRunningMean(f, 0, std::vector<float>{1, 2});
  EXPECT_EQ(f, (std::vector<float>{1, 2}));
  UpdateRunningMean(f, 1, std::vector<float>{3, 4});  // (f*1 + x) / 2
  EXPECT_EQ(f, (std::vector<float>{2, 3}));
  UpdateRunningMean(f, 2, std::vector<float>{5, 6});  // (f*2 + x) / 3
  EXPECT_EQ(f, (std::vector<float>{3, 4}));
  UpdateRunningMean(f, 3, std::vector<float>{1});  // wrong length: ignored
  EXPECT_EQ(f, (std::vector<float>{3, 4}));
  std::vector<float> zero;
  UpdateRunningMean(zero, 1, std::vector<float>{4, 8});  // node without feature: zero vector start
  EXPECT_EQ(zero, (std::vector<float>{2, 4}));
}

TEST(Options, PaperConfigGivesThePaperThresholdsAndBehaviour) {
  Config config = Config::FromFile(testing::SourceDir() / "configs" / "paper.json");
  const BuilderOptions o = BuilderOptions::FromConfig(config);
  EXPECT_DOUBLE_EQ(o.filter.min_object_confidence, 0.4);
  EXPECT_DOUBLE_EQ(o.filter.min_element_confidence, 0.4);
  EXPECT_DOUBLE_EQ(o.filter.max_box_area_ratio, 0.7);
  EXPECT_TRUE(o.filter.keep_elements);
  EXPECT_DOUBLE_EQ(o.association.min_fraction_inside, 1.0);
  EXPECT_DOUBLE_EQ(o.object_merge.min_geometric_similarity, 0.5);
  EXPECT_DOUBLE_EQ(o.object_merge.min_semantic_similarity, 0.6);
  EXPECT_DOUBLE_EQ(o.element_merge.min_overlap, 0.6);
  EXPECT_EQ(o.node_filter.min_detections, 3);
  // The paper's behaviour where fungraph added steps (docs/pipeline.md).
  EXPECT_DOUBLE_EQ(o.association.contact_radius_m, 0.0);
  EXPECT_TRUE(o.association.keep_orphan_elements);  // the paper's evaluation keeps them (Sec. IV-B)
  EXPECT_FALSE(o.element_merge.orphans_join_any_parent);
  EXPECT_FALSE(o.element_merge.batch_merge_across_parents);
  EXPECT_TRUE(o.object_merge.denoise_every_merge);
  EXPECT_TRUE(o.element_merge.denoise_every_merge);
}

TEST(Options, FungraphConfigIsTheTunedDefaultsWithPaperJsonsKeys) {
  Config config = Config::FromFile(testing::SourceDir() / "configs" / "fungraph.json");
  const BuilderOptions o = BuilderOptions::FromConfig(config);
  const BuilderOptions d;  // in-class defaults: the tuned behaviour
  EXPECT_EQ(DetectionFilterOptions::Table().ToJson(o.filter),
            DetectionFilterOptions::Table().ToJson(d.filter));
  EXPECT_EQ(AssociationOptions::Table().ToJson(o.association),
            AssociationOptions::Table().ToJson(d.association));
  EXPECT_EQ(ObjectMergeOptions::Table().ToJson(o.object_merge),
            ObjectMergeOptions::Table().ToJson(d.object_merge));
  EXPECT_EQ(ElementMergeOptions::Table().ToJson(o.element_merge),
            ElementMergeOptions::Table().ToJson(d.element_merge));
  EXPECT_EQ(NodeFilterOptions::Table().ToJson(o.node_filter),
            NodeFilterOptions::Table().ToJson(d.node_filter));
  EXPECT_DOUBLE_EQ(o.association.contact_radius_m, 0.03);
  // Same groups and keys in both files.
  auto keys = [](const std::string& name) {
    std::ifstream in(testing::SourceDir() / "configs" / name);
    const nlohmann::json j = nlohmann::json::parse(in);
    std::vector<std::string> out;
    for (const auto& [group, value] : j.items()) {
      out.push_back(group);
      if (value.is_object())
        for (const auto& [key, v] : value.items()) out.push_back(group + "." + key);
    }
    return out;
  };
  EXPECT_EQ(keys("paper.json"), keys("fungraph.json"));
}

TEST(Options, TheOldSingleConfidenceKeyIsRejected) {
  Config config =
      Config::FromJson(nlohmann::json{{"detection_filter", {{"min_confidence", 0.3}}}}, "old.json");
  try {
    BuilderOptions::FromConfig(config);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("detection_filter.min_confidence: unknown key"), std::string::npos) << what;
    EXPECT_NE(what.find("min_object_confidence"), std::string::npos) << what;
    EXPECT_NE(what.find("min_element_confidence"), std::string::npos) << what;
  }
}

TEST(Options, BadValuesNameTheKey) {
  Config config = Config::FromJson(
      nlohmann::json{{"object_merge", {{"min_geometric_similarity", 1.5}}}}, "x.json");
  try {
    BuilderOptions::FromConfig(config);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("object_merge.min_geometric_similarity"),
              std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("1.5"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace fungraph::graph
