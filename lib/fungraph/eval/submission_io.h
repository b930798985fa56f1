#pragma once
// Files of the SceneFun3D evaluation (FORMATS.md §4): official GT txt folders (one integer per
// line, one line per scan vertex), submission folders (`<visit>.txt` / `<visit>_<desc_id>.txt`
// listing `predicted_masks/<...>.txt [class_id] <confidence>` with RLE masks), and writing
// submission folders. Everything that touches files for the scoring lives here; the algorithms
// are in segmentation_ap.h.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "fungraph/core/error.h"
#include "fungraph/eval/segmentation_ap.h"

namespace fungraph::eval {

// One GT txt file: one non-negative integer per line (what np.savetxt(fmt='%i') writes). Throws
// kBadInput naming file and line for anything else, kMissingInput if absent.
std::vector<uint32_t> ReadGtFile(const std::filesystem::path& path);
void WriteGtFile(const std::filesystem::path& path, const std::vector<uint32_t>& ids);

// Unit names (file stems) of the *.txt files of a GT folder, sorted. Throws kMissingInput if the
// folder is absent and kBadInput if it holds no .txt file.
std::vector<std::string> ListGtUnits(const std::filesystem::path& gt_dir);

// How submission files are read. Default: as the official SceneFun3D scripts read them (what they
// score, fungraph scores to the same number; each tolerated deviation from the canonical format
// is a `Leniency`). `strict`: the canonical format only (FORMATS.md §4), every deviation is a
// problem; all problems are listed, then kBadInput (exit 3) is thrown.
struct ReadOptions {
  bool strict = false;
};

// One tolerated deviation from the canonical format. Kinds (LeniencyKinds()):
//   class_id_out_of_range   Task 1 class id (an integer) outside 1..9: line skipped (official)
//   confidence_python_float confidence that only Python's float() reads (`1_0.5`, underflow)
//   line_comment            text from '#' on is a comment (np.loadtxt)
//   rle_odd_token           odd trailing RLE value ignored
//   rle_start_below_1       RLE start <= 0: Python negative-index slice (`0 k`: last vertex iff
//                           k > vertex count, else nothing)
//   rle_length_below_1      RLE length <= 0: an empty run
//   rle_runs_unsorted       runs not in increasing order
//   rle_runs_overlap        runs share vertices (union)
//   rle_run_past_end        run ends past the vertex count (clipped)
struct Leniency {
  std::string kind;
  std::string where;   // prediction file:line
  std::string detail;  // the value, or the mask file
};
const std::vector<std::string>& LeniencyKinds();

// Warnings gathered while reading (a missing or empty prediction file), in unit order.
struct ReadReport {
  std::vector<std::string> warnings;
  std::vector<std::string> units_without_prediction_file;
  std::vector<std::string> units_with_empty_prediction_file;
  // Units (queries "<visit>_<desc_id>") left out by a class set (LoadQueries with kPaper7).
  std::vector<std::string> units_dropped_class_set;
  bool strict = false;
  std::vector<Leniency> leniencies;  // unit order, then line order
  size_t predictions_skipped = 0;    // lines skipped (class_id_out_of_range)
  // Why the official scripts would give no number on this submission (they stop on an empty or
  // missing prediction file, a missing mask, a Task 2 description without a mask left after
  // exclusion); fungraph scores it anyway as documented.
  std::vector<std::string> official_would_fail;
};

// Everything read from one prediction file. `problems` are errors (kBadInput / kMissingInput,
// naming file and line): in strict mode every deviation from the canonical format; in both modes
// what the official scripts fail on too (wrong number of fields, a class id that is no integer,
// a confidence that is no finite number, an RLE value that is no integer, a mask path outside the
// folder, a missing mask file).
struct PredictionFileRead {
  std::vector<PredictionMask> predictions;
  bool missing = false, empty = false;
  std::vector<Leniency> leniencies;
  size_t skipped = 0;
  std::vector<Error> problems;
};
PredictionFileRead ReadPredictionFile(const std::filesystem::path& pred_dir,
                                      const std::string& unit, GtEncoding encoding,
                                      size_t vertex_count, const ReadOptions& options);

// Reads `<pred_dir>/<unit>.txt`: Task 1 lines `<mask path> <class_id> <confidence>`, Task 2 lines
// `<mask path> <confidence>` (class 1), official-compatible (ReadOptions{}). A missing or empty
// file gives no predictions and sets `*missing`/`*empty`. Mask paths are relative to pred_dir and
// must stay inside it (no `..` out, no absolute path, no symlink out). Throws the first problem.
std::vector<PredictionMask> ReadPredictionFile(const std::filesystem::path& pred_dir,
                                               const std::string& unit, GtEncoding encoding,
                                               size_t vertex_count, bool* missing, bool* empty);

// Reads the prediction files of many units (parallel), adding leniencies and skipped counts to
// `report` (not the missing / empty files: the callers word those). Throws once after reading all
// when there are problems: the problem itself when there is one, else an Error listing every one
// (kBadInput if any is, else kMissingInput).
std::vector<PredictionFileRead> ReadPredictionFiles(const std::filesystem::path& pred_dir,
                                                    const std::vector<std::string>& units,
                                                    const std::vector<size_t>& vertex_counts,
                                                    GtEncoding encoding, const ReadOptions& options,
                                                    ReadReport& report);
// One stderr warning line per leniency kind in `report` (and the same lines in its warnings).
void WarnLeniencies(ReadReport& report);

// Loads every unit of a GT folder with its predictions (parallel over units). Task 2 units of one
// visit must have the same vertex count (a length mismatch is a kBadInput error).
std::vector<EvalUnit> LoadUnitsFromGtDir(const std::filesystem::path& gt_dir,
                                         const std::filesystem::path& pred_dir, GtEncoding encoding,
                                         ReadReport& report, const ReadOptions& options = {});

// Attaches predictions read from a submission folder to units built elsewhere.
void AttachPredictions(std::vector<EvalUnit>& units, const std::filesystem::path& pred_dir,
                       GtEncoding encoding, ReadReport& report, const ReadOptions& options = {});

// Writes one unit's predictions in the official layout: `<out_dir>/<unit>.txt` and
// `<out_dir>/predicted_masks/<unit>_<NNN>.txt` (RLE over `vertex_count`). Confidences are written
// with the shortest text that reads back to the same double. Task 2 lines omit the class id.
void WriteSubmissionUnit(const std::filesystem::path& out_dir, const std::string& unit,
                         const std::vector<PredictionMask>& predictions, size_t vertex_count,
                         GtEncoding encoding);

}  // namespace fungraph::eval
