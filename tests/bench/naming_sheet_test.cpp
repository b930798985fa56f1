// The Table V rating tool's pieces: --graph flags, seeded sampling, the blinded rating sheet and
// its CSV round trip, the contact sheet, and the scores read back (hand-computed percentages,
// errors naming the file, the line and the value). The whole path through fungraph-build and
// fungraph-bench is tests/apps/naming_e2e_test.cpp.

#include "fungraph/bench/naming_sheet.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <set>

#include "fungraph/core/error.h"
#include "fungraph/io/graph_json.h"
#include "support/test_support.h"

namespace fungraph::bench {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

// Frames of a camera at the origin looking along +z (world = camera axes), 640 x 480.
class StillSequence : public io::Sequence {
 public:
  explicit StillSequence(size_t frames) {
    for (size_t i = 0; i < frames; ++i) {
      FrameInfo f;
      f.frame_id = std::to_string(i);
      f.intrinsics = {640, 480, 500, 500, 320, 240};
      f.world_from_cam = Eigen::Isometry3d::Identity();
      infos_.push_back(f);
    }
  }
  std::string name() const override { return "still"; }
  size_t size() const override { return infos_.size(); }
  const FrameInfo& info(size_t i) const override { return infos_.at(i); }
  Frame Load(size_t i) const override {
    return {infos_.at(i), cv::Mat(480, 640, CV_8UC3, cv::Scalar(90, 90, 90)), cv::Mat()};
  }
  const std::vector<SkippedFrame>& skipped() const override { return skipped_; }

 private:
  std::vector<FrameInfo> infos_;
  std::vector<SkippedFrame> skipped_;
};

// A cabinet 3 m ahead with `elements` handles side by side, and one element behind the camera
// (no view) as F<elements + 1>; every element labelled "<prefix> <id>".
SceneGraph Cabinet(int elements, const std::string& prefix) {
  SceneGraph g;
  GraphNode cabinet;
  cabinet.id = "O1";
  cabinet.label = "cabinet";
  cabinet.bbox_m = {Eigen::Vector3d(-1, -0.5, 3), Eigen::Vector3d(1, 0.5, 3.5)};
  g.AddNode(cabinet);
  for (int i = 1; i <= elements + 1; ++i) {
    GraphNode e;
    e.id = "F" + std::to_string(i);
    e.kind = NodeKind::kElement;
    e.affordance = i % 2 ? Affordance::kHookPull : Affordance::kRotate;
    e.label = prefix + " " + e.id;
    e.parent_id = "O1";
    const double x = -0.9 + 0.1 * i;
    e.bbox_m =
        i <= elements
            ? Eigen::AlignedBox3d(Eigen::Vector3d(x, 0, 2.95), Eigen::Vector3d(x + 0.05, 0.1, 3.0))
            : Eigen::AlignedBox3d(Eigen::Vector3d(0, 0, -3), Eigen::Vector3d(0.1, 0.1, -2.9));
    e.center_m = e.bbox_m.center();
    g.AddNode(e);
  }
  return g;
}

std::vector<NamerGraph> TwoNamers(int elements) {
  return {{"rules", "rules/graph.json", Cabinet(elements, "rule")},
          {"vocab", "vocab/graph.json", Cabinet(elements, "vocab")}};
}

TEST(NamingSheet, GraphFlagsAreNameEqualsPathWithSafeNames) {
  EXPECT_EQ(ParseNamerGraphFlag("vlm=g/900001/graph.json"),
            (std::pair<std::string, fs::path>{"vlm", "g/900001/graph.json"}));
  EXPECT_EQ(ParseNamerGraphFlag("a=b=c").second, "b=c");
  for (const char* bad : {"novalue", "=path", "name="})
    EXPECT_EQ(testing::CatchError([&] { ParseNamerGraphFlag(bad); }).kind(), ErrorKind::kUsage)
        << bad;
  const Error e = testing::CatchError([] { ParseNamerGraphFlag("../up=g.json"); });
  EXPECT_EQ(e.kind(), ErrorKind::kBadInput);
  EXPECT_THAT(e.what(), HasSubstr("../up"));
}

TEST(NamingSheet, ElementIdsSortNaturally) {
  std::vector<std::string> ids = {"F10", "F2", "F1", "F100", "F11"};
  std::sort(ids.begin(), ids.end(), ElementIdLess);
  EXPECT_EQ(ids, (std::vector<std::string>{"F1", "F2", "F10", "F11", "F100"}));
}

TEST(NamingSheet, ShuffleIsAPermutationFixedByTheSeed) {
  const SceneGraph g = Cabinet(20, "x");
  const auto a = ShuffledElementIds(g, 1);
  EXPECT_EQ(a, ShuffledElementIds(g, 1));
  EXPECT_NE(a, ShuffledElementIds(g, 2));
  std::vector<std::string> sorted = a;
  std::sort(sorted.begin(), sorted.end(), ElementIdLess);
  std::vector<std::string> expected;
  for (const auto& n : g.nodes())
    if (n.kind == NodeKind::kElement) expected.push_back(n.id);  // F1 .. F21, added in order
  ASSERT_EQ(expected.size(), 21u);
  EXPECT_EQ(expected[9], "F10");
  EXPECT_EQ(sorted, expected);
}

TEST(NamingSheet, SamplesElementsWithAViewSortedAndDeterministic) {
  const StillSequence seq(3);
  const auto graphs = TwoNamers(12);
  const NamingSheet s = SampleNamingSheet(seq, graphs, 5, 7);
  ASSERT_EQ(s.elements.size(), 5u);
  EXPECT_EQ(s.namers, (std::vector<std::string>{"rules", "vocab"}));
  EXPECT_TRUE(std::is_sorted(
      s.elements.begin(), s.elements.end(),
      [](const SheetElement& a, const SheetElement& b) { return ElementIdLess(a.id, b.id); }));
  std::vector<std::string> ids;
  for (const auto& e : s.elements) ids.push_back(e.id);
  std::vector<std::string> again;
  for (const auto& e : SampleNamingSheet(seq, graphs, 5, 7).elements) again.push_back(e.id);
  EXPECT_EQ(ids, again);
  // The first five of the seed's order that have a view, whatever their position.
  std::vector<std::string> expected;
  for (const auto& id : ShuffledElementIds(graphs[0].graph, 7))
    if (id != "F13" && expected.size() < 5) expected.push_back(id);
  std::sort(expected.begin(), expected.end(), ElementIdLess);
  EXPECT_EQ(ids, expected);
  EXPECT_EQ(s.names.at("vocab").at(ids[0]), "vocab " + ids[0]);
  EXPECT_EQ(s.names.at("rules").at(ids[0]), "rule " + ids[0]);
  EXPECT_TRUE(s.elements[0].view.parent_px.has_value());
}

TEST(NamingSheet, TakesAllViewableElementsWhenNIsLarger) {
  const StillSequence seq(2);
  const NamingSheet s = SampleNamingSheet(seq, TwoNamers(4), 50, 1);
  EXPECT_EQ(s.elements.size(), 4u);
  EXPECT_EQ(s.without_view, 1u);  // F5, behind the camera
  EXPECT_EQ(s.elements.back().id, "F4");
  EXPECT_EQ(s.elements.front().affordance, "hook_pull");
}

TEST(NamingSheet, GraphsWithOtherElementsAreRefusedNamingTheGraph) {
  testing::TempDir dir;
  io::WriteSceneGraph(dir / "a", Cabinet(4, "a"));
  SceneGraph fewer = Cabinet(4, "b");
  fewer.RemoveNode("F3");
  io::WriteSceneGraph(dir / "b", fewer);
  const auto b = (dir / "b" / "graph.json").string();
  const Error e = testing::CatchError([&] {
    ReadNamerGraphs({{"a", dir / "a" / "graph.json"}, {"b", dir / "b" / "graph.json"}});
  });
  EXPECT_EQ(e.kind(), ErrorKind::kBadInput);
  EXPECT_THAT(e.what(), HasSubstr(b));
  EXPECT_THAT(e.what(), HasSubstr("'F3'"));
  // The other way round: the extra element is named in the first graph's error.
  const Error e2 = testing::CatchError([&] {
    ReadNamerGraphs({{"b", dir / "b" / "graph.json"}, {"a", dir / "a" / "graph.json"}});
  });
  EXPECT_THAT(e2.what(), HasSubstr(b + ": the graph lacks an element"));
  EXPECT_EQ(testing::CatchError([&] {
              ReadNamerGraphs({{"a", dir / "a" / "graph.json"}, {"a", dir / "a" / "graph.json"}});
            }).kind(),
            ErrorKind::kUsage);
  EXPECT_EQ(ReadNamerGraphs({{"a", dir / "a"}, {"c", dir / "a"}}).size(), 2u);
}

TEST(NamingSheet, RatingRowsAreEveryPairInABlindedFixedOrder) {
  const StillSequence seq(1);
  const NamingSheet s = SampleNamingSheet(seq, TwoNamers(10), 10, 1);
  const auto rows = BlindedRatingRows(s, 1);
  ASSERT_EQ(rows.size(), 20u);
  std::set<std::pair<std::string, std::string>> pairs;
  for (const auto& r : rows) {
    pairs.insert({r.element_id, r.namer});
    EXPECT_EQ(r.name, (r.namer == "rules" ? "rule " : "vocab ") + r.element_id);
    EXPECT_TRUE(r.rating.empty());
  }
  EXPECT_EQ(pairs.size(), 20u);
  EXPECT_EQ(RatingsCsv(rows), RatingsCsv(BlindedRatingRows(s, 1)));
  EXPECT_NE(RatingsCsv(rows), RatingsCsv(BlindedRatingRows(s, 2)));
  // Not grouped: neither by namer nor in element order.
  bool namer_changes_early = false;
  for (size_t i = 1; i < 10; ++i) namer_changes_early |= rows[i].namer != rows[0].namer;
  EXPECT_TRUE(namer_changes_early);
}

TEST(NamingSheet, CsvRoundTripsQuotesCommasAndSpreadsheetLineEnds) {
  std::vector<RatingRow> rows = {{"F1", "rotate", "vlm", "knob, left", "correct", 2},
                                 {"F2", "hook_pull", "vlm", "the \"big\" handle", "wrong", 3},
                                 {"F3", "", "rules", "element", "partial", 4}};
  const std::string csv = RatingsCsv(rows);
  EXPECT_THAT(csv, HasSubstr("F1,rotate,vlm,\"knob, left\",correct\n"));
  EXPECT_THAT(csv, HasSubstr("\"the \"\"big\"\" handle\""));
  auto same = [&](const std::vector<RatingRow>& back) {
    ASSERT_EQ(back.size(), rows.size());
    for (size_t i = 0; i < rows.size(); ++i) {
      EXPECT_EQ(back[i].element_id, rows[i].element_id);
      EXPECT_EQ(back[i].affordance, rows[i].affordance);
      EXPECT_EQ(back[i].namer, rows[i].namer);
      EXPECT_EQ(back[i].name, rows[i].name);
      EXPECT_EQ(back[i].rating, rows[i].rating);
      EXPECT_EQ(back[i].line, rows[i].line);
    }
  };
  same(ParseRatingsCsv(csv, "r.csv"));
  std::string crlf = "\xEF\xBB\xBF";
  for (char c : csv) crlf += c == '\n' ? std::string("\r\n") : std::string(1, c);
  same(ParseRatingsCsv(crlf + "\r\n", "r.csv"));
  // Raters' spellings: letters, capitals, spaces.
  const auto letters = ParseRatingsCsv(
      std::string(kRatingsHeader) + "\nF1,rotate,a,x, C \nF2,rotate,a,y,Wrong\n", "r.csv");
  EXPECT_EQ(letters[0].rating, "correct");
  EXPECT_EQ(letters[1].rating, "wrong");
  // An unfilled sheet reads back without ratings when they are not required.
  EXPECT_EQ(ParseRatingsCsv(std::string(kRatingsHeader) + "\nF1,rotate,a,x,\n", "r.csv", false)
                .front()
                .rating,
            "");
}

// The error for rating sheet `text`, read as "r.csv".
Error BadSheet(const std::string& text) {
  const Error e = testing::CatchError([&] { ParseRatingsCsv(text, "r.csv"); });
  EXPECT_EQ(e.kind(), ErrorKind::kBadInput);
  EXPECT_EQ(e.exit_code(), ExitCode::kBadInput);
  return e;
}

TEST(NamingSheet, BadSheetsNameTheFileTheLineAndTheValue) {
  const std::string h = std::string(kRatingsHeader) + "\n";
  Error e = BadSheet(h + "F1,rotate,a,x,correct\nF2,rotate,a,y,maybe\n");
  EXPECT_EQ(e.file(), "r.csv:3");
  EXPECT_EQ(e.value(), "maybe");
  e = BadSheet(h + "F1,rotate,a,x,correct\n\nF2,rotate,a,y,\n");
  EXPECT_EQ(e.file(), "r.csv:4");
  EXPECT_THAT(e.what(), HasSubstr("missing rating for element F2, namer a"));
  e = BadSheet(h + "F1,rotate,a,\"two\nlines\",correct\nF2,rotate,a,y,nope\n");
  EXPECT_EQ(e.file(), "r.csv:4");  // the quoted line break counts
  e = BadSheet(h + "F1,rotate,a,correct\n");
  EXPECT_EQ(e.file(), "r.csv:2");
  EXPECT_EQ(e.value(), "4 fields");
  e = BadSheet(h + "F1,rotate,a,x,correct\nF1,rotate,a,z,wrong\n");
  EXPECT_THAT(e.what(), HasSubstr("rated twice"));
  e = BadSheet("id,rating\nF1,correct\n");
  EXPECT_EQ(e.file(), "r.csv:1");
  EXPECT_EQ(e.value(), "id,rating");
  e = BadSheet(h + "F1,rotate,a,\"open,correct\n");
  EXPECT_THAT(e.what(), HasSubstr("not closed"));
}

TEST(NamingSheet, ScoresAreTheHandComputedPercentagesPerNamerAndGroup) {
  std::vector<RatingRow> rows;
  auto add = [&](const std::string& namer, const std::string& affordance, const char* rating) {
    rows.push_back({"F" + std::to_string(rows.size()), affordance, namer, "n", rating, 0});
  };
  // ctx: 3 handles (2 C, 1 P), 1 knob (W), 1 button (C) -> total 3 C, 1 P, 1 W of 5.
  add("ctx", "hook_pull", "correct");
  add("ctx", "hook_turn", "correct");
  add("ctx", "hook_pull", "partial");
  add("ctx", "rotate", "wrong");
  add("ctx", "tip_push", "correct");
  // clip: 2 others (foot_push, none), both wrong; 1 pinch_pull knob, partial.
  add("clip", "foot_push", "wrong");
  add("clip", "", "wrong");
  add("clip", "pinch_pull", "partial");
  const auto s = ScoreRatings(rows);
  ASSERT_EQ(s.size(), 2u);
  const NamerScore& ctx = s.at("ctx");
  EXPECT_EQ(ctx.total.n(), 5u);
  EXPECT_EQ(ctx.total.correct, 3u);
  EXPECT_DOUBLE_EQ(100.0 * ctx.total.correct / ctx.total.n(), 60.0);
  EXPECT_EQ(ctx.groups.at("handle").correct, 2u);
  EXPECT_EQ(ctx.groups.at("handle").partial, 1u);
  EXPECT_EQ(ctx.groups.at("knob").wrong, 1u);
  EXPECT_EQ(ctx.groups.at("button").correct, 1u);
  EXPECT_EQ(ctx.groups.count("other"), 0u);
  const NamerScore& clip = s.at("clip");
  EXPECT_EQ(clip.groups.at("other").wrong, 2u);
  EXPECT_EQ(clip.groups.at("knob").partial, 1u);
  EXPECT_EQ(clip.total.wrong, 2u);
  EXPECT_EQ(clip.total.partial, 1u);
  EXPECT_EQ(ElementGroup("key_press"), "button");
  EXPECT_EQ(ElementGroup("unplug"), "other");
}

TEST(NamingSheet, ContactSheetIsAGridOfCaptionedCropsWithTheBoxesDrawn) {
  const StillSequence seq(1);
  const NamingSheet s = SampleNamingSheet(seq, TwoNamers(7), 7, 1);
  const int tile = 320;
  const cv::Mat sheet = ContactSheet(seq, s, "vocab", tile);
  EXPECT_EQ(sheet.cols, 5 * tile);
  EXPECT_EQ(sheet.rows, 2 * (tile + 26));
  // The element box is green, the parent's blue (blended with the grey frame when scaled), in
  // the first tile.
  const cv::Mat first = sheet(cv::Rect(0, 0, tile, tile));
  cv::Mat green, blue;
  cv::inRange(first, cv::Scalar(0, 150, 0), cv::Scalar(60, 255, 60), green);
  cv::inRange(first, cv::Scalar(150, 40, 0), cv::Scalar(255, 120, 60), blue);
  EXPECT_GT(cv::countNonZero(green), 0);
  EXPECT_GT(cv::countNonZero(blue), 0);
  // Captions differ between namers; the crops do not.
  const cv::Mat rules = ContactSheet(seq, s, "rules", tile);
  EXPECT_EQ(cv::countNonZero(cv::Mat(first != rules(cv::Rect(0, 0, tile, tile))).reshape(1)), 0);
  EXPECT_GT(cv::countNonZero(cv::Mat(sheet != rules).reshape(1)), 0);
}

TEST(NamingSheet, WritesTheSheetsTheManifestAndTheRatingSheet) {
  testing::TempDir dir;
  const StillSequence seq(1);
  const NamingSheet s = SampleNamingSheet(seq, TwoNamers(3), 3, 1);
  const auto paths = WriteNamingSheet(seq, s, 1, dir.path());
  ASSERT_EQ(paths.size(), 5u);
  for (const auto& p : paths) EXPECT_TRUE(fs::exists(p)) << p;
  EXPECT_EQ(paths[0], dir / "sheet_rules.png");
  const auto back = ParseRatingsCsv(testing::ReadText(dir / "ratings.csv"), "ratings.csv", false);
  EXPECT_EQ(back.size(), 6u);
  const auto manifest = nlohmann::json::parse(testing::ReadText(dir / "sheet.json"));
  EXPECT_EQ(manifest["format"], "fungraph-naming-sheet");
  ASSERT_EQ(manifest["elements"].size(), 3u);
  EXPECT_EQ(manifest["elements"][0]["names"]["vocab"], "vocab F1");
  EXPECT_EQ(manifest["elements"][0]["frame_id"], "0");
}

}  // namespace
}  // namespace fungraph::bench
