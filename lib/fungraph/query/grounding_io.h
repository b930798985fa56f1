#pragma once
// Grounding answers on disk, and the task queries they answer.
//
//   {"format": "fungraph-grounding", "version": 1, "scene_id": "420683", "grounder": "rules",
//    "answer_kind": "elements" | "objects" (absent: elements),
//    "answers": [{"desc_id", "description", "node_ids": [...], "element_ids": [...],
//                 "object_ids": [...], "confidence", "explanation"}]}
//
// Schema in docs/query.md. Written atomically (temporary name, then rename).

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "fungraph/query/grounding.h"

namespace fungraph::query {

inline constexpr const char* kGroundingFormat = "fungraph-grounding";
inline constexpr int kGroundingFormatVersion = 1;

nlohmann::json GroundingToJson(const GroundingResult& result);
// Throws kBadInput naming `source` and the offending value (format, version, field types).
GroundingResult GroundingFromJson(const nlohmann::json& j, const std::string& source);
void WriteGroundingFile(const std::filesystem::path& path, const GroundingResult& result);
GroundingResult ReadGroundingFile(const std::filesystem::path& path);

// The queries of `scene_id` in a SceneFun3D descriptions file (release or pre-release variant).
// A file holding one visit is used whatever its id (with a warning if it differs); a file with
// several visits must hold `scene_id`, else kBadInput names the file, the id and those present.
std::vector<TaskQuery> ReadTaskQueries(const std::filesystem::path& descriptions_json,
                                       const std::string& scene_id);

}  // namespace fungraph::query
