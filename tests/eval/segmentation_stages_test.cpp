// The stages of ScoreSegmentation (segmentation_stages.h), each on a case worked out by hand.

#include "fungraph/eval/segmentation_stages.h"

#include <gtest/gtest.h>

#include <cmath>

#include "fungraph/core/error.h"
#include "support/test_support.h"

namespace fungraph::eval::stages {
namespace {

using fungraph::testing::CatchError;

PredictionMask Pred(int cls, double conf, std::vector<uint32_t> idx) {
  PredictionMask p;
  p.class_id = cls;
  p.confidence = conf;
  p.vertex_indices = std::move(idx);
  p.source = "pred.txt:1";
  return p;
}

TEST(SegmentationStages, CountGtValuesCountsExcludedApart) {
  const auto c = CountGtValues({0, 1001, 1001, kExcludeId, 2001, kExcludeId});
  EXPECT_TRUE(c.dense);
  EXPECT_EQ(c.num_excluded, 2u);
  EXPECT_EQ(c.CountOf(0), 1u);
  EXPECT_EQ(c.CountOf(1001), 2u);
  EXPECT_EQ(c.CountOf(2001), 1u);
  EXPECT_EQ(c.CountOf(kExcludeId), 0u);
  EXPECT_EQ(c.CountOf(5000), 0u);  // beyond the largest value
  // A value of 2^22 or more switches to the sparse table (no 4M-entry array for one vertex).
  const auto sparse = CountGtValues({1001, 1u << 30});
  EXPECT_FALSE(sparse.dense);
  EXPECT_EQ(sparse.CountOf(1u << 30), 1u);
  EXPECT_EQ(sparse.CountOf(1001), 1u);
}

TEST(SegmentationStages, InstanceOfFollowsTheOfficialLoader) {
  EXPECT_EQ(InstanceOf(3001, GtEncoding::kTask1, 9), std::make_pair(3001u, 2));
  EXPECT_EQ(InstanceOf(999, GtEncoding::kTask1, 9).second, -1);    // background
  EXPECT_EQ(InstanceOf(10001, GtEncoding::kTask1, 9).second, -1);  // class 10
  EXPECT_EQ(InstanceOf(3, GtEncoding::kTask2, 1), std::make_pair(1003u, 0));
  EXPECT_EQ(InstanceOf(0, GtEncoding::kTask2, 1).second, -1);
  EXPECT_EQ(InstanceOf(kExcludeId, GtEncoding::kTask2, 1).second, -1);
}

TEST(SegmentationStages, CollectInstancesOrdersByIdAndDropsClassesOutsideTheSet) {
  // Raw values: 8001 (plug_in), 2002, 2001 (key_press twice), 500 (background).
  const auto counts = CountGtValues({8001, 2002, 2002, 2001, 500, 8001, 8001});
  const auto all = CollectInstances(counts, GtEncoding::kTask1, 9, ClassSet::kAll);
  ASSERT_EQ(all.instances.size(), 3u);
  EXPECT_EQ(all.instances[0].id, 2001u);
  EXPECT_EQ(all.instances[1].id, 2002u);
  EXPECT_EQ(all.instances[1].vert_count, 2u);
  EXPECT_EQ(all.instances[2].id, 8001u);
  EXPECT_EQ(all.instances[2].class_idx, 7);
  EXPECT_EQ(all.Find(2002), 1);
  EXPECT_EQ(all.Find(500), -1);
  const auto seven = CollectInstances(counts, GtEncoding::kTask1, 9, ClassSet::kPaper7);
  EXPECT_EQ(seven.instances.size(), 2u);
  EXPECT_EQ(seven.gt_dropped_class_set, 1u);
  EXPECT_EQ(seven.Find(8001), -1);  // its vertices are background now
}

TEST(SegmentationStages, KeepPredictionRemovesExcludedVerticesAndRecordsIntersections) {
  // Vertices 0..5: instance 1001 on {0,1,2}, excluded {3}, instance 2001 on {4,5}.
  const std::vector<uint32_t> gt = {1001, 1001, 1001, kExcludeId, 2001, 2001};
  const auto table = CollectInstances(CountGtValues(gt), GtEncoding::kTask1, 9, ClassSet::kAll);
  PreparedUnit unit;
  unit.instances = table.instances;
  unit.dropped_per_class.assign(9, 0);
  std::vector<uint64_t> inter(unit.instances.size(), 0);
  // Class 1 over {1,2,3,4}: 3 kept vertices (3 is excluded), 2 of them on 1001; vertex 4 lies on
  // a class-2 instance and does not count for a class-1 prediction.
  KeepPrediction(Pred(1, 0.5, {1, 2, 3, 4}), gt, table, GtEncoding::kTask1, ClassSet::kAll, inter,
                 unit);
  ASSERT_EQ(unit.predictions.size(), 1u);
  EXPECT_EQ(unit.predictions[0].vert_count, 3u);
  ASSERT_EQ(unit.predictions[0].touching.size(), 1u);
  EXPECT_EQ(unit.predictions[0].touching[0], std::make_pair(0u, uint64_t{2}));
  EXPECT_EQ(unit.instances[0].touching[0], std::make_pair(0u, uint64_t{2}));
  EXPECT_EQ(inter, std::vector<uint64_t>(2, 0));  // scratch returned clean
  // Only the excluded vertex: dropped, counted under its class.
  KeepPrediction(Pred(2, 0.9, {3}), gt, table, GtEncoding::kTask1, ClassSet::kAll, inter, unit);
  EXPECT_EQ(unit.predictions.size(), 1u);
  EXPECT_EQ(unit.dropped_per_class[1], 1u);
  // plug_in under paper7: validated, then dropped by the class set.
  KeepPrediction(Pred(8, 0.9, {0}), gt, table, GtEncoding::kTask1, ClassSet::kPaper7, inter, unit);
  EXPECT_EQ(unit.pred_dropped_class_set, 1u);
  // Indices must be increasing, unique and inside the scan.
  const auto unsorted = CatchError([&] {
    KeepPrediction(Pred(1, 0.1, {2, 1}), gt, table, GtEncoding::kTask1, ClassSet::kAll, inter,
                   unit);
  });
  EXPECT_EQ(unsorted.kind(), ErrorKind::kBadInput);
  EXPECT_NE(std::string(unsorted.what()).find("pred.txt:1"), std::string::npos);
  const auto beyond = CatchError([&] {
    KeepPrediction(Pred(1, 0.1, {6}), gt, table, GtEncoding::kTask1, ClassSet::kAll, inter, unit);
  });
  EXPECT_NE(std::string(beyond.what()).find("vertex count 6"), std::string::npos);
}

TEST(SegmentationStages, ValidatePredictionChecksClassAndConfidence) {
  EXPECT_NO_THROW(ValidatePrediction(Pred(9, 0.5, {}), GtEncoding::kTask1));
  EXPECT_EQ(CatchError([&] { ValidatePrediction(Pred(2, 0.5, {}), GtEncoding::kTask2); }).kind(),
            ErrorKind::kBadInput);
  EXPECT_EQ(CatchError([&] { ValidatePrediction(Pred(1, NAN, {}), GtEncoding::kTask1); }).kind(),
            ErrorKind::kBadInput);
}

TEST(SegmentationStages, SelectUnitsInClassSetDropsTask2UnitsNeedingPlugIn) {
  EvalUnit a, b;
  a.name = "v_a";
  a.annotation_classes_known = b.annotation_classes_known = true;
  a.annotation_class_ids = {1, 4};
  b.name = "v_b";
  b.annotation_class_ids = {8};
  b.predictions = {Pred(1, 0.5, {0}), Pred(1, 0.4, {1})};
  SegmentationResult r;
  const std::vector<EvalUnit> units = {a, b};
  const auto kept = SelectUnitsInClassSet(units, GtEncoding::kTask2, ClassSet::kPaper7, r);
  ASSERT_EQ(kept.size(), 1u);
  EXPECT_EQ(kept[0]->name, "v_a");
  EXPECT_EQ(r.num_units_dropped_class_set, 1u);
  EXPECT_EQ(r.num_predictions_dropped_class_set, 2u);
  SegmentationResult all;
  EXPECT_EQ(SelectUnitsInClassSet(units, GtEncoding::kTask2, ClassSet::kAll, all).size(), 2u);
  // Task 1 never drops units: the class set acts on instances and predictions.
  EXPECT_EQ(SelectUnitsInClassSet(units, GtEncoding::kTask1, ClassSet::kPaper7, all).size(), 2u);
}

TEST(SegmentationStages, AverageOverClassesSkipsClassesWithoutGt) {
  SegmentationResult r;
  ClassScores with_gt, without_gt;
  with_gt.has_gt = true;
  with_gt.num_gt_instances = 2;
  for (size_t t = 0; t < kNumThresholds; ++t) with_gt.ap_at[t] = t < kNumApThresholds ? 0.5 : 1.0;
  with_gt.ap_at[0] = 1.0;  // AP50
  without_gt.num_predictions = 3;
  r.classes = {with_gt, without_gt};
  AverageOverClasses(r);
  EXPECT_DOUBLE_EQ(r.classes[0].ap, (1.0 + 8 * 0.5) / 9);
  EXPECT_DOUBLE_EQ(r.classes[0].ap50, 1.0);
  EXPECT_DOUBLE_EQ(r.classes[0].ap25, 1.0);
  EXPECT_TRUE(std::isnan(r.classes[1].ap));
  EXPECT_DOUBLE_EQ(r.ap, r.classes[0].ap);  // the class without GT is not averaged
  EXPECT_EQ(r.num_gt_instances, 2u);
  EXPECT_EQ(r.num_predictions, 3u);
  SegmentationResult none;
  none.classes = {without_gt};
  AverageOverClasses(none);
  EXPECT_TRUE(std::isnan(none.ap));
}

TEST(SegmentationStages, ScoreClassCellsGivesNanWithoutGtAndZeroWithoutPredictions) {
  auto classes = EmptyClassScores(GtEncoding::kTask1, 3);
  EXPECT_EQ(classes[1].name, "key_press");
  classes[0].has_gt = classes[1].has_gt = true;
  // Class 1: one GT, one perfect prediction; class 2: GT without predictions; class 3: neither.
  PreparedUnit unit;
  unit.instances = {{1001, 0, 4, {{0, 4}}}, {2001, 1, 2, {}}};
  unit.predictions = {{0, 0.8, 4, {{0, 4}}}};
  ScoreClassCells({unit}, {1, 0, 0}, classes);
  for (size_t t = 0; t < kNumThresholds; ++t) {
    EXPECT_DOUBLE_EQ(classes[0].ap_at[t], 1.0) << t;
    EXPECT_EQ(classes[1].ap_at[t], 0.0) << t;
    EXPECT_TRUE(std::isnan(classes[2].ap_at[t])) << t;
  }
}

}  // namespace
}  // namespace fungraph::eval::stages
