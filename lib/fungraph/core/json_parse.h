#pragma once
// The one JSON parser of fungraph: every JSON input (config, annotations, detections, graphs,
// LLM replies, ...) goes through it, so every reader shares the same input limits
// (docs/conventions.md, "Input limits and fuzzing"):
// - nesting depth at most kMaxJsonDepth (deeper input is rejected before it is parsed, so no
//   later recursion over the value -- printing it, converting it -- can exhaust the stack);
// - numbers within the range of a double (1e999 is an error naming the number, not an internal
//   error);
// - strings valid UTF-8 (nlohmann's parser checks this).
// And its writers never throw on invalid UTF-8 that came from a non-JSON input.

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>

#include "fungraph/core/error.h"

namespace fungraph {

inline constexpr int kMaxJsonDepth = 256;

struct JsonParseOptions {
  ErrorKind kind = ErrorKind::kBadInput;  // the kind of Error thrown (kConfig for config files)
  bool ignore_comments = false;           // accept // and /* */ comments (config files)
};

// Parses `text`; throws an Error of `options.kind` naming `source` and the offending byte, number
// or depth when the text is not valid JSON or breaks a limit above.
nlohmann::json ParseJsonText(std::string_view text, const std::string& source,
                             const JsonParseOptions& options = {});
// The same checks without throwing: nullopt for any text ParseJsonText would reject (for texts
// that are JSON only maybe: --set values, LLM replies).
std::optional<nlohmann::json> TryParseJson(std::string_view text, bool ignore_comments = false);

// The value as compact JSON text cut to `max_chars` (then "..."), for error messages. Never
// recurses deeper than a small bound and never throws (invalid UTF-8 is replaced by U+FFFD).
std::string BriefJson(const nlohmann::json& j, size_t max_chars = 80);
// j.dump(indent) for writers: invalid UTF-8 in a string (a label or task text from a non-JSON
// input that slipped past the readers) becomes U+FFFD instead of throwing type_error 316.
std::string DumpJson(const nlohmann::json& j, int indent = -1);

// True if `text` is well-formed UTF-8 (what every JSON string must be).
bool IsValidUtf8(std::string_view text);
// Throws kBadInput naming `source` and `what` (e.g. "label") with the text's bytes escaped when
// `text` is not valid UTF-8: for non-JSON inputs whose text ends up in a JSON output.
void RequireUtf8(std::string_view text, const std::string& source, const std::string& what);

}  // namespace fungraph
