#pragma once
// File helpers every writer uses: atomic writes (temporary name, then rename, so an interrupted run
// never leaves a half-written file), whole-file reads with clear errors, JSON in and out.

#include <filesystem>
#include <functional>
#include <iosfwd>
#include <nlohmann/json.hpp>
#include <string>

namespace fungraph::io {

// Writes through `write` into "<path>.tmp-<pid>-<n>" and renames it onto `path` when `write`
// returns; on any exception the temporary is removed and the previous `path` is untouched.
// Throws a kOutput Error naming the path when the file cannot be written.
void WriteFileAtomically(const std::filesystem::path& path,
                         const std::function<void(std::ostream&)>& write, bool binary = true);
void WriteTextAtomically(const std::filesystem::path& path, const std::string& text);
// Pretty-printed (indent 2) unless indent < 0; keys keep nlohmann's sorted order (deterministic).
void WriteJsonAtomically(const std::filesystem::path& path, const nlohmann::json& j, int indent = 2);

std::string ReadTextFile(const std::filesystem::path& path);
// Throws kMissingInput if absent, kBadInput with the parser's byte position if not valid JSON.
nlohmann::json ReadJsonFile(const std::filesystem::path& path);
nlohmann::json ParseJson(std::istream& in, const std::string& source);

}  // namespace fungraph::io
