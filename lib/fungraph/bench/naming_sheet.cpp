#include "fungraph/bench/naming_sheet.h"

#include <algorithm>
#include <cctype>
#include <opencv2/imgproc.hpp>
#include <set>

#include "fungraph/core/error.h"
#include "fungraph/core/logging.h"
#include "fungraph/core/random.h"
#include "fungraph/io/files.h"
#include "fungraph/io/graph_json.h"
#include "fungraph/io/image.h"
#include "fungraph/io/safe_paths.h"

namespace fs = std::filesystem;

namespace fungraph::bench {
namespace {

std::vector<std::string> ElementIds(const SceneGraph& graph) {
  std::vector<std::string> ids;
  for (const GraphNode& n : graph.nodes())
    if (n.kind == NodeKind::kElement) ids.push_back(n.id);
  std::sort(ids.begin(), ids.end(), ElementIdLess);
  return ids;
}

// Fisher-Yates with the project's seeded generator (the same order on every platform).
template <typename T>
void Shuffle(std::vector<T>& v, Rng& rng) {
  for (size_t i = v.size(); i > 1; --i) std::swap(v[i - 1], v[rng.Index(i)]);
}

// The element's box and its parent's, with a margin of context, inside the image.
cv::Rect CropAround(const graph::NamingView& view, const cv::Size& image) {
  cv::Rect r = view.element_px;
  if (view.parent_px && view.parent_px->area() > 0) r |= *view.parent_px;
  const int margin = std::max(16, static_cast<int>(0.15 * std::max(r.width, r.height)));
  r = cv::Rect(r.x - margin, r.y - margin, r.width + 2 * margin, r.height + 2 * margin);
  return r & cv::Rect(0, 0, image.width, image.height);
}

// `text`, cut with "..." until it fits `width` pixels.
std::string FitText(std::string text, int width, double scale) {
  int baseline = 0;
  while (text.size() > 3 &&
         cv::getTextSize(text, cv::FONT_HERSHEY_SIMPLEX, scale, 1, &baseline).width > width)
    text = text.substr(0, text.size() - 4) + "...";
  return text;
}

constexpr int kCaptionPx = 26;
constexpr double kTextScale = 0.45;

// The crop scaled into tile_px x tile_px (aspect kept, grey border).
cv::Mat CropTile(const cv::Mat& drawn, const graph::NamingView& view, int tile_px) {
  cv::Mat tile(tile_px, tile_px, CV_8UC3, cv::Scalar(40, 40, 40));
  const cv::Mat crop = drawn(CropAround(view, drawn.size()));
  if (crop.empty()) return tile;
  const double scale =
      std::min(static_cast<double>(tile_px) / crop.cols, static_cast<double>(tile_px) / crop.rows);
  cv::Mat scaled;
  cv::resize(crop, scaled,
             cv::Size(std::max(1, static_cast<int>(crop.cols * scale)),
                      std::max(1, static_cast<int>(crop.rows * scale))),
             0, 0, scale < 1 ? cv::INTER_AREA : cv::INTER_LINEAR);
  scaled.copyTo(tile(cv::Rect((tile_px - scaled.cols) / 2, (tile_px - scaled.rows) / 2, scaled.cols,
                              scaled.rows)));
  return tile;
}

// Splits one CSV record starting at `pos` (RFC 4180); advances `pos` past its line end and
// `line` by the line breaks it holds.
std::vector<std::string> CsvRecord(const std::string& text, size_t& pos, size_t& line,
                                   const std::string& source) {
  std::vector<std::string> fields(1);
  bool quoted = false;
  const size_t first_line = line;
  while (pos < text.size()) {
    const char c = text[pos++];
    if (quoted) {
      if (c == '"' && pos < text.size() && text[pos] == '"') {
        fields.back() += '"';
        ++pos;
      } else if (c == '"') {
        quoted = false;
      } else {
        if (c == '\n') ++line;
        fields.back() += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      fields.emplace_back();
    } else if (c == '\n') {
      ++line;
      break;
    } else if (c != '\r') {
      fields.back() += c;
    }
  }
  if (quoted)
    ThrowBadInput(source + ":" + std::to_string(first_line), "a quoted field is not closed",
                  fields.back());
  return fields;
}

std::string CsvField(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

std::string Trimmed(const std::string& s) {
  const size_t a = s.find_first_not_of(" \t");
  if (a == std::string::npos) return "";
  return s.substr(a, s.find_last_not_of(" \t") - a + 1);
}

// "correct" / "partial" / "wrong" for the accepted spellings, "" otherwise.
std::string CanonicalRating(const std::string& value) {
  std::string v = Trimmed(value);
  std::transform(v.begin(), v.end(), v.begin(), [](unsigned char c) { return std::tolower(c); });
  if (v == "correct" || v == "c") return "correct";
  if (v == "partial" || v == "p") return "partial";
  if (v == "wrong" || v == "w") return "wrong";
  return "";
}

}  // namespace

std::pair<std::string, fs::path> ParseNamerGraphFlag(const std::string& flag) {
  const size_t eq = flag.find('=');
  if (eq == std::string::npos || eq == 0 || eq + 1 == flag.size())
    throw Error(ErrorKind::kUsage, {}, "--graph expects NAME=PATH/graph.json", flag,
                "e.g. --graph rules=graphs/rules/900001/graph.json");
  const std::string name = flag.substr(0, eq);
  io::ValidateFileNameId(name, "namer name", "--graph");
  return {name, flag.substr(eq + 1)};
}

std::vector<NamerGraph> ReadNamerGraphs(
    const std::vector<std::pair<std::string, fs::path>>& flags) {
  std::vector<NamerGraph> graphs;
  std::set<std::string> namers;
  for (const auto& [namer, path] : flags) {
    if (!namers.insert(namer).second)
      throw Error(ErrorKind::kUsage, {}, "--graph names a namer twice", namer,
                  "give each build its own NAME");
    graphs.push_back({namer, path, io::ReadSceneGraph(path)});
  }
  if (graphs.empty()) throw Error(ErrorKind::kUsage, {}, "give at least one --graph NAME=PATH");
  const std::vector<std::string> ids = ElementIds(graphs.front().graph);
  for (size_t g = 1; g < graphs.size(); ++g) {
    const std::vector<std::string> other = ElementIds(graphs[g].graph);
    for (const std::string& id : ids)
      if (!std::binary_search(other.begin(), other.end(), id, ElementIdLess))
        ThrowBadInput(graphs[g].path,
                      "the graph lacks an element of " + graphs.front().path.string(), id,
                      "the graphs must be builds of one scene that differ only in --namer");
    for (const std::string& id : other)
      if (!std::binary_search(ids.begin(), ids.end(), id, ElementIdLess))
        ThrowBadInput(graphs.front().path,
                      "the graph lacks an element of " + graphs[g].path.string(), id,
                      "the graphs must be builds of one scene that differ only in --namer");
  }
  return graphs;
}

bool ElementIdLess(const std::string& a, const std::string& b) {
  return a.size() != b.size() ? a.size() < b.size() : a < b;
}

std::vector<std::string> ShuffledElementIds(const SceneGraph& graph, uint64_t seed) {
  std::vector<std::string> ids = ElementIds(graph);
  Rng rng(seed);
  Shuffle(ids, rng);
  return ids;
}

NamingSheet SampleNamingSheet(const io::Sequence& sequence, const std::vector<NamerGraph>& graphs,
                              size_t n, uint64_t seed) {
  NamingSheet sheet;
  for (const auto& g : graphs) sheet.namers.push_back(g.namer);
  if (graphs.empty()) return sheet;
  const SceneGraph& first = graphs.front().graph;
  for (const std::string& id : ShuffledElementIds(first, seed)) {
    if (sheet.elements.size() >= n) break;
    const GraphNode& e = first.get(id);
    const GraphNode* parent = e.parent_id.empty() ? nullptr : first.find(e.parent_id);
    const auto view = graph::BestNamingView(sequence, e, parent);
    if (!view) {
      ++sheet.without_view;
      continue;
    }
    sheet.elements.push_back(
        {id, e.affordance ? std::string(AffordanceName(*e.affordance)) : "", *view});
  }
  std::sort(sheet.elements.begin(), sheet.elements.end(),
            [](const SheetElement& a, const SheetElement& b) { return ElementIdLess(a.id, b.id); });
  for (const auto& g : graphs)
    for (const auto& e : sheet.elements) sheet.names[g.namer][e.id] = g.graph.get(e.id).label;
  return sheet;
}

std::vector<RatingRow> BlindedRatingRows(const NamingSheet& sheet, uint64_t seed) {
  std::vector<RatingRow> rows;
  for (const auto& e : sheet.elements)
    for (const auto& namer : sheet.namers)
      rows.push_back({e.id, e.affordance, namer, sheet.names.at(namer).at(e.id), "", 0});
  Rng rng(seed, 1);
  Shuffle(rows, rng);
  return rows;
}

std::string RatingsCsv(const std::vector<RatingRow>& rows) {
  std::string out = std::string(kRatingsHeader) + "\n";
  for (const auto& r : rows)
    out += CsvField(r.element_id) + "," + CsvField(r.affordance) + "," + CsvField(r.namer) + "," +
           CsvField(r.name) + "," + CsvField(r.rating) + "\n";
  return out;
}

std::vector<RatingRow> ParseRatingsCsv(const std::string& text, const std::string& source,
                                       bool require_ratings) {
  size_t pos = text.rfind("\xEF\xBB\xBF", 0) == 0 ? 3 : 0;  // a spreadsheet's byte order mark
  size_t line = 1;
  std::string header;
  for (const auto& f : CsvRecord(text, pos, line, source))
    header += (header.empty() ? "" : ",") + f;
  if (header != kRatingsHeader)
    ThrowBadInput(source + ":1", "not a fungraph rating sheet header", header,
                  std::string(kRatingsHeader) + " (fungraph-bench naming-sheet writes it)");
  std::vector<RatingRow> rows;
  std::set<std::pair<std::string, std::string>> seen;
  while (pos < text.size()) {
    const size_t row_line = line;
    const auto fields = CsvRecord(text, pos, line, source);
    if (fields.size() == 1 && Trimmed(fields[0]).empty()) continue;  // a blank line
    const std::string where = source + ":" + std::to_string(row_line);
    if (fields.size() != 5)
      ThrowBadInput(where, "expected 5 fields (" + std::string(kRatingsHeader) + ")",
                    std::to_string(fields.size()) + " fields");
    RatingRow r{fields[0], fields[1], fields[2], fields[3], Trimmed(fields[4]), row_line};
    if (!seen.insert({r.element_id, r.namer}).second)
      ThrowBadInput(where, "element rated twice for namer " + r.namer, r.element_id);
    if (require_ratings) {
      if (r.rating.empty())
        ThrowBadInput(where, "missing rating for element " + r.element_id + ", namer " + r.namer,
                      "", "fill in correct, partial or wrong");
      const std::string canonical = CanonicalRating(r.rating);
      if (canonical.empty())
        ThrowBadInput(where, "unknown rating for element " + r.element_id, r.rating,
                      "correct, partial or wrong (or c, p, w)");
      r.rating = canonical;
    }
    rows.push_back(std::move(r));
  }
  return rows;
}

std::vector<RatingRow> ReadRatingsCsv(const fs::path& path) {
  return ParseRatingsCsv(io::ReadTextFile(path), path.string());
}

std::vector<cv::Mat> SheetCrops(const io::Sequence& sequence, const NamingSheet& sheet,
                                int tile_px) {
  std::vector<cv::Mat> crops;
  for (const SheetElement& e : sheet.elements) {
    const Frame frame = sequence.Load(e.view.frame_idx);
    const int full_size = std::max(frame.rgb.cols, frame.rgb.rows);  // no scaling: boxes stay
    crops.push_back(
        CropTile(graph::DrawNamingView(frame.rgb, e.view, true, full_size), e.view, tile_px));
  }
  return crops;
}

cv::Mat ContactSheet(const std::vector<cv::Mat>& crops, const NamingSheet& sheet,
                     const std::string& namer) {
  const size_t n = std::min(crops.size(), sheet.elements.size());
  const int tile_px = crops.empty() ? 1 : crops.front().cols;
  const int cols = static_cast<int>(std::clamp<size_t>(n, 1, 5));
  const int rows = static_cast<int>((std::max<size_t>(n, 1) + cols - 1) / cols);
  const int tile_h = tile_px + kCaptionPx;
  cv::Mat grid(rows * tile_h, cols * tile_px, CV_8UC3, cv::Scalar(0, 0, 0));
  for (size_t i = 0; i < n; ++i) {
    const SheetElement& e = sheet.elements[i];
    const int x = static_cast<int>(i % cols) * tile_px, y = static_cast<int>(i / cols) * tile_h;
    crops[i].copyTo(grid(cv::Rect(x, y, tile_px, tile_px)));
    const std::string caption = namer.empty() ? e.id : e.id + "  " + sheet.names.at(namer).at(e.id);
    cv::putText(grid, FitText(caption, tile_px - 8, kTextScale), cv::Point(x + 4, y + tile_px + 18),
                cv::FONT_HERSHEY_SIMPLEX, kTextScale, cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
  }
  return grid;
}

cv::Mat ContactSheet(const io::Sequence& sequence, const NamingSheet& sheet,
                     const std::string& namer, int tile_px) {
  return ContactSheet(SheetCrops(sequence, sheet, tile_px), sheet, namer);
}

nlohmann::json NamingSheetJson(const io::Sequence& sequence, const NamingSheet& sheet,
                               uint64_t seed) {
  auto rect = [](const cv::Rect& r) {
    return nlohmann::json{r.x, r.y, r.x + r.width, r.y + r.height};
  };
  nlohmann::json elements = nlohmann::json::array();
  for (const auto& e : sheet.elements) {
    nlohmann::json names;
    for (const auto& namer : sheet.namers) names[namer] = sheet.names.at(namer).at(e.id);
    elements.push_back({{"id", e.id},
                        {"affordance", e.affordance},
                        {"frame_id", sequence.info(e.view.frame_idx).frame_id},
                        {"element_box_px", rect(e.view.element_px)},
                        {"parent_box_px", e.view.parent_px ? rect(*e.view.parent_px) : nullptr},
                        {"names", names}});
  }
  return {{"format", "fungraph-naming-sheet"},
          {"version", 1},
          {"seed", seed},
          {"namers", sheet.namers},
          {"elements_without_view", sheet.without_view},
          {"elements", elements}};
}

std::vector<fs::path> WriteNamingSheet(const io::Sequence& sequence, const NamingSheet& sheet,
                                       uint64_t seed, const fs::path& dir) {
  std::vector<fs::path> paths;
  const std::vector<cv::Mat> crops = SheetCrops(sequence, sheet);  // each frame read once
  for (const std::string& namer : sheet.namers) {
    io::ValidateFileNameId(namer, "namer name", "--graph");
    paths.push_back(dir / ("sheet_" + namer + ".png"));
    io::RequireInsideOutput(dir, paths.back());
    io::WriteColorImage(paths.back(), ContactSheet(crops, sheet, namer));
  }
  paths.push_back(dir / "sheet.png");
  io::WriteColorImage(paths.back(), ContactSheet(crops, sheet, ""));
  paths.push_back(dir / "sheet.json");
  io::WriteJsonAtomically(paths.back(), NamingSheetJson(sequence, sheet, seed));
  paths.push_back(dir / "ratings.csv");
  io::WriteTextAtomically(paths.back(), RatingsCsv(BlindedRatingRows(sheet, seed)));
  return paths;
}

std::string ElementGroup(const std::string& affordance) {
  if (affordance == "hook_pull" || affordance == "hook_turn") return "handle";
  if (affordance == "rotate" || affordance == "pinch_pull") return "knob";
  if (affordance == "key_press" || affordance == "tip_push") return "button";
  return "other";
}

void RatingCounts::Add(const std::string& rating) {
  if (rating == "correct")
    ++correct;
  else if (rating == "partial")
    ++partial;
  else if (rating == "wrong")
    ++wrong;
  else
    throw Error(ErrorKind::kBadInput, {}, "unknown rating", rating,
                "correct, partial or wrong (read the sheet with ParseRatingsCsv)");
}

std::map<std::string, NamerScore> ScoreRatings(const std::vector<RatingRow>& rows) {
  std::map<std::string, NamerScore> scores;
  for (const auto& r : rows) {
    NamerScore& s = scores[r.namer];
    s.groups[ElementGroup(r.affordance)].Add(r.rating);
    s.total.Add(r.rating);
  }
  return scores;
}

}  // namespace fungraph::bench
