#pragma once
// Table V of the paper: human ratings of element namers (docs/llm.md, "Table V").
//   fungraph-bench naming-sheet: builds of one scene that differ only in --namer; N elements
//     sampled with a seed, each element's best view with its box and its parent's drawn, one
//     contact sheet of crops per namer and one blinded CSV rating sheet;
//   fungraph-bench naming-score: the filled sheet read back, Correct / Partial / Wrong per namer
//     and element group (handle, knob, button, other), as the paper's table.
// The JSON and Markdown of the score are made by the app (tables.h).

#include <cstdint>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/core/mat.hpp>
#include <string>
#include <utility>
#include <vector>

#include "fungraph/core/scene_graph.h"
#include "fungraph/graph/labels.h"
#include "fungraph/io/sequence.h"

namespace fungraph::bench {

// One build of the scene, named after its namer ("--graph NAME=PATH/graph.json").
struct NamerGraph {
  std::string namer;
  std::filesystem::path path;
  SceneGraph graph;
};
// Splits "NAME=PATH" (kUsage when there is no '=' or either side is empty); NAME becomes part of
// a file name, so it must be a safe one (kBadInput naming --graph and the value).
std::pair<std::string, std::filesystem::path> ParseNamerGraphFlag(const std::string& flag);
// Reads each graph; kUsage for a namer given twice, kBadInput naming the graph file when its
// element ids are not the first graph's (the builds must differ only in --namer).
std::vector<NamerGraph> ReadNamerGraphs(
    const std::vector<std::pair<std::string, std::filesystem::path>>& flags);

// Element ids in natural order ("F2" before "F10").
bool ElementIdLess(const std::string& a, const std::string& b);
// The graph's element ids shuffled with Rng(seed) (sorted first, so only the seed matters).
std::vector<std::string> ShuffledElementIds(const SceneGraph& graph, uint64_t seed);

struct SheetElement {
  std::string id;
  std::string affordance;  // "" when the node has none
  graph::NamingView view;
};
struct NamingSheet {
  std::vector<std::string> namers;                                  // as given
  std::vector<SheetElement> elements;                               // ElementIdLess order
  std::map<std::string, std::map<std::string, std::string>> names;  // namer -> element -> name
  size_t without_view = 0;  // sampled elements skipped: no frame shows their box
};
// Walks ShuffledElementIds(first graph, seed) and keeps the first `n` elements that have a view
// (graph::BestNamingView with their parent); fewer when the scene has fewer.
NamingSheet SampleNamingSheet(const io::Sequence& sequence, const std::vector<NamerGraph>& graphs,
                              size_t n, uint64_t seed);

// One row of ratings.csv.
struct RatingRow {
  std::string element_id, affordance, namer, name, rating;
  size_t line = 0;  // 1-based line in the file (0 when not read from one)
};
inline constexpr const char* kRatingsHeader = "element_id,affordance,namer,name,rating";
// Every (element, namer) pair with an empty rating, shuffled with Rng(seed, 1) so that a rater
// does not see a namer's rows together.
std::vector<RatingRow> BlindedRatingRows(const NamingSheet& sheet, uint64_t seed);
// RFC 4180: fields with a comma, a quote or a line break are quoted; lines end with "\n".
std::string RatingsCsv(const std::vector<RatingRow>& rows);
// Reads the sheet back (a UTF-8 byte order mark and CRLF line ends, as spreadsheets write them,
// are accepted). With `require_ratings`, each rating must be correct, partial or wrong (or c, p,
// w; any case), stored lowercased in full. Throws kBadInput naming `source`:<line> and the value
// for a wrong header, a row without 5 fields, a missing or unknown rating, a duplicate
// (element, namer) pair.
std::vector<RatingRow> ParseRatingsCsv(const std::string& text, const std::string& source,
                                       bool require_ratings = true);
std::vector<RatingRow> ReadRatingsCsv(const std::filesystem::path& path);

// Per element of the sheet, its view with the element's box in green and the parent's in blue,
// cropped around both with a margin and scaled into tile_px x tile_px.
std::vector<cv::Mat> SheetCrops(const io::Sequence& sequence, const NamingSheet& sheet,
                                int tile_px = 320);
// A grid of the crops, 5 per row, each captioned with the element id and, when `namer` is not
// empty, that namer's name.
cv::Mat ContactSheet(const std::vector<cv::Mat>& crops, const NamingSheet& sheet,
                     const std::string& namer);
cv::Mat ContactSheet(const io::Sequence& sequence, const NamingSheet& sheet,
                     const std::string& namer, int tile_px = 320);
// What was sampled: per element its frame, the drawn boxes ([x, y, x + width, y + height] in
// cv::Rect pixel indices) and the names.
nlohmann::json NamingSheetJson(const io::Sequence& sequence, const NamingSheet& sheet,
                               uint64_t seed);
// Writes DIR/sheet_<namer>.png per namer, DIR/sheet.png (ids only: what raters see beside the
// blinded CSV), DIR/sheet.json and DIR/ratings.csv, each atomically; returns the paths.
std::vector<std::filesystem::path> WriteNamingSheet(const io::Sequence& sequence,
                                                    const NamingSheet& sheet, uint64_t seed,
                                                    const std::filesystem::path& dir);

// Table V's element groups: handle (hook_pull, hook_turn), knob (rotate, pinch_pull), button
// (key_press, tip_push), other (the rest, or no affordance).
std::string ElementGroup(const std::string& affordance);
inline const std::vector<std::string>& ElementGroups() {
  static const std::vector<std::string> groups = {"handle", "knob", "button", "other"};
  return groups;
}

struct RatingCounts {
  size_t correct = 0, partial = 0, wrong = 0;
  size_t n() const { return correct + partial + wrong; }
  void Add(const std::string& rating);
};
struct NamerScore {
  std::map<std::string, RatingCounts> groups;  // ElementGroup -> counts (groups with ratings)
  RatingCounts total;
};
// namer -> its counts, from rows whose ratings ParseRatingsCsv checked.
std::map<std::string, NamerScore> ScoreRatings(const std::vector<RatingRow>& rows);

}  // namespace fungraph::bench
