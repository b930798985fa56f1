#pragma once
// Ids and names that become file names (visit ids, video ids, desc_ids, scene names, --name) and
// paths read from listings (COCO file_name) are checked here, so no input can make a tool write
// or read outside the folder it was given (docs/conventions.md, "Guarantees").

#include <filesystem>
#include <string>
#include <string_view>

namespace fungraph::io {

// Longest id accepted as one file-name component (file systems allow 255 bytes; ids get suffixes).
inline constexpr size_t kMaxFileNameIdLength = 128;

// True when `id` is usable as one file-name component: 1..kMaxFileNameIdLength characters of
// [A-Za-z0-9._-], not starting with a dot (no ".", "..", hidden files).
bool IsSafeFileNameId(std::string_view id);

// Throws a kBadInput Error (exit 3) naming `source` (the file or flag the id came from), `what`
// (e.g. "desc_id") and the value, when `id` is not IsSafeFileNameId.
void ValidateFileNameId(std::string_view id, const std::string& what, const std::string& source);

// True when `path` lies inside `root` (or is `root`), after making both absolute, resolving "..",
// "." and the symlinks of the existing folders above them (not a symlink at `path` itself).
bool PathInside(const std::filesystem::path& root, const std::filesystem::path& path);

// Throws a kOutput Error (exit 5) naming `path` unless PathInside(root, path): the last guard of
// every writer that builds a path from input.
void RequireInsideOutput(const std::filesystem::path& root, const std::filesystem::path& path);

// `root / listed` for a relative path read from a listing (COCO file_name, a submission's mask
// path). Throws kBadInput (exit 3) naming `source` and the value when `listed` is empty, absolute
// or holds a ".." component. Symlinks inside `root` are the folder owner's choice and are followed.
std::filesystem::path ResolveListedPath(const std::filesystem::path& root,
                                        const std::string& listed, const std::string& source);

}  // namespace fungraph::io
