#include "fungraph/io/file_lists.h"

#include <algorithm>
#include <fstream>

#include "fungraph/core/error.h"
#include "fungraph/io/parse_util.h"
#include "fungraph/io/scenefun3d_scene.h"

namespace fungraph::io {
namespace fs = std::filesystem;
namespace {

std::ifstream OpenText(const fs::path& path) {
  std::ifstream in(path);
  if (!in || fs::is_directory(path)) ThrowMissingInput(path);
  return in;
}

bool AllDigits(std::string_view s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
}

std::vector<std::string> SplitCsv(std::string_view line) {
  std::vector<std::string> fields;
  size_t start = 0;
  while (true) {
    const size_t comma = line.find(',', start);
    fields.emplace_back(detail::Trim(line.substr(
        start, comma == std::string_view::npos ? std::string_view::npos : comma - start)));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return fields;
}

// Rows of a CSV with a header; `on_row(fields, line_no)` per non-blank line.
template <typename OnRow>
std::vector<std::string> ReadCsv(const fs::path& path, OnRow&& on_row) {
  auto in = OpenText(path);
  std::string line;
  size_t line_no = 0;
  std::vector<std::string> header;
  while (std::getline(in, line)) {
    ++line_no;
    if (detail::Trim(line).empty()) continue;
    auto fields = SplitCsv(detail::Trim(line));
    if (header.empty()) {
      header = std::move(fields);
      continue;
    }
    if (fields.size() != header.size())
      ThrowBadInput(path.string() + ":" + std::to_string(line_no),
                    "expected " + std::to_string(header.size()) +
                        " comma-separated fields, found " + std::to_string(fields.size()),
                    detail::Shorten(detail::Trim(line)));
    on_row(fields, line_no);
  }
  if (header.empty()) ThrowBadInput(path, "CSV file is empty (expected a header line)");
  return header;
}

int Column(const std::vector<std::string>& header, const std::string& name, const fs::path& path) {
  const auto it = std::find(header.begin(), header.end(), name);
  if (it == header.end()) {
    std::string have;
    for (const auto& h : header) have += (have.empty() ? "" : ",") + h;
    ThrowBadInput(path, "CSV header lacks column '" + name + "'", have);
  }
  return static_cast<int>(it - header.begin());
}

}  // namespace

std::vector<std::string> ReadSceneList(const fs::path& path) {
  auto in = OpenText(path);
  std::vector<std::string> ids;
  std::string line;
  size_t line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    const auto id = detail::Trim(line);
    if (id.empty()) continue;
    if (!AllDigits(id))
      ThrowBadInput(path.string() + ":" + std::to_string(line_no),
                    "expected one numeric visit id per line", detail::Shorten(id));
    ids.emplace_back(id);
  }
  return ids;
}

std::vector<VisitVideo> ReadVisitVideoList(const fs::path& path) {
  std::vector<std::vector<std::string>> rows;
  std::vector<size_t> lines;
  const auto header = ReadCsv(path, [&](std::vector<std::string>& f, size_t line_no) {
    rows.push_back(std::move(f));
    lines.push_back(line_no);
  });
  const int visit = Column(header, "visit_id", path);
  const int video = Column(header, "video_id", path);
  std::vector<VisitVideo> out;
  for (size_t i = 0; i < rows.size(); ++i) {
    for (int c : {visit, video})
      if (!AllDigits(rows[i][c]))
        ThrowBadInput(path.string() + ":" + std::to_string(lines[i]),
                      "expected a numeric " + header[c], rows[i][c]);
    out.push_back({rows[i][visit], rows[i][video]});
  }
  return out;
}

fs::file_type FollowedEntryType(const fs::directory_entry& e) {
  std::error_code ec;
  const fs::file_status s = e.status(ec);
  if (ec && ec != std::errc::no_such_file_or_directory && ec != std::errc::not_a_directory)
    ThrowBadInput(e.path(), "cannot follow this folder entry", ec.message(),
                  "a symlink that loops or points nowhere readable; remove or fix it");
  return ec ? fs::file_type::not_found : s.type();
}

SkyDirection ParseSkyDirection(const std::string& text) {
  std::string t = text;
  std::transform(t.begin(), t.end(), t.begin(), [](unsigned char c) { return std::tolower(c); });
  if (t == "up") return SkyDirection::kUp;
  if (t == "down") return SkyDirection::kDown;
  if (t == "left") return SkyDirection::kLeft;
  if (t == "right") return SkyDirection::kRight;
  return SkyDirection::kUnknown;
}

std::string SkyDirectionName(SkyDirection d) {
  switch (d) {
    case SkyDirection::kUp:
      return "Up";
    case SkyDirection::kDown:
      return "Down";
    case SkyDirection::kLeft:
      return "Left";
    case SkyDirection::kRight:
      return "Right";
    case SkyDirection::kUnknown:
      return "Unknown";
  }
  return "Unknown";
}

std::vector<ArkitVideoMetadata> ReadArkitMetadata(const fs::path& path) {
  std::vector<std::vector<std::string>> rows;
  const auto header =
      ReadCsv(path, [&](std::vector<std::string>& f, size_t) { rows.push_back(std::move(f)); });
  const int video = Column(header, "video_id", path);
  const int sky = Column(header, "sky_direction", path);
  const auto visit_it = std::find(header.begin(), header.end(), "visit_id");
  const auto fold_it = std::find(header.begin(), header.end(), "fold");
  std::vector<ArkitVideoMetadata> out;
  out.reserve(rows.size());
  for (auto& r : rows) {
    ArkitVideoMetadata m;
    m.video_id = r[video];
    m.sky_direction = ParseSkyDirection(r[sky]);
    if (visit_it != header.end()) {
      const std::string& v = r[visit_it - header.begin()];
      if (!v.empty() && v != "NA") m.visit_id = v;
    }
    if (fold_it != header.end()) m.fold = r[fold_it - header.begin()];
    out.push_back(std::move(m));
  }
  return out;
}

SkyDirection LookupSkyDirection(const fs::path& metadata_csv, const std::string& video_id) {
  for (const auto& m : ReadArkitMetadata(metadata_csv))
    if (m.video_id == video_id) return m.sky_direction;
  return SkyDirection::kUnknown;
}

}  // namespace fungraph::io
