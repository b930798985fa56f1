#pragma once
// Official SceneFun3D / ARKitScenes id lists (shared/data/scenefun3d-file-lists/):
// *_scenes.txt (one visit id per line), the visit/video CSVs (`visit_id,video_id`), and
// ARKitScenes metadata.csv (video_id, visit_id, sky_direction, fold, ...).

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "fungraph/core/scene_types.h"

namespace fungraph::io {

// Visit ids in file order; blank lines ignored. Throws kBadInput naming file:line for a line that
// is not a single run of digits.
std::vector<std::string> ReadSceneList(const std::filesystem::path& path);

struct VisitVideo {
  std::string visit_id;
  std::string video_id;
  bool operator==(const VisitVideo&) const = default;
};
// `visit_id,video_id` CSV with that header (train_val_set.csv, test_set*.csv).
std::vector<VisitVideo> ReadVisitVideoList(const std::filesystem::path& path);

struct ArkitVideoMetadata {
  std::string video_id;
  std::optional<std::string> visit_id;  // "NA" in the file for videos outside SceneFun3D
  SkyDirection sky_direction = SkyDirection::kUnknown;
  std::string fold;  // "Training" / "Validation"
};
// Columns are found by header name (at least video_id and sky_direction are required).
std::vector<ArkitVideoMetadata> ReadArkitMetadata(const std::filesystem::path& path);

// The type of folder entry `e` after following symlinks, for loops over input folders (frames,
// submission masks, visits). A symlink that cannot be followed because it loops (or any error but
// a dangling target, which is file_type::not_found) throws a kBadInput Error (exit 3) naming the
// entry, instead of std::filesystem's exception.
std::filesystem::file_type FollowedEntryType(const std::filesystem::directory_entry& e);
inline bool IsRegularFileEntry(const std::filesystem::directory_entry& e) {
  return FollowedEntryType(e) == std::filesystem::file_type::regular;
}
inline bool IsDirectoryEntry(const std::filesystem::directory_entry& e) {
  return FollowedEntryType(e) == std::filesystem::file_type::directory;
}

// "Up", "Down", "Left", "Right" (any case) -> the enum; anything else (e.g. "NA") -> kUnknown.
SkyDirection ParseSkyDirection(const std::string& text);
std::string SkyDirectionName(SkyDirection d);

}  // namespace fungraph::io
