#pragma once
// The stages of ScoreSegmentation (segmentation_ap.h), each testable alone:
//   SelectUnitsInClassSet -> Prepare (CountGtValues -> CollectInstances -> KeepPrediction per
//   prediction) -> TallyUnits -> ScoreClassCells (MatchUnit + AveragePrecision per class and
//   threshold) -> KeepClassesOfSet -> AverageOverClasses.
// Internal to eval: callers outside it use ScoreSegmentation.

#include <cstdint>
#include <map>
#include <utility>
#include <vector>

#include "fungraph/eval/segmentation_ap.h"

namespace fungraph::eval::stages {

// Vertex count of each raw GT value (excluded vertices counted apart). Dense for values below
// 2^22 (every real GT file), sparse beyond, so an absurd value cannot allocate gigabytes.
struct GtValueCounts {
  bool dense = false;
  std::vector<uint64_t> dense_counts;          // index = raw value
  std::map<uint32_t, uint64_t> sparse_counts;  // raw value -> count
  size_t num_excluded = 0;                     // vertices marked kExcludeId
  uint64_t CountOf(uint32_t raw) const;
};
GtValueCounts CountGtValues(const std::vector<uint32_t>& gt_ids);

// A GT instance of one unit (distinct id after exclusion).
struct GtInstance {
  uint32_t id = 0;    // as the official script sees it (Task 2: 1000 + i + 1)
  int class_idx = 0;  // 0-based index into SegmentationResult::classes
  uint64_t vert_count = 0;
  std::vector<std::pair<uint32_t, uint64_t>> touching;  // (prediction idx, intersection)
};

// The id the official loader produces for a raw GT value, and its class index (-1: not an
// instance: background, excluded, or a value outside the classes).
std::pair<uint32_t, int> InstanceOf(uint32_t raw, GtEncoding encoding, int num_classes);

// A unit's GT instances in increasing official id, and the instance of each raw value.
struct InstanceTable {
  std::vector<GtInstance> instances;
  size_t gt_dropped_class_set = 0;  // Task 1: instances of classes outside the class set
  bool dense = false;
  std::vector<int32_t> dense_index;           // raw value -> instance idx, -1: none
  std::map<uint32_t, uint32_t> sparse_index;  // raw value -> instance idx
  int64_t Find(uint32_t raw) const;           // -1: the value is no instance
};
InstanceTable CollectInstances(const GtValueCounts& counts, GtEncoding encoding, int num_classes,
                               ClassSet classes);

// A prediction after exclusion, with the instances it overlaps.
struct KeptPrediction {
  int class_idx = 0;
  double confidence = 0;
  uint64_t vert_count = 0;                              // after removing excluded vertices
  std::vector<std::pair<uint32_t, uint64_t>> touching;  // (instance idx, intersection), id order
};

struct PreparedUnit {
  std::vector<GtInstance> instances;  // increasing id
  std::vector<KeptPrediction> predictions;
  size_t num_excluded = 0;
  std::vector<size_t> dropped_per_class;
  size_t gt_dropped_class_set = 0;    // GT instances of classes outside the class set
  size_t pred_dropped_class_set = 0;  // predictions of classes outside the class set
};

// Throws kBadInput naming pred.source for a class id outside the encoding's range or a
// confidence that is not finite.
void ValidatePrediction(const PredictionMask& pred, GtEncoding encoding);

// Adds one validated prediction to `unit` (whose instances are set): intersections with the
// instances of its class, or a count of why it was dropped (empty after exclusion, or a class
// outside the set). Throws kBadInput for an index out of range, unsorted or repeated.
// `inter` is scratch of one entry per instance, all 0 on entry and on return.
void KeepPrediction(const PredictionMask& pred, const std::vector<uint32_t>& gt_ids,
                    const InstanceTable& table, GtEncoding encoding, ClassSet classes,
                    std::vector<uint64_t>& inter, PreparedUnit& unit);

PreparedUnit Prepare(const EvalUnit& unit, GtEncoding encoding, int num_classes, ClassSet classes);

// Task 2 under a reduced class set drops the descriptions needing a class outside it (counted in
// `result`); throws kUsage when a unit's annotation labels are unknown.
std::vector<const EvalUnit*> SelectUnitsInClassSet(const std::vector<EvalUnit>& units,
                                                   GtEncoding encoding, ClassSet class_set,
                                                   SegmentationResult& result);

// One ClassScores per internal class (Task 2: the pooled functional_element), counts zero.
std::vector<ClassScores> EmptyClassScores(GtEncoding encoding, int num_classes);

// Adds the prepared units' counts to `result` and `classes`; has_pred[c] = any kept prediction.
void TallyUnits(const std::vector<const EvalUnit*>& units,
                const std::vector<PreparedUnit>& prepared, std::vector<ClassScores>& classes,
                std::vector<uint8_t>& has_pred, SegmentationResult& result);

// Scored entries for one class and threshold from one unit, appended to scores/is_true.
void MatchUnit(const PreparedUnit& unit, int class_idx, double threshold,
               std::vector<double>& scores, std::vector<uint8_t>& is_true,
               size_t& hard_false_negatives);

// ap_at of every class and threshold (NaN without GT, 0 without predictions); parallel over
// cells, each into its own slot.
void ScoreClassCells(const std::vector<PreparedUnit>& prepared,
                     const std::vector<uint8_t>& has_pred, std::vector<ClassScores>& classes);

// The classes the result lists: Task 1 those of the class set, Task 2 the pooled one.
void KeepClassesOfSet(std::vector<ClassScores>& classes, SegmentationResult& result);

// Per-class AP / AP50 / AP25 / AP10 from ap_at, the totals, and their means over classes with GT.
void AverageOverClasses(SegmentationResult& result);

}  // namespace fungraph::eval::stages
