#include "fungraph/core/json_fields.h"

#include "fungraph/core/error.h"
#include "fungraph/core/json_parse.h"

namespace fungraph {
namespace {

using nlohmann::json;

std::string Place(const std::string& where, std::string_view key) {
  return (where.empty() ? std::string() : where + ": ") + "'" + std::string(key) + "'";
}

[[noreturn]] void WrongType(const json& v, std::string_view key, const char* expected,
                            const std::string& source, const std::string& where) {
  ThrowBadInput(source, Place(where, key) + " must be " + expected, BriefJson(v));
}

const json* Find(const json& obj, std::string_view key) {
  if (!obj.is_object()) return nullptr;
  const auto it = obj.find(key);
  return it == obj.end() ? nullptr : &*it;
}

int64_t CheckedInt(const json& v, std::string_view key, const std::string& source,
                   const std::string& where, int64_t min_value, int64_t max_value) {
  // Unsigned values above INT64_MAX are out of every range a reader accepts.
  if (!v.is_number_integer() || (v.is_number_unsigned() && v.get<uint64_t>() > uint64_t(INT64_MAX)))
    WrongType(v, key, "an integer", source, where);
  const int64_t n = v.get<int64_t>();
  if (n < min_value || n > max_value)
    ThrowBadInput(source, Place(where, key) + " out of range", std::to_string(n),
                  "expected " + std::to_string(min_value) + " to " + std::to_string(max_value));
  return n;
}

}  // namespace

const json& RequireJsonField(const json& obj, std::string_view key, const std::string& source,
                             const std::string& where) {
  if (!obj.is_object())
    ThrowBadInput(source,
                  (where.empty() ? std::string("the value") : where) + " is not a JSON object",
                  BriefJson(obj));
  const json* v = Find(obj, key);
  if (!v) ThrowBadInput(source, Place(where, key) + " is missing", BriefJson(obj));
  return *v;
}

std::string RequireJsonString(const json& obj, std::string_view key, const std::string& source,
                              const std::string& where) {
  const json& v = RequireJsonField(obj, key, source, where);
  if (!v.is_string()) WrongType(v, key, "a string", source, where);
  return v.get<std::string>();
}

double RequireJsonNumber(const json& obj, std::string_view key, const std::string& source,
                         const std::string& where) {
  const json& v = RequireJsonField(obj, key, source, where);
  if (!v.is_number()) WrongType(v, key, "a number", source, where);
  return v.get<double>();
}

int64_t RequireJsonInt(const json& obj, std::string_view key, const std::string& source,
                       const std::string& where, int64_t min_value, int64_t max_value) {
  return CheckedInt(RequireJsonField(obj, key, source, where), key, source, where, min_value,
                    max_value);
}

const json& RequireJsonArray(const json& obj, std::string_view key, const std::string& source,
                             const std::string& where) {
  const json& v = RequireJsonField(obj, key, source, where);
  if (!v.is_array()) WrongType(v, key, "a list", source, where);
  return v;
}

std::string OptionalJsonString(const json& obj, std::string_view key, const std::string& fallback,
                               const std::string& source, const std::string& where) {
  const json* v = Find(obj, key);
  if (!v) return fallback;
  if (!v->is_string()) WrongType(*v, key, "a string", source, where);
  return v->get<std::string>();
}

double OptionalJsonNumber(const json& obj, std::string_view key, double fallback,
                          const std::string& source, const std::string& where) {
  const json* v = Find(obj, key);
  if (!v) return fallback;
  if (!v->is_number()) WrongType(*v, key, "a number", source, where);
  return v->get<double>();
}

int64_t OptionalJsonInt(const json& obj, std::string_view key, int64_t fallback,
                        const std::string& source, const std::string& where, int64_t min_value,
                        int64_t max_value) {
  const json* v = Find(obj, key);
  return v ? CheckedInt(*v, key, source, where, min_value, max_value) : fallback;
}

bool OptionalJsonBool(const json& obj, std::string_view key, bool fallback,
                      const std::string& source, const std::string& where) {
  const json* v = Find(obj, key);
  if (!v) return fallback;
  if (!v->is_boolean()) WrongType(*v, key, "true or false", source, where);
  return v->get<bool>();
}

const json& OptionalJsonArray(const json& obj, std::string_view key, const std::string& source,
                              const std::string& where) {
  static const json kEmpty = json::array();
  const json* v = Find(obj, key);
  if (!v) return kEmpty;
  if (!v->is_array()) WrongType(*v, key, "a list", source, where);
  return *v;
}

const json& OptionalJsonObject(const json& obj, std::string_view key, const std::string& source,
                               const std::string& where) {
  static const json kEmpty = json::object();
  const json* v = Find(obj, key);
  if (!v) return kEmpty;
  if (!v->is_object()) WrongType(*v, key, "an object", source, where);
  return *v;
}

std::string JsonFormatOf(const json& j) {
  const json* v = Find(j, "format");
  return v && v->is_string() ? v->get<std::string>() : std::string();
}

void CheckJsonHeader(const json& j, std::string_view format, int64_t version,
                     const std::string& source, const std::string& hint) {
  const std::string expected_format = "expected \"format\": \"" + std::string(format) + "\"";
  if (!j.is_object())
    ThrowBadInput(source, "not a " + std::string(format) + " file: not a JSON object", BriefJson(j),
                  hint.empty() ? expected_format : expected_format + "; " + hint);
  const json* f = Find(j, "format");
  if (!f || !f->is_string() || f->get<std::string>() != format)
    ThrowBadInput(source, "not a " + std::string(format) + " file",
                  f ? BriefJson(*f) : std::string("no \"format\""),
                  hint.empty() ? expected_format : expected_format + "; " + hint);
  const json* v = Find(j, "version");
  if (!v || !v->is_number_integer() ||
      (v->is_number_unsigned() && v->get<uint64_t>() > uint64_t(INT64_MAX)) ||
      v->get<int64_t>() != version)
    ThrowBadInput(source, "unsupported " + std::string(format) + " version",
                  v ? BriefJson(*v) : std::string("no \"version\""),
                  "this build reads version " + std::to_string(version));
}

}  // namespace fungraph
