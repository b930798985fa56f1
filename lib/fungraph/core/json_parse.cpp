#include "fungraph/core/json_parse.h"

#include <cstdio>

namespace fungraph {
namespace {

using json = nlohmann::json;

// Byte offset of the first '[' or '{' that opens level kMaxJsonDepth + 1, outside strings and
// (when allowed) comments; nullopt when the text stays within the bound. A linear scan before the
// parse, so a file nested 100,000 levels deep is rejected without building the value at all.
std::optional<size_t> FindTooDeepByte(std::string_view text, bool comments) {
  int depth = 0;
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '"') {
      for (++i; i < text.size() && text[i] != '"'; ++i)
        if (text[i] == '\\') ++i;
    } else if (comments && c == '/' && i + 1 < text.size() && text[i + 1] == '/') {
      while (i < text.size() && text[i] != '\n') ++i;
    } else if (comments && c == '/' && i + 1 < text.size() && text[i + 1] == '*') {
      const size_t end = text.find("*/", i + 2);
      i = end == std::string_view::npos ? text.size() : end + 1;
    } else if (c == '[' || c == '{') {
      if (++depth > kMaxJsonDepth) return i;
    } else if (c == ']' || c == '}') {
      --depth;
    }
  }
  return std::nullopt;
}

// nlohmann reports a number that overflows a double as "... number overflow parsing '1e999'".
std::string QuotedToken(const std::string& message) {
  const size_t first = message.find('\'');
  const size_t last = message.rfind('\'');
  if (first == std::string::npos || last <= first) return {};
  return message.substr(first + 1, last - first - 1);
}

void AppendBrief(const json& j, std::string& out, size_t limit);

void AppendString(const std::string& s, std::string& out, size_t limit) {
  // Only the part that can show; cutting inside a UTF-8 sequence is repaired by `replace`.
  out += json(s.substr(0, limit + 1)).dump(-1, ' ', false, json::error_handler_t::replace);
}

template <typename Container, typename AppendItem>
void AppendContainer(const Container& items, char open, char close, std::string& out, size_t limit,
                     AppendItem append_item) {
  out += open;
  bool first = true;
  for (auto it = items.begin(); it != items.end(); ++it) {
    if (out.size() > limit) return;  // the caller cuts here anyway
    if (!first) out += ',';
    first = false;
    append_item(it);
  }
  out += close;
}

// Each level appends its bracket before recursing and stops once `out` exceeds `limit`, so the
// recursion depth is bounded by `limit` + 1 whatever the nesting of `j`.
void AppendBrief(const json& j, std::string& out, size_t limit) {
  if (out.size() > limit) return;
  if (j.is_object()) {
    AppendContainer(j, '{', '}', out, limit, [&](const json::const_iterator& it) {
      AppendString(it.key(), out, limit);
      out += ':';
      AppendBrief(it.value(), out, limit);
    });
  } else if (j.is_array()) {
    AppendContainer(j, '[', ']', out, limit,
                    [&](const json::const_iterator& it) { AppendBrief(*it, out, limit); });
  } else if (j.is_string()) {
    AppendString(j.get_ref<const std::string&>(), out, limit);
  } else {
    out += j.dump();  // a scalar: no recursion
  }
}

std::string EscapeBytes(std::string_view text, size_t max_chars) {
  std::string out;
  for (const char c : text.substr(0, max_chars)) {
    const auto u = static_cast<unsigned char>(c);
    if (u >= 0x20 && u < 0x7f) {
      out += c;
    } else {
      char buf[5];
      std::snprintf(buf, sizeof buf, "\\x%02x", u);
      out += buf;
    }
  }
  return text.size() > max_chars ? out + "..." : out;
}

}  // namespace

nlohmann::json ParseJsonText(std::string_view text, const std::string& source,
                             const JsonParseOptions& options) {
  if (const auto byte = FindTooDeepByte(text, options.ignore_comments))
    throw Error(options.kind, source,
                "JSON nested deeper than " + std::to_string(kMaxJsonDepth) + " levels",
                "byte " + std::to_string(*byte),
                "no fungraph file nests more than a few levels; is this the right file?");
  try {
    return json::parse(text.begin(), text.end(), nullptr, /*allow_exceptions=*/true,
                       options.ignore_comments);
  } catch (const json::parse_error& e) {
    // nlohmann checks UTF-8 too: an ill-formed byte in a string is reported here with its byte.
    throw Error(options.kind, source, "not valid JSON", "byte " + std::to_string(e.byte), e.what());
  } catch (const json::out_of_range& e) {
    throw Error(options.kind, source, "JSON number out of the range of a double",
                QuotedToken(e.what()), "numbers must be finite and below about 1.8e308");
  } catch (const json::exception& e) {
    throw Error(options.kind, source, "not valid JSON", {}, e.what());
  }
}

std::optional<nlohmann::json> TryParseJson(std::string_view text, bool ignore_comments) {
  if (FindTooDeepByte(text, ignore_comments)) return std::nullopt;
  // Overflowing numbers and ill-formed UTF-8 make the parse fail, so discarded covers them.
  json j =
      json::parse(text.begin(), text.end(), nullptr, /*allow_exceptions=*/false, ignore_comments);
  if (j.is_discarded()) return std::nullopt;
  return j;
}

std::string BriefJson(const nlohmann::json& j, size_t max_chars) {
  std::string out;
  AppendBrief(j, out, max_chars);
  return out.size() > max_chars ? out.substr(0, max_chars) + "..." : out;
}

std::string DumpJson(const nlohmann::json& j, int indent) {
  return j.dump(indent, ' ', /*ensure_ascii=*/false, json::error_handler_t::replace);
}

bool IsValidUtf8(std::string_view text) {
  size_t i = 0;
  while (i < text.size()) {
    const auto b0 = static_cast<unsigned char>(text[i]);
    size_t len = 0;
    unsigned lo = 0x80, hi = 0xbf;  // allowed range of the second byte (RFC 3629 table)
    if (b0 < 0x80) {
      ++i;
      continue;
    } else if (b0 >= 0xc2 && b0 <= 0xdf) {
      len = 2;
    } else if (b0 >= 0xe0 && b0 <= 0xef) {
      len = 3;
      if (b0 == 0xe0) lo = 0xa0;  // no overlong forms
      if (b0 == 0xed) hi = 0x9f;  // no UTF-16 surrogates
    } else if (b0 >= 0xf0 && b0 <= 0xf4) {
      len = 4;
      if (b0 == 0xf0) lo = 0x90;  // no overlong forms
      if (b0 == 0xf4) hi = 0x8f;  // nothing above U+10FFFF
    } else {
      return false;
    }
    if (i + len > text.size()) return false;
    for (size_t k = 1; k < len; ++k) {
      const auto b = static_cast<unsigned char>(text[i + k]);
      if (b < (k == 1 ? lo : 0x80) || b > (k == 1 ? hi : 0xbf)) return false;
    }
    i += len;
  }
  return true;
}

void RequireUtf8(std::string_view text, const std::string& source, const std::string& what) {
  if (IsValidUtf8(text)) return;
  ThrowBadInput(source, what + " is not valid UTF-8", EscapeBytes(text, 80),
                "text that goes into JSON outputs must be UTF-8");
}

}  // namespace fungraph
