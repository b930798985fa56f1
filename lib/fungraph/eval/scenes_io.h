#pragma once
// Ground truth built straight from SceneFun3D scene folders (annotations.json, descriptions.json
// and the laser scan's vertex count), exactly as the official preparation scripts write it, and
// the per-query inputs of the grounding-success metric. File access only; the GT rules are in
// gt_build.h.

#include <filesystem>
#include <string>
#include <vector>

#include "fungraph/eval/grounding_success.h"
#include "fungraph/eval/segmentation_ap.h"
#include "fungraph/eval/submission_io.h"
#include "fungraph/io/scenefun3d_json.h"

namespace fungraph::eval {

// Builds GT from `<root>/<visit>/<visit>_annotations.json` (+ descriptions for Task 2) and the
// laser scan's vertex count (the whole PLY checked), exactly as the official preparation script,
// for the given visits (every sub-folder with an annotations file when `visits` is empty). Units
// are sorted by name, like a GT folder's files. Task 2 units record their annotations' class ids
// (EvalUnit::annotation_class_ids), so ScoreSegmentation can apply ClassSet::kPaper7.
std::vector<EvalUnit> BuildUnitsFromScenes(const std::filesystem::path& scenes_root,
                                           const std::vector<std::string>& visits,
                                           GtEncoding encoding);
// `<root>/<visit>/<visit>_annotations.json`, the entry of `visit`. As fungraph-build: a file whose
// visit_id disagrees with its folder is refused (kBadInput); a missing file is kMissingInput; an
// empty list is kBadInput.
SceneAnnotations ReadVisitAnnotations(const std::filesystem::path& scenes_root,
                                      const std::string& visit);
// `<root>/<visit>/<visit>_descriptions.json`, the entry of `visit` (same rules; an empty file gives
// no descriptions).
io::SceneDescriptions ReadVisitDescriptions(const std::filesystem::path& scenes_root,
                                            const std::string& visit);
// Visits under `scenes_root` that have an annotations file, sorted.
std::vector<std::string> ListSceneVisits(const std::filesystem::path& scenes_root);

// Per-query grounding inputs for every description of the visits: GT = union of the task's
// annotations, excluded = the visit's exclude annotations, predicted = the union of every mask
// listed in the Task 2 submission file `<pred_dir>/<visit>_<desc_id>.txt` (a missing or empty
// file gives no prediction and a warning in `report`). With ClassSet::kPaper7, descriptions any of
// whose annotations is plug_in or unplug are left out (as the paper does) and listed in
// `report.units_dropped_class_set`; an annotation without a label (pre-release format) then
// throws kBadInput naming the annotations file.
std::vector<QueryInput> LoadQueries(const std::filesystem::path& scenes_root,
                                    const std::vector<std::string>& visits,
                                    const std::filesystem::path& pred_dir, ReadReport& report,
                                    ClassSet classes = ClassSet::kAll);

}  // namespace fungraph::eval
