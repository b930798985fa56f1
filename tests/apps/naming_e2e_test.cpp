// Table V end to end on a synthetic kitchen: two builds that differ only in --namer (the rules,
// and the closed-vocabulary namer reading the oracle's recorded detections with their features),
// the rating material from fungraph-bench naming-sheet, a filled sheet scored by naming-score,
// and the documented exit codes of both tools.

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "fungraph/detect/oracle.h"
#include "fungraph/graph/vocab_namer.h"
#include "fungraph/io/graph_json.h"
#include "support/test_support.h"

namespace fungraph {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// Runs `command` with its stderr in `err` (when given); returns the exit code.
int RunTool(const std::string& command, const fs::path& err = {}) {
  const std::string redirect = err.empty() ? " 2>/dev/null" : " 2>'" + err.string() + "'";
  const int status = std::system((command + " --log-level warn" + redirect).c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// A name per affordance, embedded as the oracle embeds its element labels (the affordance
// names), so the vocabulary lives in the detections' feature space.
const std::map<std::string, std::string>& VocabularyNames() {
  static const std::map<std::string, std::string> names = {
      {"rotate", "round knob"},     {"key_press", "push button"}, {"tip_push", "toggle switch"},
      {"hook_pull", "pull handle"}, {"pinch_pull", "small knob"}, {"hook_turn", "lever handle"},
      {"foot_push", "foot pedal"},  {"plug_in", "wall socket"},   {"unplug", "power plug"}};
  return names;
}

io::NamerVocabulary OracleVocabulary(int dim) {
  io::NamerVocabulary v;
  for (const auto& [affordance, name] : VocabularyNames()) {
    v.names.push_back(name);
    v.embeddings.push_back(detect::LabelEmbedding(affordance, dim));
  }
  return v;
}

std::map<std::string, const GraphNode*> Elements(const SceneGraph& g) {
  std::map<std::string, const GraphNode*> m;
  for (const auto& n : g.nodes())
    if (n.kind == NodeKind::kElement) m[n.id] = &n;
  return m;
}

class NamingPath : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new testing::TempDir;
    ASSERT_EQ(RunTool(Bin() + "fungraph-synth --out " + Path("scenes") +
                      " --preset kitchen --seed 3 --frames 30 --videos 1 --size 320x240"),
              0);
    ASSERT_EQ(RunTool(Build() + " --detector oracle --out " + Path("rules") +
                      " --save-detections " + Path("det.jsonl")),
              0);
    io::WriteNamerVocabulary(*dir_ / "vocab.json", OracleVocabulary(64));
    ASSERT_EQ(RunTool(FileBuild() + " --out " + Path("vocab") +
                      " --namer vocab --namer-vocabulary " + Path("vocab.json")),
              0);
  }
  static void TearDownTestSuite() { delete dir_; }

  static std::string Bin() { return (testing::BinaryDir() / "bin").string() + "/"; }
  static std::string Path(const std::string& name) { return (*dir_ / name).string(); }
  static std::string Build() { return Bin() + "fungraph-build --scene " + Path("scenes/900001"); }
  static std::string FileBuild() {
    return Build() + " --detector file --detections " + Path("det.jsonl");
  }
  static std::string Sheet(const std::string& out) {
    return Bin() + "fungraph-bench naming-sheet --scene " + Path("scenes/900001") +
           " --graph rules=" + Path("rules/900001/graph.json") +
           " --graph vocab=" + Path("vocab/900001/graph.json") + " --n 10 --seed 3 --out " +
           Path(out);
  }

  static testing::TempDir* dir_;

  void VocabularyNamerNamesElementsFromTheirFeatures();
  void VocabularyFlagsAndFilesAreCheckedWithTheDocumentedCodes();
  void SheetThenScore();
  void SheetRefusesGraphsThatAreNotBuildsOfOneScene();
};
testing::TempDir* NamingPath::dir_ = nullptr;

void NamingPath::VocabularyNamerNamesElementsFromTheirFeatures() {
  const SceneGraph rules = io::ReadSceneGraph(*dir_ / "rules/900001/graph.json");
  const SceneGraph vocab = io::ReadSceneGraph(*dir_ / "vocab/900001/graph.json");
  const auto r = Elements(rules), v = Elements(vocab);
  ASSERT_GT(v.size(), 10u);
  ASSERT_EQ(r.size(), v.size());
  size_t as_affordance = 0;
  for (const auto& [id, e] : v) {
    ASSERT_TRUE(r.count(id)) << id;
    EXPECT_EQ(e->bbox_m.min(), r.at(id)->bbox_m.min()) << id;  // same geometry: only names differ
    EXPECT_NE(e->label, r.at(id)->label) << id;
    ASSERT_EQ(e->feature.size(), 64u);
    // The oracle's feature is the true label's embedding; the node's affordance is the majority
    // label, which confusion noise may change.
    if (e->affordance &&
        e->label == VocabularyNames().at(std::string(AffordanceName(*e->affordance))))
      ++as_affordance;
  }
  EXPECT_GE(as_affordance * 10, v.size() * 9);
  const json used = json::parse(testing::ReadText(*dir_ / "vocab/900001/config_used.json"));
  EXPECT_EQ(used["inputs"]["namer"], "vocab");
  EXPECT_EQ(used["inputs"]["namer_vocabulary"]["path"], Path("vocab.json"));
  EXPECT_EQ(used["inputs"]["namer_vocabulary"]["fingerprint"].get<std::string>().size(), 16u);
}

void NamingPath::VocabularyFlagsAndFilesAreCheckedWithTheDocumentedCodes() {
  const fs::path err = *dir_ / "err.txt";
  EXPECT_EQ(RunTool(FileBuild() + " --out " + Path("x1") + " --namer vocab", err), 2);
  EXPECT_NE(testing::ReadText(err).find("--namer-vocabulary"), std::string::npos);
  EXPECT_EQ(
      RunTool(FileBuild() + " --out " + Path("x2") + " --namer-vocabulary " + Path("vocab.json"),
              err),
      2);
  io::WriteNamerVocabulary(*dir_ / "vocab3.json", OracleVocabulary(3));
  EXPECT_EQ(RunTool(FileBuild() + " --out " + Path("x3") + " --namer vocab --namer-vocabulary " +
                        Path("vocab3.json"),
                    err),
            3);
  const std::string text = testing::ReadText(err);
  EXPECT_NE(text.find(Path("vocab3.json")), std::string::npos) << text;
  EXPECT_NE(text.find("features of length 64"), std::string::npos) << text;
  EXPECT_FALSE(fs::exists(*dir_ / "x3/900001/graph.json"));
  testing::WriteText(*dir_ / "bad.json", R"({"format": "fungraph-namer-vocabulary", "version": 1,
      "names": ["a"], "embeddings": [[1, "x"]]})");
  EXPECT_EQ(RunTool(FileBuild() + " --out " + Path("x4") + " --namer vocab --namer-vocabulary " +
                        Path("bad.json"),
                    err),
            3);
  EXPECT_NE(testing::ReadText(err).find("embeddings[0]"), std::string::npos);
  EXPECT_EQ(RunTool(FileBuild() + " --out " + Path("x5") + " --namer vocab --namer-vocabulary " +
                        Path("absent.json"),
                    err),
            4);
}

void NamingPath::SheetThenScore() {
  ASSERT_EQ(RunTool(Sheet("sheet")), 0);
  for (const char* f :
       {"sheet_rules.png", "sheet_vocab.png", "sheet.png", "sheet.json", "ratings.csv"})
    EXPECT_TRUE(fs::exists(*dir_ / "sheet" / f)) << f;
  const std::string csv = testing::ReadText(*dir_ / "sheet/ratings.csv");
  // A filled sheet is never replaced by accident; --overwrite gives the same bytes.
  EXPECT_EQ(RunTool(Sheet("sheet")), 5);
  ASSERT_EQ(RunTool(Sheet("sheet") + " --overwrite"), 0);
  EXPECT_EQ(testing::ReadText(*dir_ / "sheet/ratings.csv"), csv);
  EXPECT_EQ(RunTool(Bin() + "fungraph-bench naming-score --ratings " + Path("sheet/ratings.csv")),
            3);  // not filled in yet

  // Fill it: the rules' names correct, the vocabulary's wrong on the first four rows it has and
  // partial on the rest.
  std::istringstream in(csv);
  std::string line, filled;
  std::getline(in, line);
  filled = line + "\n";
  size_t rows = 0, vocab_rows = 0;
  while (std::getline(in, line)) {
    ++rows;
    const bool is_vocab = line.find(",vocab,") != std::string::npos;
    filled += line + (!is_vocab ? "correct" : vocab_rows++ < 4 ? "wrong" : "partial") + "\n";
  }
  ASSERT_EQ(rows, 20u);
  ASSERT_EQ(vocab_rows, 10u);
  testing::WriteText(*dir_ / "filled.csv", filled);
  ASSERT_EQ(RunTool(Bin() + "fungraph-bench naming-score --ratings " + Path("filled.csv") +
                    " --out " + Path("score.json") + " > " + Path("table.md")),
            0);
  const json score = json::parse(testing::ReadText(*dir_ / "score.json"));
  EXPECT_EQ(score["format"], "fungraph-naming-score");
  EXPECT_EQ(score["counts"]["rules"]["total"],
            (json{{"n", 10}, {"correct", 10}, {"partial", 0}, {"wrong", 0}}));
  EXPECT_EQ(score["counts"]["vocab"]["total"],
            (json{{"n", 10}, {"correct", 0}, {"partial", 6}, {"wrong", 4}}));
  const std::string md = testing::ReadText(*dir_ / "table.md");
  EXPECT_NE(md.find("| total | 10 | 0.0 | 60.0 | 40.0 | vocab |"), std::string::npos) << md;
  EXPECT_NE(md.find("| total | 10 | 100.0 | 0.0 | 0.0 | rules |"), std::string::npos) << md;

  // A bad rating names the file, the line and the value.
  std::string bad = filled;
  bad.replace(bad.find("correct"), 7, "maybe");
  testing::WriteText(*dir_ / "bad.csv", bad);
  const fs::path err = *dir_ / "err-score.txt";
  EXPECT_EQ(RunTool(Bin() + "fungraph-bench naming-score --ratings " + Path("bad.csv"), err), 3);
  EXPECT_NE(testing::ReadText(err).find(Path("bad.csv") + ":"), std::string::npos);
  EXPECT_NE(testing::ReadText(err).find("'maybe'"), std::string::npos);
  // The rating tools read no options: --set is refused, not ignored.
  EXPECT_EQ(RunTool(Bin() + "fungraph-bench naming-score --ratings " + Path("filled.csv") +
                    " --set query.min_confidence=0.1"),
            2);
}

void NamingPath::SheetRefusesGraphsThatAreNotBuildsOfOneScene() {
  SceneGraph fewer = io::ReadSceneGraph(*dir_ / "vocab/900001/graph.json");
  fewer.RemoveNode(Elements(fewer).begin()->first);
  io::WriteSceneGraph(*dir_ / "fewer", fewer);
  const fs::path err = *dir_ / "err-sheet.txt";
  EXPECT_EQ(RunTool(Bin() + "fungraph-bench naming-sheet --scene " + Path("scenes/900001") +
                        " --graph rules=" + Path("rules/900001/graph.json") +
                        " --graph fewer=" + Path("fewer/graph.json") + " --out " + Path("s2"),
                    err),
            3);
  EXPECT_NE(testing::ReadText(err).find(Path("fewer/graph.json")), std::string::npos);
  EXPECT_FALSE(fs::exists(*dir_ / "s2/ratings.csv"));
  EXPECT_EQ(RunTool(Bin() + "fungraph-bench naming-sheet --scene " + Path("scenes/900001") +
                        " --graph a/b=" + Path("rules/900001/graph.json") + " --out " + Path("s3"),
                    err),
            3);
  EXPECT_EQ(RunTool(Bin() + "fungraph-bench naming-sheet --scene " + Path("scenes/900001") +
                        " --graph " + Path("rules/900001/graph.json") + " --out " + Path("s4"),
                    err),
            2);
}

// One test: ctest runs every test in its own process, and each would synthesise and build the
// scene again.
TEST_F(NamingPath, VocabBuildsSheetAndScore) {
  {
    SCOPED_TRACE("vocabulary namer");
    VocabularyNamerNamesElementsFromTheirFeatures();
  }
  {
    SCOPED_TRACE("vocabulary flags and files");
    VocabularyFlagsAndFilesAreCheckedWithTheDocumentedCodes();
  }
  {
    SCOPED_TRACE("sheet then score");
    SheetThenScore();
  }
  {
    SCOPED_TRACE("graphs of other scenes");
    SheetRefusesGraphsThatAreNotBuildsOfOneScene();
  }
}

}  // namespace
}  // namespace fungraph
