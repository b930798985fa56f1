#pragma once
// Typed access to the fields of parsed JSON inputs: the one accessor set of fungraph's readers.
// Every accessor checks the type (and the range, for integers) and throws kBadInput naming the
// file (`source`), the place (`where`, e.g. "answer 'd3'") and the offending value, so a reader
// never lets nlohmann's type_error escape as an internal error.
// Parse the text with ParseJsonText (json_parse.h) first.

#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

namespace fungraph {

// obj[key]; throws if obj is not an object or has no `key`.
const nlohmann::json& RequireJsonField(const nlohmann::json& obj, std::string_view key,
                                       const std::string& source, const std::string& where);
// The fields as typed values; throws if absent or of another type.
std::string RequireJsonString(const nlohmann::json& obj, std::string_view key,
                              const std::string& source, const std::string& where);
double RequireJsonNumber(const nlohmann::json& obj, std::string_view key, const std::string& source,
                         const std::string& where);
int64_t RequireJsonInt(const nlohmann::json& obj, std::string_view key, const std::string& source,
                       const std::string& where,
                       int64_t min_value = std::numeric_limits<int64_t>::min(),
                       int64_t max_value = std::numeric_limits<int64_t>::max());
const nlohmann::json& RequireJsonArray(const nlohmann::json& obj, std::string_view key,
                                       const std::string& source, const std::string& where);

// The same for optional fields: `fallback` when absent (or when obj is not an object: the caller
// checks the object itself), an error when present with the wrong type.
std::string OptionalJsonString(const nlohmann::json& obj, std::string_view key,
                               const std::string& fallback, const std::string& source,
                               const std::string& where);
double OptionalJsonNumber(const nlohmann::json& obj, std::string_view key, double fallback,
                          const std::string& source, const std::string& where);
int64_t OptionalJsonInt(const nlohmann::json& obj, std::string_view key, int64_t fallback,
                        const std::string& source, const std::string& where,
                        int64_t min_value = std::numeric_limits<int64_t>::min(),
                        int64_t max_value = std::numeric_limits<int64_t>::max());
bool OptionalJsonBool(const nlohmann::json& obj, std::string_view key, bool fallback,
                      const std::string& source, const std::string& where);
// An empty array / object when absent.
const nlohmann::json& OptionalJsonArray(const nlohmann::json& obj, std::string_view key,
                                        const std::string& source, const std::string& where);
const nlohmann::json& OptionalJsonObject(const nlohmann::json& obj, std::string_view key,
                                         const std::string& source, const std::string& where);

// The string value of j["format"] when j is an object holding a string there, else "": for
// sniffing which kind of file an input is, without throwing.
std::string JsonFormatOf(const nlohmann::json& j);

// Checks the header of a fungraph JSON file: j is an object, j["format"] == format and
// j["version"] is the integer `version`. Throws kBadInput naming the file, the value found and
// what was expected; `hint` says which tool writes such files.
void CheckJsonHeader(const nlohmann::json& j, std::string_view format, int64_t version,
                     const std::string& source, const std::string& hint = {});

}  // namespace fungraph
