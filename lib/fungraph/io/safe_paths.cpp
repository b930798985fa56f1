#include "fungraph/io/safe_paths.h"

#include <algorithm>

#include "fungraph/core/error.h"

namespace fungraph::io {
namespace fs = std::filesystem;
namespace {

bool IsFileNameChar(char c) {
  return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '.' ||
         c == '_' || c == '-';
}

// Shown values stay short and printable: an id may be arbitrary bytes.
std::string Printable(std::string_view s) {
  std::string out;
  for (char c : s.substr(0, 200)) {
    const auto u = static_cast<unsigned char>(c);
    if (u >= 0x20 && u < 0x7f) {
      out += c;
    } else {
      static const char* kHex = "0123456789abcdef";
      out += "\\x";
      out += kHex[u >> 4];
      out += kHex[u & 15];
    }
  }
  if (s.size() > 200) out += "...";
  return out;
}

// Absolute and normalised, with the symlinks of the existing folders above it resolved; the last
// component stays as named (a symlinked image is a file inside its folder, wherever it points).
fs::path Resolved(const fs::path& p) {
  fs::path n = fs::absolute(p).lexically_normal();
  if (n.filename().empty()) n = n.parent_path();
  if (!n.has_relative_path()) return n;
  std::error_code ec;
  const fs::path parent = fs::weakly_canonical(n.parent_path(), ec);
  return (ec ? n.parent_path() : parent) / n.filename();
}

bool HasComponentPrefix(const fs::path& root, const fs::path& path) {
  auto r = root.begin(), p = path.begin();
  for (; r != root.end(); ++r, ++p) {
    if (r->empty()) continue;  // a trailing separator of root
    if (p == path.end() || *r != *p) return false;
  }
  return true;
}

}  // namespace

bool IsSafeFileNameId(std::string_view id) {
  return !id.empty() && id.size() <= kMaxFileNameIdLength && id.front() != '.' &&
         std::all_of(id.begin(), id.end(), IsFileNameChar);
}

void ValidateFileNameId(std::string_view id, const std::string& what, const std::string& source) {
  if (IsSafeFileNameId(id)) return;
  throw Error(ErrorKind::kBadInput, source, what + " cannot be used as a file name", Printable(id),
              "expected 1 to " + std::to_string(kMaxFileNameIdLength) +
                  " characters of A-Z a-z 0-9 . _ -, not starting with a dot");
}

bool PathInside(const fs::path& root, const fs::path& path) {
  return HasComponentPrefix(Resolved(root), Resolved(path));
}

void RequireInsideOutput(const fs::path& root, const fs::path& path) {
  if (!PathInside(root, path))
    throw Error(ErrorKind::kOutput, path.string(), "refusing to write outside the output folder",
                root.string());
}

fs::path ResolveListedPath(const fs::path& root, const std::string& listed,
                           const std::string& source) {
  const fs::path rel(listed);
  const auto refuse = [&](const std::string& why) {
    throw Error(ErrorKind::kBadInput, source, why, Printable(listed),
                "expected a path relative to " + root.string() + " that stays inside it");
  };
  if (listed.empty()) refuse("empty file name");
  if (rel.is_absolute() || rel.has_root_name() || rel.has_root_directory())
    refuse("absolute file name");
  for (const auto& part : rel)
    if (part == "..") refuse("file name leaves its folder ('..')");
  return root / rel;
}

}  // namespace fungraph::io
