#pragma once
// SceneFun3D instance-segmentation AP (Task 1 functionality segmentation, Task 2 affordance
// grounding), exactly as the official toolkit's ScanNet-derived script computes it
// (FORMATS.md §4, docs/evaluation.md):
//   - GT is a per-vertex id array: Task 1 `class_id*1000 + k + 1`, Task 2 `i + 1` (read as
//     1000 + i + 1, one class), 255 = excluded, 0 = background.
//   - Excluded vertices are removed from GT and predictions; a prediction left empty is dropped.
//   - Per IoU threshold and class: GT instances in increasing id order each scan the predictions
//     that touch them in prediction order; the first unused one with IoU > threshold matches and
//     is used up; later ones with IoU > threshold are false positives (the lower score of the pair)
//     and are not used up; predictions that exceed the threshold with no GT are false positives.
//   - AP: one PR point per distinct score, plus (recall 0, precision 1), no envelope,
//     AP = sum_j P_j (R_{j-1} - R_{j+1}) / 2 with R_{-1} = R_0 and a trailing 0.
// This file holds the algorithm only; reading folders is in submission_io.h.

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace fungraph::eval {

// Value marking excluded vertices in GT files (the toolkit's EXCLUDE_ID).
inline constexpr uint32_t kExcludeId = 255;

// Which affordance classes are scored. kAll = the official nine (SceneFun3D toolkit). kPaper7 =
// the FunGraph paper's seven (Sec. V: plug_in (8) and unplug (9) are dropped with their
// annotations): Task 1 drops GT instances and predictions of classes 8 and 9 (their GT vertices
// count as background, as if the annotations were absent) and lists and averages the seven
// classes only; Task 2 drops every unit (description) with a plug_in / unplug annotation, which
// needs the annotations' labels (EvalUnit::annotation_class_ids, set by BuildUnitsFromScenes).
enum class ClassSet { kAll, kPaper7 };
// "all" | "paper7"; anything else throws kUsage naming the value and the allowed ones.
ClassSet ParseClassSet(const std::string& name);
std::string ClassSetName(ClassSet classes);
// True when `class_id` (1..9) is scored under `classes`.
bool ClassInSet(int class_id, ClassSet classes);

enum class GtEncoding {
  kTask1,  // class_id*1000 + k + 1; class = id / 1000 in 1..9
  kTask2,  // i + 1 in 1..254 for the i-th annotation of the description; one class (id 1)
};

// One prediction over the uncropped scan vertices of its unit.
struct PredictionMask {
  int class_id = 1;  // 1..9 (Task 2: 1)
  double confidence = 0;
  std::vector<uint32_t> vertex_indices;  // sorted, unique, < vertex count
  std::string source;                    // "file:line" for messages and reports
};

// One evaluation unit: a visit (Task 1) or one task description (Task 2).
struct EvalUnit {
  std::string name;                         // "<visit>" or "<visit>_<desc_id>"
  std::vector<uint32_t> gt_ids;             // one value per scan vertex
  std::vector<PredictionMask> predictions;  // in prediction-file order
  bool predictions_missing = false;         // no prediction file (counted as no predictions)
  // Task 2: class ids (1..9) of the description's annotations, for ClassSet::kPaper7. Known only
  // when the unit was built from annotations (BuildUnitsFromScenes); a GT folder cannot say.
  bool annotation_classes_known = false;
  std::vector<int> annotation_class_ids;
};

// IoU thresholds. The nine of the official AP come first, numerically identical to the official
// np.arange(0.5, 0.95, 0.05) (0.6000000000000001, ...); then 0.25 (AP25) and 0.10 (AP10, the
// FunGraph paper's extra figure, not in the official script).
inline constexpr size_t kNumApThresholds = 9;
inline constexpr size_t kIdx25 = 9;
inline constexpr size_t kIdx10 = 10;
inline constexpr size_t kNumThresholds = 11;
std::array<double, kNumThresholds> IouThresholds();

// Average precision from scored matches exactly as the official script: `scores[i]` with
// `is_true[i]` (matched GT or false positive) and `hard_false_negatives` unmatched GT.
// Returns 0 when there are no scores (the caller decides NaN vs 0 from has_gt/has_pred).
double AveragePrecision(const std::vector<double>& scores, const std::vector<uint8_t>& is_true,
                        size_t hard_false_negatives);

struct ClassScores {
  int class_id = 0;
  std::string name;
  bool has_gt = false;
  // NaN when the class has no GT anywhere (it then does not enter the averages).
  double ap = 0, ap50 = 0, ap25 = 0, ap10 = 0;
  std::array<double, kNumThresholds> ap_at{};  // per threshold, IouThresholds() order
  size_t num_gt_instances = 0;
  size_t num_predictions = 0;          // kept (non-empty after exclusion)
  size_t num_predictions_dropped = 0;  // empty after removing excluded vertices
};

struct SegmentationResult {
  GtEncoding encoding = GtEncoding::kTask1;
  ClassSet class_set = ClassSet::kAll;
  // Task 1: the classes of the class set in id order (nine, or seven for kPaper7); Task 2: one
  // pooled class.
  std::vector<ClassScores> classes;
  // Means over classes with GT (NaN when no class has GT).
  double ap = 0, ap50 = 0, ap25 = 0, ap10 = 0;
  size_t num_units = 0;
  size_t num_units_without_predictions = 0;  // missing or empty prediction files
  size_t num_gt_instances = 0;
  size_t num_predictions = 0;
  size_t num_predictions_dropped = 0;
  size_t num_excluded_vertices = 0;
  size_t num_vertices = 0;
  // Dropped by the class set (kPaper7; all 0 for kAll). Task 1: GT instances and predictions of
  // classes 8/9 (the predictions are still validated). Task 2: units with a plug_in / unplug
  // annotation, and the predictions of those units. Dropped units are not in num_units.
  size_t num_gt_instances_dropped_class_set = 0;
  size_t num_predictions_dropped_class_set = 0;
  size_t num_units_dropped_class_set = 0;
  std::vector<std::string> units_dropped_class_set;  // their names, input order
};

// Scores all units together (pooled per class). Throws kBadInput naming the prediction's source
// when a class id is outside 1..9 (Task 2: not 1), an index is out of range, unsorted or repeated,
// or the confidence is not finite. Parallel over units; the result does not depend on threads.
// `classes` = kPaper7 with Task 2 throws kUsage when a unit's annotation classes are unknown
// (units read from an official GT folder: build them from the scene folders instead).
SegmentationResult ScoreSegmentation(const std::vector<EvalUnit>& units, GtEncoding encoding,
                                     ClassSet classes = ClassSet::kAll);

}  // namespace fungraph::eval
