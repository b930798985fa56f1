// SceneFun3D AP: hand-computed expectations (FORMATS.md §4 reference values and the official
// script's matching rules worked through on paper).

#include "fungraph/eval/segmentation_ap.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <numeric>

#include "fungraph/core/error.h"
#include "support/test_support.h"

namespace fungraph::eval {
namespace {

std::vector<uint32_t> Range(uint32_t lo, uint32_t hi) {  // [lo, hi)
  std::vector<uint32_t> v(hi - lo);
  std::iota(v.begin(), v.end(), lo);
  return v;
}

PredictionMask Pred(int cls, double conf, std::vector<uint32_t> idx) {
  PredictionMask p;
  p.class_id = cls;
  p.confidence = conf;
  p.vertex_indices = std::move(idx);
  p.source = "test:" + std::to_string(conf);
  return p;
}

// One unit of 100 vertices; `gts` = (class, [lo, hi)) in annotation order.
EvalUnit Unit(const std::vector<std::tuple<int, uint32_t, uint32_t>>& gts,
              std::vector<PredictionMask> preds, uint32_t n = 100) {
  EvalUnit u;
  u.name = "u";
  u.gt_ids.assign(n, 0);
  uint32_t k = 0;
  for (const auto& [cls, lo, hi] : gts) {
    for (uint32_t v = lo; v < hi; ++v) u.gt_ids[v] = cls * 1000 + k + 1;
    ++k;
  }
  u.predictions = std::move(preds);
  return u;
}

double Ap1(const std::vector<EvalUnit>& units) {
  return ScoreSegmentation(units, GtEncoding::kTask1).classes[0].ap;
}

TEST(SegmentationAp, ThresholdsMatchNumpyArange) {
  const auto t = IouThresholds();
  EXPECT_EQ(t[0], 0.5);
  EXPECT_EQ(t[2], 0.6000000000000001);  // np.arange(0.5, 0.95, 0.05)[2]
  EXPECT_EQ(t[8], 0.9000000000000004);
  EXPECT_EQ(t[kIdx25], 0.25);
  EXPECT_EQ(t[kIdx10], 0.10);
}

TEST(SegmentationAp, FormatsReferenceValues) {
  const auto gt = std::vector<std::tuple<int, uint32_t, uint32_t>>{{1, 0, 10}};
  EXPECT_DOUBLE_EQ(Ap1({Unit(gt, {Pred(1, 0.5, Range(0, 10))})}), 1.0);
  EXPECT_DOUBLE_EQ(Ap1({Unit(gt, {Pred(1, 0.9, Range(0, 10)), Pred(1, 0.8, Range(50, 60))})}), 1.0);
  EXPECT_DOUBLE_EQ(Ap1({Unit(gt, {Pred(1, 0.8, Range(0, 10)), Pred(1, 0.9, Range(50, 60))})}),
                   0.25);
  EXPECT_DOUBLE_EQ(Ap1({Unit(gt, {Pred(1, 1.0, Range(0, 10)), Pred(1, 1.0, Range(50, 60))})}),
                   0.75);
  EXPECT_DOUBLE_EQ(Ap1({Unit({{1, 0, 10}, {1, 20, 30}}, {Pred(1, 0.7, Range(0, 10))})}), 0.5);
}

TEST(SegmentationAp, TiedConfidencesFormOnePrPointWhateverTheOrder) {
  // TP .9 (B), TP .5 (A), FP .5: points (P 2/3, R 1), (1, .5), (1, 0)
  // AP = 2/3 * (1 - .5)/2 + 1 * (1 - 0)/2 + 1 * (.5 - 0)/2 = 11/12.
  const auto gts = std::vector<std::tuple<int, uint32_t, uint32_t>>{{1, 0, 10}, {1, 20, 30}};
  const double a = Ap1({Unit(gts, {Pred(1, 0.5, Range(0, 10)), Pred(1, 0.5, Range(50, 60)),
                                   Pred(1, 0.9, Range(20, 30))})});
  const double b = Ap1({Unit(gts, {Pred(1, 0.5, Range(50, 60)), Pred(1, 0.9, Range(20, 30)),
                                   Pred(1, 0.5, Range(0, 10))})});
  EXPECT_NEAR(a, 11.0 / 12.0, 1e-15);
  EXPECT_NEAR(b, 11.0 / 12.0, 1e-15);
}

TEST(SegmentationAp, DuplicateKeepsTheHigherScoreAsTruePositive) {
  // A (.6) matches first in file order; B (.9) is a duplicate: the FP gets min(.6, .9) and the
  // GT keeps .9, so this equals "exact (.9) + disjoint (.6)" = 1.0, not 0.25.
  const auto gt = std::vector<std::tuple<int, uint32_t, uint32_t>>{{1, 0, 10}};
  EXPECT_DOUBLE_EQ(Ap1({Unit(gt, {Pred(1, 0.6, Range(0, 10)), Pred(1, 0.9, Range(0, 10))})}), 1.0);
}

TEST(SegmentationAp, DuplicateIsNotConsumed) {
  // GT1 = [0,10), GT2 = [10,20). A = GT1 (.9); B = GT1 u GT2 (.8), IoU .5 with each.
  // IoU > .25 / .10: GT1 takes A, B is a duplicate FP (.8) yet still matches GT2 (TP .8):
  //   entries TP .9, FP .8, TP .8 -> (2/3, 1), (1, .5), (1, 0) -> 11/12.
  // IoU > .5 and above: B matches nothing (FP .8), GT2 missed -> (1/2, 1/2), (1, 1/2) -> 1/2.
  const auto r = ScoreSegmentation(
      {Unit({{1, 0, 10}, {1, 10, 20}}, {Pred(1, 0.9, Range(0, 10)), Pred(1, 0.8, Range(0, 20))})},
      GtEncoding::kTask1);
  const auto& c = r.classes[0];
  EXPECT_NEAR(c.ap25, 11.0 / 12.0, 1e-15);
  EXPECT_NEAR(c.ap10, 11.0 / 12.0, 1e-15);
  EXPECT_NEAR(c.ap50, 0.5, 1e-15);
  EXPECT_NEAR(c.ap, 0.5, 1e-15);
}

TEST(SegmentationAp, IouMustExceedTheThresholdStrictly) {
  // Prediction covers GT [0,10) plus 10 more: IoU exactly 0.5 -> not a match at 0.50.
  const auto r =
      ScoreSegmentation({Unit({{1, 0, 10}}, {Pred(1, 0.9, Range(0, 20))})}, GtEncoding::kTask1);
  EXPECT_EQ(r.classes[0].ap50, 0.0);
  EXPECT_EQ(r.classes[0].ap25, 1.0);
  // IoU 0.55 exactly (11/20) is not above 0.55; 0.6 (12/20) is not above 0.6000000000000001.
  const auto r2 =
      ScoreSegmentation({Unit({{1, 0, 12}}, {Pred(1, 0.9, Range(0, 20))})}, GtEncoding::kTask1);
  EXPECT_EQ(r2.classes[0].ap_at[1], 1.0);  // 0.6 > 0.55
  EXPECT_EQ(r2.classes[0].ap_at[2], 0.0);  // 0.6 vs 0.6000000000000001
}

TEST(SegmentationAp, ExclusionRemovesAPredictionAndTrimsOthers) {
  auto u = Unit({{1, 0, 10}}, {Pred(1, 0.8, Range(0, 10)), Pred(1, 0.9, Range(20, 30))});
  for (uint32_t v = 20; v < 30; ++v) u.gt_ids[v] = kExcludeId;
  auto r = ScoreSegmentation({u}, GtEncoding::kTask1);
  EXPECT_DOUBLE_EQ(r.classes[0].ap, 1.0);  // 0.25 if the excluded prediction counted
  EXPECT_EQ(r.classes[0].num_predictions, 1u);
  EXPECT_EQ(r.classes[0].num_predictions_dropped, 1u);
  EXPECT_EQ(r.num_excluded_vertices, 10u);
  // A prediction reaching into the excluded region: only its kept part counts (IoU 1).
  u.predictions = {Pred(1, 0.8, Range(0, 30))};
  for (uint32_t v = 10; v < 20; ++v) u.gt_ids[v] = kExcludeId;
  r = ScoreSegmentation({u}, GtEncoding::kTask1);
  EXPECT_DOUBLE_EQ(r.classes[0].ap, 1.0);
}

TEST(SegmentationAp, ClassAbsentFromGtCostsNothingAndMissedClassCountsZero) {
  auto r = ScoreSegmentation(
      {Unit({{1, 0, 10}}, {Pred(1, 0.8, Range(0, 10)), Pred(2, 0.9, Range(40, 50))})},
      GtEncoding::kTask1);
  EXPECT_TRUE(std::isnan(r.classes[1].ap));
  EXPECT_FALSE(r.classes[1].has_gt);
  EXPECT_EQ(r.classes[1].num_predictions, 1u);
  EXPECT_DOUBLE_EQ(r.ap, 1.0);
  r = ScoreSegmentation({Unit({{1, 0, 10}, {3, 20, 30}}, {Pred(1, 0.8, Range(0, 10))})},
                        GtEncoding::kTask1);
  EXPECT_EQ(r.classes[2].ap, 0.0);
  EXPECT_DOUBLE_EQ(r.ap, 0.5);
  EXPECT_DOUBLE_EQ(r.ap50, 0.5);
  EXPECT_EQ(r.num_gt_instances, 2u);
}

TEST(SegmentationAp, NoGtAnywhereGivesNaN) {
  const auto r = ScoreSegmentation({Unit({}, {Pred(1, 0.8, Range(0, 10))})}, GtEncoding::kTask1);
  EXPECT_TRUE(std::isnan(r.ap));
}

TEST(SegmentationAp, PooledOverUnitsAndLaterAnnotationsOverwrite) {
  // Unit 1: GT [0,10) found (.9). Unit 2: GT [0,10) missed, FP (.3).
  // entries TP .9, FP .3, hard FN 1 -> (1/2, 1/2), (1, 1/2), (1, 0) -> 0.5.
  auto u1 = Unit({{4, 0, 10}}, {Pred(4, 0.9, Range(0, 10))});
  auto u2 = Unit({{4, 0, 10}}, {Pred(4, 0.3, Range(60, 70))});
  u2.name = "v";
  EXPECT_DOUBLE_EQ(ScoreSegmentation({u1, u2}, GtEncoding::kTask1).classes[3].ap, 0.5);
  // Overlapping annotations: the second overwrites [5,10) so GT1 = [0,5), GT2 = [5,15).
  const auto r = ScoreSegmentation(
      {Unit({{1, 0, 10}, {1, 5, 15}}, {Pred(1, 0.9, Range(0, 5)), Pred(1, 0.8, Range(5, 15))})},
      GtEncoding::kTask1);
  EXPECT_DOUBLE_EQ(r.classes[0].ap, 1.0);
  EXPECT_EQ(r.classes[0].num_gt_instances, 2u);
}

TEST(SegmentationAp, Task2ReadsSmallIdsAsOnePooledClass) {
  EvalUnit a;
  a.name = "420683_d1";
  a.gt_ids.assign(50, 0);
  for (uint32_t v = 0; v < 10; ++v) a.gt_ids[v] = 1;
  for (uint32_t v = 10; v < 20; ++v) a.gt_ids[v] = 2;
  for (uint32_t v = 40; v < 50; ++v) a.gt_ids[v] = kExcludeId;
  a.predictions = {Pred(1, 0.7, Range(0, 10)), Pred(1, 0.9, Range(40, 50))};  // 2nd: excluded
  const auto r = ScoreSegmentation({a}, GtEncoding::kTask2);
  ASSERT_EQ(r.classes.size(), 1u);
  EXPECT_EQ(r.classes[0].name, "functional_element");
  EXPECT_EQ(r.classes[0].num_gt_instances, 2u);
  EXPECT_DOUBLE_EQ(r.ap, 0.5);  // two GTs, one found exactly
}

TEST(SegmentationAp, AveragePrecisionDirect) {
  EXPECT_DOUBLE_EQ(AveragePrecision({0.9, 0.8}, {1, 0}, 0), 1.0);
  EXPECT_DOUBLE_EQ(AveragePrecision({0.8, 0.9}, {1, 0}, 0), 0.25);
  EXPECT_DOUBLE_EQ(AveragePrecision({0.5}, {1}, 1), 0.5);
  EXPECT_DOUBLE_EQ(AveragePrecision({}, {}, 3), 0.0);
  // No envelope: TP .9, FP .8, TP .7 -> (2/3, 1), (1/2, 1/2), (1, 1/2), (1, 0)
  // = 2/3 * (1 - 1/2)/2 + 1/2 * (1 - 1/2)/2 + 1 * (1/2 - 0)/2 + 1 * (1/2)/2 = 19/24.
  EXPECT_NEAR(AveragePrecision({0.9, 0.8, 0.7}, {1, 0, 1}, 0), 19.0 / 24.0, 1e-15);
}

TEST(SegmentationAp, RejectsBadPredictionsNamingTheSource) {
  auto expect_error = [](PredictionMask p, const std::string& needle) {
    p.source = "sub/420683.txt:3";
    try {
      ScoreSegmentation({Unit({{1, 0, 10}}, {p})}, GtEncoding::kTask1);
      FAIL() << "no error";
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), ErrorKind::kBadInput);
      EXPECT_NE(std::string(e.what()).find("sub/420683.txt:3"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  expect_error(Pred(10, 0.5, Range(0, 3)), "10");
  expect_error(Pred(0, 0.5, Range(0, 3)), "1..9");
  expect_error(Pred(1, 0.5, {5, 3}), "increasing");
  expect_error(Pred(1, 0.5, {100}), "100");
  expect_error(Pred(1, std::nan(""), {1}), "finite");
}

TEST(SegmentationAp, SameNumbersWithOneOrManyThreads) {
  std::vector<EvalUnit> units;
  for (int s = 0; s < 6; ++s) {
    auto u = Unit({{1, 0, 10}, {2, 10, 30}, {1, 40, 45}},
                  {Pred(1, 0.3 + 0.1 * s, Range(0, 9 + s % 2)), Pred(2, 0.6, Range(12, 30)),
                   Pred(1, 0.6, Range(38, 45)), Pred(2, 0.2, Range(60, 90))});
    u.name = std::to_string(s);
    units.push_back(u);
  }
  SegmentationResult one, many;
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
    one = ScoreSegmentation(units, GtEncoding::kTask1);
  }
  many = ScoreSegmentation(units, GtEncoding::kTask1);
  for (size_t c = 0; c < one.classes.size(); ++c)
    for (size_t t = 0; t < kNumThresholds; ++t) {
      const double a = one.classes[c].ap_at[t], b = many.classes[c].ap_at[t];
      EXPECT_TRUE((std::isnan(a) && std::isnan(b)) || a == b);
    }
}

}  // namespace
}  // namespace fungraph::eval
