#pragma once
// JSON field access with errors that name the file, the place and the offending value (internal
// to lib/fungraph/io).

#include <nlohmann/json.hpp>
#include <string>

#include "fungraph/core/error.h"
#include "fungraph/core/json_parse.h"

namespace fungraph::io::detail {

// The value as JSON text, cut to 80 characters for error messages (bounded recursion).
inline std::string Brief(const nlohmann::json& j) { return BriefJson(j, 80); }

// obj[key]; throws kBadInput naming `source` and `where` if obj is not an object or lacks key.
inline const nlohmann::json& RequireField(const nlohmann::json& obj, const char* key,
                                          const std::string& source, const std::string& where) {
  if (!obj.is_object()) ThrowBadInput(source, where + " is not a JSON object", Brief(obj));
  const auto it = obj.find(key);
  if (it == obj.end()) ThrowBadInput(source, where + " has no \"" + key + "\"", Brief(obj));
  return *it;
}

}  // namespace fungraph::io::detail
