// fungraph-bench's pieces: suite checks (every problem with its JSON path), grids, the golden
// comparison, the stage cache and the table writers. The whole runs are in
// tests/apps/bench_e2e_test.cpp.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>

#include "fungraph/bench/golden.h"
#include "fungraph/bench/runner.h"
#include "fungraph/bench/stage_cache.h"
#include "fungraph/bench/suite.h"
#include "fungraph/bench/sweep.h"
#include "fungraph/bench/tables.h"
#include "fungraph/core/error.h"
#include "support/test_support.h"

namespace fungraph::bench {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using ::testing::HasSubstr;

json GoodSuite() {
  return json::parse(R"({
    "format": "fungraph-suite", "version": 1, "name": "t",
    "scenes": [{"id": "900001", "synthetic": {"preset": "tiny", "seed": 1}}],
    "variants": [{"name": "a"}, {"name": "b", "set": {"query.min_confidence": 0.1}}],
    "tables": {"II": {"variant": "a"}, "IV": {"baseline": "b", "method": "a"}}
  })");
}

std::string SuiteError(const json& j) {
  try {
    ParseSuite(j, "suite.json");
  } catch (const Error& e) {
    EXPECT_EQ(e.exit_code(), ExitCode::kBadConfig);
    return e.what();
  }
  ADD_FAILURE() << "suite accepted";
  return {};
}

TEST(Suite, ParsesAGoodSuite) {
  const Suite s = ParseSuite(GoodSuite(), "suite.json");
  ASSERT_EQ(s.scenes.size(), 1u);
  EXPECT_EQ(s.scenes[0].id, "900001");
  EXPECT_EQ(s.scenes[0].synthetic->at("visit_id"), "900001");
  EXPECT_EQ(s.scenes[0].detector.kind, "oracle");
  ASSERT_EQ(s.variants.size(), 2u);
  EXPECT_EQ(s.tables.table4_methods, std::vector<std::string>{"a"});
}

TEST(Suite, VariantDetectorsPairedObjectsAndTableLists) {
  json j = GoodSuite();
  j["variants"][0]["detector"] = {{"kind", "dnn"},
                                  {"model", "m.onnx"},
                                  {"classes", "m.names"},
                                  {"objects", "oracle"},
                                  {"set", {{"dnn.sahi", true}}}};
  j["tables"] = {{"II", {{"variants", {"a", "b"}}}},
                 {"IV", {{"baseline", "b"}, {"methods", {"a", "b"}}}}};
  SuiteLoadOptions no_files;
  no_files.check_inputs_exist = false;
  const Suite s = ParseSuite(j, "dir/suite.json", no_files);
  const DetectorSpec& a = DetectorOf(s.scenes[0], s.variants[0]);
  EXPECT_EQ(a.kind, "dnn");
  EXPECT_EQ(a.model, fs::path("dir/m.onnx"));
  EXPECT_EQ(a.objects, "oracle");
  EXPECT_EQ(DetectorOf(s.scenes[0], s.variants[1]).kind, "oracle");  // the scene's
  EXPECT_EQ(s.tables.table2_variants, (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(s.tables.table4_methods, (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(SourceLabel(s, &s.variants[0]), "fungraph, t, elements dnn:m.onnx, objects oracle");

  j["variants"][0]["detector"]["objects"] = "dnn";
  j["variants"][1]["detector"] = {{"kind", "oracle"}, {"objects", "oracle"}};
  j["tables"]["II"]["variant"] = "a";  // both forms
  j["tables"]["IV"]["methods"] = {"a", "nope"};
  std::string e;
  try {
    ParseSuite(j, "suite.json", no_files);
  } catch (const Error& err) {
    e = err.what();
  }
  EXPECT_THAT(e, HasSubstr("/variants/0/detector/objects: must be oracle or file (got \"dnn\")"));
  EXPECT_THAT(e,
              HasSubstr("/variants/1/detector/objects: the oracle cannot be paired with itself"));
  EXPECT_THAT(e, HasSubstr("/tables/II: give exactly one of \"variant\" and \"variants\""));
  EXPECT_THAT(e, HasSubstr("/tables/IV/methods/1: no variant named \"nope\""));
}

TEST(Suite, ListsEveryProblemWithItsJsonPath) {
  json j = GoodSuite();
  j["colour"] = "red";                                                             // unknown key
  j["scenes"].push_back({{"id", "900001"}, {"synthetic", {{"preset", "tiny"}}}});  // duplicate
  j["scenes"].push_back({{"id", "423070"}, {"scenefun3d", {{"root", "/no/such/root"}}}});
  j["variants"].push_back({{"name", "a"}});                     // same name twice
  j["variants"][1]["set"]["detection_filter.no_such_key"] = 1;  // key no tool declares
  j["variants"][1]["set"]["nogroup.key"] = 1;                   // group no tool declares
  j["variants"].push_back({{"name", "c"}, {"queries", false}});
  j["tables"]["IV"]["baseline"] = "c";  // needs the query stage
  j["tables"]["II"]["variant"] = "missing";
  const std::string e = SuiteError(j);
  EXPECT_THAT(e, HasSubstr("/colour: unknown key"));
  EXPECT_THAT(e, HasSubstr("/scenes/1/id: duplicate scene id 900001"));
  EXPECT_THAT(e, HasSubstr("/scenes/2: visit folder does not exist: /no/such/root/423070"));
  EXPECT_THAT(e, HasSubstr("/variants/2/name: two variants are named a"));
  EXPECT_THAT(e, HasSubstr("/variants/1: "));
  EXPECT_THAT(e, HasSubstr("no_such_key"));
  EXPECT_THAT(e, HasSubstr("option group \"nogroup\" is declared by no fungraph tool"));
  EXPECT_THAT(e, HasSubstr("/tables/IV/baseline: needs the query stage"));
  EXPECT_THAT(e, HasSubstr("/tables/II/variant: no variant named \"missing\""));
}

TEST(Suite, RejectsBadSyntheticOptionsAndNames) {
  json j = GoodSuite();
  j["scenes"][0]["synthetic"]["preset"] = "castle";
  j["scenes"][0]["detector"] = {{"kind", "magic"}};
  j["variants"][0]["name"] = "../escape";
  const std::string e = SuiteError(j);
  EXPECT_THAT(e, HasSubstr("/scenes/0/synthetic"));
  EXPECT_THAT(e, HasSubstr("castle"));
  EXPECT_THAT(e, HasSubstr("/scenes/0/detector/kind: must be oracle, file or dnn"));
  EXPECT_THAT(e, HasSubstr("/variants/0/name: must be a non-empty name"));
}

TEST(Suite, Table3GeneratesOneVariantPerValue) {
  json j = GoodSuite();
  j["tables"]["III"] = {{"variant", "a"}, {"key", "query.min_confidence"}, {"values", {0.2, 0.3}}};
  const Suite s = ParseSuite(j, "suite.json");
  const VariantSpec* v = FindVariant(s, "a+query.min_confidence=0.3");
  ASSERT_NE(v, nullptr);
  EXPECT_EQ(v->set.at("query.min_confidence"), 0.3);
}

TEST(Suite, TheShippedSuitesLoad) {
  SuiteLoadOptions o;
  o.check_inputs_exist = false;  // the paper suite needs the real data
  for (const char* name : {"regression", "validation", "paper-scenefun3d"}) {
    SCOPED_TRACE(name);
    setenv("SCENEFUN3D_ROOT", "/data/scenefun3d", 1);
    const Suite s =
        LoadSuite(testing::SourceDir() / "configs/suites" / (std::string(name) + ".json"), o);
    EXPECT_FALSE(s.scenes.empty());
  }
  const Suite v = LoadSuite(testing::SourceDir() / "configs/suites/validation.json", o);
  EXPECT_EQ(v.scenes.size(), 10u);
  EXPECT_EQ(v.classes, "paper7");
}

TEST(Suite, WarnsAboutEvaluatedVisitsInATrainingSplit) {
  testing::TempDir dir;
  testing::WriteText(dir / "train.txt", "423306\n423738\n999999\n");
  testing::WriteText(dir / "train.csv", "visit_id,video_id\n435715,1\n");
  Suite s;
  for (const char* id : {"423070", "423306", "423738", "435715"}) {
    SceneSpec scene;
    scene.id = id;
    s.scenes.push_back(scene);
  }
  s.training_splits = {dir / "train.txt", dir / "train.csv", dir / "absent.txt"};
  EXPECT_THAT(VisitsInTrainingSplits(s), ::testing::ElementsAre("423306", "423738", "435715"));
}

TEST(Grid, ListsAndRanges) {
  const GridAxis a = ParseGridAxis("detection_filter.min_element_confidence=0.2:0.6:0.1");
  EXPECT_EQ(a.key, "detection_filter.min_element_confidence");
  ASSERT_EQ(a.values.size(), 5u);
  EXPECT_EQ(a.values[1].get<double>(), 0.3);  // exactly 0.3, not 0.30000000000000004
  EXPECT_EQ(a.values[4].get<double>(), 0.6);
  const GridAxis b = ParseGridAxis("query.grounder=rules,llm");
  EXPECT_EQ(b.values[1], "llm");
  const GridAxis c = ParseGridAxis("node_filter.min_detections=1:3:1");
  EXPECT_EQ(c.values[2], 3);
  for (const char* bad :
       {"nokey", "x=1", "a.b=", "a.b=1:2", "a.b=2:1:0.5", "a.b=0:1:0", "a.b=1,,2"})
    EXPECT_THROW(ParseGridAxis(bad), Error) << bad;
}

TEST(Grid, CrossProductNamesEachPoint) {
  VariantSpec base;
  base.name = "v";
  const auto points =
      SweepPoints(base, {ParseGridAxis("a.x=1,2"), ParseGridAxis("b.y=0.5,0.7,0.9")});
  ASSERT_EQ(points.size(), 6u);
  EXPECT_EQ(points[0].variant, "v+a.x=1+b.y=0.5");
  EXPECT_EQ(points[5].variant, "v+a.x=2+b.y=0.9");
}

TEST(Golden, EqualityUnlessAToleranceNamesTheMetric) {
  const json golden = {{"format", kGoldenFormat},
                       {"metrics", {{"v/task1/ap", 0.5}, {"v/task1/ap25", 0.8}, {"v/gone", 1}}},
                       {"tolerances", {{"v/task1/ap2*", 0.01}}}};
  const json now = {{"v/task1/ap", 0.5}, {"v/task1/ap25", 0.805}, {"v/new", 2}};
  const CheckResult r = CompareWithGolden(golden, now, "g.json");
  ASSERT_EQ(r.changes.size(), 2u);  // ap25 within tolerance; "gone" missing and "new" new
  EXPECT_EQ(r.changes[0].metric, "v/gone");
  EXPECT_EQ(r.changes[0].what, "missing");
  EXPECT_EQ(r.changes[1].what, "new");
  const CheckResult strict =
      CompareWithGolden({{"format", kGoldenFormat}, {"metrics", {{"v/task1/ap", 0.5}}}},
                        {{"v/task1/ap", 0.5000001}}, "g.json");
  ASSERT_EQ(strict.changes.size(), 1u);
  EXPECT_THAT(ChangesText(strict.changes), HasSubstr("+1e-07"));
  EXPECT_THROW(CompareWithGolden(json::object(), now, "g.json"), Error);
}

TEST(StageCache, MakesOnceThenHitsAndNeverKeepsHalfMadeStages) {
  testing::TempDir dir;
  StageCache cache(dir.path());
  int made = 0;
  const auto make = [&](const fs::path& tmp) {
    ++made;
    testing::WriteText(tmp / "x.txt", "x");
  };
  const fs::path a = cache.GetOrMake("s", "k1", {{"in", 1}}, make);
  const fs::path b = cache.GetOrMake("s", "k1", {{"in", 1}}, make);
  EXPECT_EQ(a, b);
  EXPECT_EQ(made, 1);
  EXPECT_EQ(testing::ReadText(a / "x.txt"), "x");
  EXPECT_THROW(
      cache.GetOrMake("s", "k2", {}, [](const fs::path&) { throw std::runtime_error("boom"); }),
      std::runtime_error);
  EXPECT_FALSE(cache.Has("s", "k2"));
  size_t entries = 0;
  for (const auto& e : fs::directory_iterator(dir / "s")) entries += e.is_directory();
  EXPECT_EQ(entries, 1u);  // k1 only: no temporary left behind
  // A folder left by a killed process (pid that does not run) is swept.
  fs::create_directories(dir / "s" / "k3.tmp-999999999-0");
  EXPECT_EQ(cache.RemoveStaleTemporaries(), 1u);
  EXPECT_EQ(cache.counts().at("s").hits, 1u);
  EXPECT_EQ(cache.counts().at("s").misses, 1u);
}

TEST(StageCache, KeysAreStableHashesOfTheInputs) {
  EXPECT_EQ(HashJson({{"a", 1}, {"b", 2}}), HashJson({{"b", 2}, {"a", 1}}));
  EXPECT_NE(HashJson({{"a", 1}}), HashJson({{"a", 2}}));
  EXPECT_EQ(HashText("").size(), 32u);
  EXPECT_EQ(HashText("fungraph"), HashText("fungraph"));
}

TEST(Shard, SplitsScenesByIndex) {
  EXPECT_THAT(ShardScenes(5, 1, 2), ::testing::ElementsAre(1u, 3u));
  size_t k = 0, n = 0;
  ParseShard("2/3", k, n);
  EXPECT_EQ(k, 2u);
  EXPECT_EQ(n, 3u);
  for (const char* bad : {"3/3", "1", "a/2", "1/0", "-1/2", "1/2x"})
    EXPECT_THROW(ParseShard(bad, k, n), Error) << bad;
}

TEST(Tables, WritersLayOutRowsBySource) {
  Table t;
  t.id = "II";
  t.name = "t2";
  t.caption = "Per affordance.";
  t.columns = {{"affordance", "Affordance", "\\textbf{Affordance}", TableColumn::Kind::kText},
               {"ap25", "AP25", "AP$_{25}$", TableColumn::Kind::kPercent}};
  t.rows = {{"fungraph, s, oracle", {"Foot Push", 0.25}},
            {"fungraph, s, oracle", {"Average", nullptr}},
            {"paper", {"Foot Push", 0.2}}};
  EXPECT_EQ(TableMarkdown(t),
            "**Table II.** Per affordance.\n\n| Affordance | AP25 | Source |\n|---|---|---|\n"
            "| Foot Push | 25.0 | fungraph, s, oracle |\n| Average | - | fungraph, s, oracle |\n"
            "| Foot Push | 20.0 | paper |\n");
  EXPECT_EQ(TableCsv(t),
            "affordance,ap25,source\nFoot Push,0.25,\"fungraph, s, oracle\"\n"
            "Average,,\"fungraph, s, oracle\"\nFoot Push,0.2,paper\n");
  const std::string tex = TableLatex(t);
  EXPECT_THAT(tex, HasSubstr("\\begin{tabular}{l|c}"));
  EXPECT_THAT(tex, HasSubstr("\\multicolumn{2}{l}{\\emph{paper}} \\\\\n    Foot Push & 20.0 \\\\"));
  EXPECT_THAT(tex, HasSubstr("\\toprule"));
  EXPECT_EQ(TableJson(t)["rows"][1]["cells"]["ap25"], nullptr);
}

// Table I evaluates each COCO results file as fungraph-eval coco (pycocotools) does: on two
// images with one GT box each, a perfect detection of both gives 1.0; one of the two gives 51/101
// (recall tops at 0.5: precision 1 at the 51 of COCO's 101 recall points up to 0.5, 0 after).
TEST(Tables, Table1EvaluatesTheCocoResultsFiles) {
  testing::TempDir dir;
  testing::WriteText(dir / "gt.json", R"({
    "images": [{"id": 1, "file_name": "a.jpg", "width": 100, "height": 100},
               {"id": 2, "file_name": "b.jpg", "width": 100, "height": 100}],
    "annotations": [
      {"id": 1, "image_id": 1, "category_id": 1, "bbox": [10, 10, 30, 30], "area": 900, "iscrowd": 0},
      {"id": 2, "image_id": 2, "category_id": 1, "bbox": [50, 50, 20, 20], "area": 400, "iscrowd": 0}],
    "categories": [{"id": 1, "name": "rotate", "supercategory": "element"}]})");
  testing::WriteText(dir / "both.json", R"([
    {"image_id": 1, "category_id": 1, "bbox": [10, 10, 30, 30], "score": 0.9},
    {"image_id": 2, "category_id": 1, "bbox": [50, 50, 20, 20], "score": 0.8}])");
  testing::WriteText(dir / "one.json", R"([
    {"image_id": 1, "category_id": 1, "bbox": [10, 10, 30, 30], "score": 0.9}])");
  Suite s;
  s.scene_set = "t";
  s.tables.table1 = {{"RT-DETR", "ST", dir / "gt.json", dir / "both.json"},
                     {"YOLOv11", "T", dir / "gt.json", dir / "one.json"}};
  s.paper_reference = true;
  const auto tables = SuiteTables(s, {});
  ASSERT_EQ(tables.size(), 1u);
  const Table& t = tables[0];
  EXPECT_EQ(t.id, "I");
  ASSERT_EQ(t.rows.size(), 2u + 6u);  // ours, then the paper's six rows
  EXPECT_DOUBLE_EQ(t.rows[0].cells[2].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(t.rows[0].cells[3].get<double>(), 1.0);
  EXPECT_NEAR(t.rows[1].cells[2].get<double>(), 51.0 / 101, 1e-12);
  EXPECT_EQ(t.rows[1].cells[1], "T");
  EXPECT_EQ(t.rows.back().source, "paper");
  EXPECT_EQ(t.rows.back().cells[0], "RT-DETR");
  EXPECT_DOUBLE_EQ(t.rows.back().cells[2].get<double>(), 0.210);
}

}  // namespace
}  // namespace fungraph::bench
