#pragma once
// SceneFun3D annotation, description and motion JSON (FORMATS.md §2), release v0.2 and the 2024
// pre-release variant (flat lists with visit_id per entry, no labels).

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "fungraph/core/scene_types.h"

namespace fungraph::io {

// One entry per visit found in the file (a release file holds one; a pre-release file several),
// in order of first appearance. visit_id (int or string) is returned as a string.
std::vector<SceneAnnotations> ReadAnnotationsFile(const std::filesystem::path& path);
SceneAnnotations ParseAnnotations(const nlohmann::json& j, const std::string& source);  // one visit
// Throws kBadInput naming the file, annotation and index when an index is >= vertex_count.
void CheckAnnotationIndices(const SceneAnnotations& a, size_t vertex_count,
                            const std::string& source);
void WriteAnnotations(const std::filesystem::path& path, const SceneAnnotations& a);

struct SceneDescriptions {
  std::string visit_id;
  std::vector<TaskDescription> descriptions;
};
// Per-visit release files and flat lists with visit_id per entry. `annot_id` (a string or a list
// of strings) is optional: test-split descriptions have none and get empty annot_ids.
std::vector<SceneDescriptions> ReadDescriptionsFile(const std::filesystem::path& path);
void WriteDescriptions(const std::filesystem::path& path, const SceneDescriptions& d);

struct SceneMotions {
  std::string visit_id;
  std::vector<Motion> motions;
};
SceneMotions ReadMotionsFile(const std::filesystem::path& path);
void WriteMotions(const std::filesystem::path& path, const SceneMotions& m);

// ARKitScenes <video>_3dod_annotation.json: boxes in that video's ARKit frame.
std::vector<ObjectBox> Read3dodAnnotation(const std::filesystem::path& path);
void Write3dodAnnotation(const std::filesystem::path& path, const std::vector<ObjectBox>& boxes);

}  // namespace fungraph::io
