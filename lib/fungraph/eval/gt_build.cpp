#include "fungraph/eval/gt_build.h"

#include <algorithm>

#include "fungraph/core/error.h"
#include "fungraph/eval/segmentation_ap.h"

namespace fungraph::eval {
namespace {

void CheckIndices(const Annotation& a, size_t vertex_count, const std::string& source) {
  for (uint32_t v : a.indices)
    if (v >= vertex_count)
      ThrowBadInput(source,
                    "annotation " + a.annot_id + " indexes a vertex beyond the scan's " +
                        std::to_string(vertex_count) + " vertices",
                    std::to_string(v));
}

bool IsExclude(const Annotation& a) { return a.label && *a.label == Affordance::kExclude; }

}  // namespace

std::vector<uint32_t> ExcludedIndices(const SceneAnnotations& annotations, size_t vertex_count,
                                      const std::string& source) {
  std::vector<uint32_t> out;
  for (const auto& a : annotations.annotations) {
    if (!IsExclude(a)) continue;
    CheckIndices(a, vertex_count, source);
    out.insert(out.end(), a.indices.begin(), a.indices.end());
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

std::vector<uint32_t> BuildTask1Gt(const SceneAnnotations& annotations, size_t vertex_count,
                                   const std::string& source) {
  std::vector<uint32_t> ids(vertex_count, 0);
  uint32_t k = 0;
  for (const auto& a : annotations.annotations) {
    if (!a.label)
      ThrowBadInput(source,
                    "annotation " + a.annot_id +
                        " has no label; Task 1 GT needs the v0.2 release format with labels",
                    a.annot_id);
    if (IsExclude(a)) continue;
    CheckIndices(a, vertex_count, source);
    const uint64_t value = static_cast<uint64_t>(AffordanceClassId(*a.label)) * 1000 + k + 1;
    if (value > 65535)
      ThrowBadInput(source, "too many annotations: the official uint16 GT value would overflow",
                    std::to_string(value));
    for (uint32_t v : a.indices) ids[v] = static_cast<uint32_t>(value);
    ++k;
  }
  for (uint32_t v : ExcludedIndices(annotations, vertex_count, source)) ids[v] = kExcludeId;
  return ids;
}

std::vector<uint32_t> BuildTask2Gt(const SceneAnnotations& annotations,
                                   const TaskDescription& description, size_t vertex_count,
                                   const std::string& source) {
  std::vector<uint32_t> ids(vertex_count, 0);
  for (uint32_t v : ExcludedIndices(annotations, vertex_count, source)) ids[v] = kExcludeId;
  if (description.annot_ids.size() >= kExcludeId)
    ThrowBadInput(source,
                  "description " + description.desc_id +
                      " has more than 254 annotations (the official uint8 GT would collide "
                      "with the exclusion value 255)",
                  std::to_string(description.annot_ids.size()));
  for (size_t i = 0; i < description.annot_ids.size(); ++i) {
    const auto& wanted = description.annot_ids[i];
    const auto it = std::find_if(annotations.annotations.begin(), annotations.annotations.end(),
                                 [&](const Annotation& a) { return a.annot_id == wanted; });
    if (it == annotations.annotations.end())
      ThrowBadInput(
          source, "description " + description.desc_id + " names an annotation that does not exist",
          wanted);
    CheckIndices(*it, vertex_count, source);
    for (uint32_t v : it->indices) ids[v] = static_cast<uint32_t>(i + 1);
  }
  return ids;
}

}  // namespace fungraph::eval
