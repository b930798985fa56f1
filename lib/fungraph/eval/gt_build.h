#pragma once
// Builds the per-vertex GT arrays exactly as the SceneFun3D toolkit's prepare_gt_val_data.py does
// (FORMATS.md §4), straight from annotations.json and the scan's vertex count:
//   Task 1 (per visit): every non-exclude annotation k (0-based, file order) writes
//     class_id*1000 + k + 1 over its indices (later annotations overwrite earlier ones); then the
//     union of all `exclude` annotations is set to 255 (exclusion wins).
//   Task 2 (per description): 255 over the union of the exclude annotations first, then i + 1 for
//     the description's i-th annotation (annotations overwrite 255 and earlier ones).

#include <cstdint>
#include <string>
#include <vector>

#include "fungraph/core/scene_types.h"

namespace fungraph::eval {

// Throws kBadInput naming `source` when an annotation has no label (the 2024 pre-release format
// cannot give Task 1 GT), an index is >= vertex_count, or a value would overflow the official
// uint16 array. `source` is usually the annotations.json path.
std::vector<uint32_t> BuildTask1Gt(const SceneAnnotations& annotations, size_t vertex_count,
                                   const std::string& source);

// Throws kBadInput when the description names an annotation id that does not exist or has more
// than 254 annotations (the official uint8 array would collide with 255).
std::vector<uint32_t> BuildTask2Gt(const SceneAnnotations& annotations,
                                   const TaskDescription& description, size_t vertex_count,
                                   const std::string& source);

// The union of the exclude annotations' indices, sorted and unique.
std::vector<uint32_t> ExcludedIndices(const SceneAnnotations& annotations, size_t vertex_count,
                                      const std::string& source);

}  // namespace fungraph::eval
