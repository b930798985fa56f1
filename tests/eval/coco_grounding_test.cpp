// COCO bbox mAP on small hand-computed cases, and per-query grounding success.

#include <gtest/gtest.h>

#include <cmath>

#include "fungraph/core/error.h"
#include "fungraph/eval/coco_eval.h"
#include "fungraph/eval/grounding_success.h"

namespace fungraph::eval {
namespace {

io::CocoAnnotation Box(int64_t id, double x, double y, double w, double h, int crowd = 0) {
  io::CocoAnnotation a;
  a.id = id;
  a.image_id = 1;
  a.category_id = 1;
  a.bbox[0] = x;
  a.bbox[1] = y;
  a.bbox[2] = w;
  a.bbox[3] = h;
  a.area = w * h;
  a.iscrowd = crowd;
  return a;
}

io::CocoResult Det(double x, double y, double w, double h, double score) {
  io::CocoResult r;
  r.image_id = 1;
  r.category_id = 1;
  r.bbox[0] = x;
  r.bbox[1] = y;
  r.bbox[2] = w;
  r.bbox[3] = h;
  r.score = score;
  return r;
}

io::CocoDataset Dataset(std::vector<io::CocoAnnotation> anns) {
  io::CocoDataset d;
  io::CocoImage im;
  im.id = 1;
  im.width = 640;
  im.height = 480;
  d.images = {im};
  d.categories = {{1, "handle", "element"}};
  d.annotations = std::move(anns);
  return d;
}

TEST(CocoEval, HandComputedPrecisionRecall) {
  // g1 found exactly (.9); d2 covers half of g2 (IoU .5, .8); d3 hits nothing (.7).
  // IoU .50: TP, TP, FP -> precision 1 at every recall point -> AP50 = 1.
  // IoU .55 .. .95 (9 thresholds): TP, FP, FP; recall stays .5 -> precision 1 at the 51 recall
  // points 0.00 .. 0.50, 0 above -> 51/101.  mAP = (1 + 9 * 51/101) / 10 = 560/1010.
  const auto r = EvaluateCocoBoxes(
      Dataset({Box(1, 0, 0, 10, 10), Box(2, 20, 20, 10, 10)}),
      {Det(0, 0, 10, 10, 0.9), Det(20, 20, 10, 5, 0.8), Det(50, 50, 10, 10, 0.7)});
  EXPECT_NEAR(r.map50, 1.0, 1e-12);
  EXPECT_NEAR(r.map75, 51.0 / 101.0, 1e-12);
  EXPECT_NEAR(r.map, 560.0 / 1010.0, 1e-12);
  EXPECT_NEAR(r.map_small, r.map, 1e-12);  // both GT boxes are small (100 px^2)
  EXPECT_EQ(r.map_medium, -1);             // no medium GT
  EXPECT_NEAR(r.ar100, (1.0 + 9 * 0.5) / 10, 1e-12);
  ASSERT_EQ(r.categories.size(), 1u);
  EXPECT_NEAR(r.categories[0].ap, r.map, 1e-12);
  EXPECT_EQ(r.categories[0].num_gt, 2u);
}

TEST(CocoEval, CrowdRegionsIgnoreDetectionsInsideThem) {
  // The top-scoring detection lies inside a crowd region (IoU = intersection / detection area =
  // 1): ignored, not a false positive, so the exact detection of g1 gives AP 1 everywhere.
  const auto r = EvaluateCocoBoxes(Dataset({Box(1, 0, 0, 40, 40), Box(2, 100, 100, 50, 50, 1)}),
                                   {Det(110, 110, 10, 10, 0.95), Det(0, 0, 40, 40, 0.5)});
  EXPECT_NEAR(r.map, 1.0, 1e-12);
  EXPECT_EQ(r.categories[0].num_gt, 1u);
  // Without the crowd flag the same detection is a false positive ranked first.
  const auto r2 = EvaluateCocoBoxes(Dataset({Box(1, 0, 0, 40, 40)}),
                                    {Det(110, 110, 10, 10, 0.95), Det(0, 0, 40, 40, 0.5)});
  EXPECT_NEAR(r2.map, 0.5, 1e-12);
}

TEST(CocoEval, MaxDetsCutPerImage) {
  const auto r = EvaluateCocoBoxes(Dataset({Box(1, 0, 0, 40, 40)}),
                                   {Det(200, 200, 10, 10, 0.9), Det(0, 0, 40, 40, 0.8)});
  EXPECT_EQ(r.ar1, 0.0);  // only the false positive is kept with maxDets 1
  EXPECT_EQ(r.ar100, 1.0);
}

TEST(CocoEval, DetectionOnUnknownImageIsAnError) {
  auto d = Det(0, 0, 1, 1, 0.5);
  d.image_id = 7;
  try {
    EvaluateCocoBoxes(Dataset({}), {d}, "det.json");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("det.json"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("7"), std::string::npos);
  }
}

TEST(GroundingSuccess, IouWithExclusionAndPerSceneRates) {
  QueryInput a;  // GT {0..9}, predicted {5..14}, 12..14 excluded: IoU 5 / 12
  a.visit_id = "420683";
  a.desc_id = "d1";
  for (uint32_t v = 0; v < 10; ++v) a.gt_indices.push_back(v);
  for (uint32_t v = 5; v < 15; ++v) a.predicted.push_back(v);
  a.excluded = {12, 13, 14};
  QueryInput b = a;  // predicted {9, 20..28}: IoU 1/19 -> AP>0 only
  b.desc_id = "d2";
  b.predicted = {9};
  for (uint32_t v = 20; v < 29; ++v) b.predicted.push_back(v);
  QueryInput c = a;  // nothing predicted
  c.visit_id = "421013";
  c.desc_id = "d3";
  c.predicted.clear();
  c.prediction_missing = true;
  const auto r = ScoreGroundingSuccess({a, b, c});
  EXPECT_DOUBLE_EQ(r.queries[0].iou, 5.0 / 12.0);
  EXPECT_TRUE(r.queries[0].success25);
  EXPECT_EQ(r.queries[0].num_predicted, 7u);
  EXPECT_DOUBLE_EQ(r.queries[1].iou, 1.0 / 19.0);
  EXPECT_FALSE(r.queries[1].success25);
  EXPECT_TRUE(r.queries[1].success_any);
  EXPECT_EQ(r.queries[2].iou, 0.0);
  ASSERT_EQ(r.scenes.size(), 2u);
  EXPECT_EQ(r.scenes[0].visit_id, "420683");
  EXPECT_EQ(r.scenes[0].num_queries, 2u);
  EXPECT_DOUBLE_EQ(r.scenes[0].rate25, 0.5);
  EXPECT_DOUBLE_EQ(r.scenes[0].rate_any, 1.0);
  EXPECT_EQ(r.total.num_queries, 3u);
  EXPECT_DOUBLE_EQ(r.total.rate25, 1.0 / 3.0);
  EXPECT_DOUBLE_EQ(r.total.rate_any, 2.0 / 3.0);
  // IoU exactly 0.25 counts as a success (>=).
  QueryInput d;
  d.gt_indices = {0, 1, 2, 3};
  d.predicted = {3};
  EXPECT_TRUE(ScoreQuery(d).success25);
}

}  // namespace
}  // namespace fungraph::eval
