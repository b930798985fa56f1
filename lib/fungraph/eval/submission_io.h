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

#include "fungraph/eval/segmentation_ap.h"

namespace fungraph::eval {

// One GT txt file: one non-negative integer per line (what np.savetxt(fmt='%i') writes). Throws
// kBadInput naming file and line for anything else, kMissingInput if absent.
std::vector<uint32_t> ReadGtFile(const std::filesystem::path& path);
void WriteGtFile(const std::filesystem::path& path, const std::vector<uint32_t>& ids);

// Unit names (file stems) of the *.txt files of a GT folder, sorted. Throws kMissingInput if the
// folder is absent and kBadInput if it holds no .txt file.
std::vector<std::string> ListGtUnits(const std::filesystem::path& gt_dir);

// Warnings gathered while reading (a missing or empty prediction file), in unit order.
struct ReadReport {
  std::vector<std::string> warnings;
  std::vector<std::string> units_without_prediction_file;
  std::vector<std::string> units_with_empty_prediction_file;
  // Units (queries "<visit>_<desc_id>") left out by a class set (LoadQueries with kPaper7).
  std::vector<std::string> units_dropped_class_set;
};

// Reads `<pred_dir>/<unit>.txt`: Task 1 lines `<mask path> <class_id> <confidence>`, Task 2 lines
// `<mask path> <confidence>` (class 1). A missing or empty file gives no predictions and sets
// `*missing`/`*empty`. Mask paths are relative to pred_dir and must stay inside it. Errors
// (kBadInput, naming file and line): wrong number of fields, a class id that is not an integer
// in 1..9, a confidence that is not a finite number, an RLE mask that is malformed or runs beyond
// `vertex_count`. A listed mask file that does not exist is kMissingInput.
std::vector<PredictionMask> ReadPredictionFile(const std::filesystem::path& pred_dir,
                                               const std::string& unit, GtEncoding encoding,
                                               size_t vertex_count, bool* missing, bool* empty);

// Loads every unit of a GT folder with its predictions (parallel over units). Task 2 units of one
// visit must have the same vertex count (a length mismatch is a kBadInput error).
std::vector<EvalUnit> LoadUnitsFromGtDir(const std::filesystem::path& gt_dir,
                                         const std::filesystem::path& pred_dir, GtEncoding encoding,
                                         ReadReport& report);

// Attaches predictions read from a submission folder to units built elsewhere.
void AttachPredictions(std::vector<EvalUnit>& units, const std::filesystem::path& pred_dir,
                       GtEncoding encoding, ReadReport& report);

// Writes one unit's predictions in the official layout: `<out_dir>/<unit>.txt` and
// `<out_dir>/predicted_masks/<unit>_<NNN>.txt` (RLE over `vertex_count`). Confidences are written
// with the shortest text that reads back to the same double. Task 2 lines omit the class id.
void WriteSubmissionUnit(const std::filesystem::path& out_dir, const std::string& unit,
                         const std::vector<PredictionMask>& predictions, size_t vertex_count,
                         GtEncoding encoding);

}  // namespace fungraph::eval
