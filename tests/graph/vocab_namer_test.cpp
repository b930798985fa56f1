// The closed-vocabulary namer (the paper's CLIP row of Table V) on synthetic features: the
// closest name by cosine, the fallbacks to the rules, the vocabulary file's checks, and the file
// scripts/detect_gpu.py writes read back by the C++ reader (io/namer_vocabulary.h).

#include "fungraph/graph/vocab_namer.h"

#include <gtest/gtest.h>

#include <cstdlib>

#include "fungraph/core/error.h"
#include "support/test_support.h"

namespace fungraph::graph {
namespace {

using io::NamerVocabulary;
using io::NamerVocabularyFromJson;
using io::NamerVocabularyToJson;
using io::ReadNamerVocabulary;
using io::WriteNamerVocabulary;
using nlohmann::json;

NamerVocabulary ThreeNames() {
  NamerVocabulary v;
  v.source = "vocab.json";
  v.names = {"cabinet handle", "stove knob", "light switch"};
  v.embeddings = {{1, 0, 0}, {0, 2, 0}, {0, 0, 0.5}};  // lengths differ: the namer normalises
  return v;
}

GraphNode Element(const std::string& id, Affordance a, std::vector<float> feature,
                  const std::string& parent = "") {
  GraphNode e;
  e.id = id;
  e.kind = NodeKind::kElement;
  e.label = std::string(AffordanceName(a));
  e.affordance = a;
  e.parent_id = parent;
  e.feature = std::move(feature);
  return e;
}

SceneGraph Kitchen() {
  SceneGraph g;
  GraphNode stove;
  stove.id = "O1";
  stove.label = "stove";
  g.AddNode(stove);
  // A knob whose feature is nearest the "stove knob" embedding, though not equal to it.
  g.AddNode(Element("F1", Affordance::kRotate, {0.3f, 0.9f, 0.1f}, "O1"));
  // A feature nearest "light switch" on a handle: the vocabulary wins over the rules.
  g.AddNode(Element("F2", Affordance::kHookPull, {0.1f, 0.0f, 0.2f}, "O1"));
  g.AddNode(Element("F3", Affordance::kRotate, {}, "O1"));  // no feature: rules
  return g;
}

TEST(VocabularyNamer, NamesEachElementByTheClosestEmbedding) {
  const VocabularyElementNamer namer(ThreeNames());
  EXPECT_EQ(namer.name(), "vocab");
  const auto names = namer.Name(Kitchen());
  EXPECT_EQ(names.at("F1"), "stove knob");
  EXPECT_EQ(names.at("F2"), "light switch");
  EXPECT_EQ(names.at("F3"), RuleElementName("stove", Affordance::kRotate));
}

TEST(VocabularyNamer, CosineNotDotProduct) {
  // The raw dot product would pick "stove knob" (embedding length 2 before normalising, and the
  // feature's second component is large); the cosine picks the direction.
  const VocabularyElementNamer namer(ThreeNames());
  EXPECT_EQ(namer.ClosestName({0.9f, 0.8f, 0.0f}), 0u);
}

TEST(VocabularyNamer, FirstOfEqualsWinsAndDegenerateFeaturesHaveNoName) {
  const VocabularyElementNamer namer(ThreeNames());
  EXPECT_EQ(namer.ClosestName({1.0f, 1.0f, 0.0f}), 0u);
  EXPECT_EQ(namer.ClosestName({0.0f, 0.0f, 0.0f}), std::nullopt);
  EXPECT_EQ(namer.ClosestName({1.0f, 0.0f}), std::nullopt);
}

TEST(VocabularyNamer, ElementsOfAnotherLengthKeepTheirRuleNames) {
  SceneGraph g = Kitchen();
  g.get("F2").feature = {1.0f, 0.0f};  // another length, while F1 matches
  const auto names = VocabularyElementNamer(ThreeNames()).Name(g);
  EXPECT_EQ(names.at("F1"), "stove knob");
  EXPECT_EQ(names.at("F2"), RuleElementName("stove", Affordance::kHookPull));
}

TEST(VocabularyNamer, NoFeatureOfTheVocabularysLengthIsAnError) {
  SceneGraph g = Kitchen();
  g.get("F1").feature = {1.0f, 0.0f};
  g.get("F2").feature = std::vector<float>(512, 0.1f);
  const Error e = testing::CatchError([&] { VocabularyElementNamer(ThreeNames()).Name(g); });
  EXPECT_EQ(e.kind(), ErrorKind::kBadInput);
  const std::string what = e.what();
  EXPECT_NE(what.find("vocab.json"), std::string::npos) << what;
  EXPECT_NE(what.find("features of length 2, 512"), std::string::npos) << what;
  EXPECT_NE(what.find("embeddings of length 3"), std::string::npos) << what;
}

TEST(VocabularyNamer, GraphsWithoutFeaturesKeepTheRules) {
  SceneGraph g = Kitchen();
  for (auto& n : g.mutable_nodes()) n.feature.clear();
  EXPECT_EQ(VocabularyElementNamer(ThreeNames()).Name(g), RuleElementNamer().Name(g));
}

TEST(VocabularyFile, RoundTripsAndNormalises) {
  testing::TempDir dir;
  WriteNamerVocabulary(dir / "v.json", ThreeNames());
  const NamerVocabulary v = ReadNamerVocabulary(dir / "v.json");
  EXPECT_EQ(v.source, (dir / "v.json").string());
  EXPECT_EQ(v.names, ThreeNames().names);
  ASSERT_EQ(v.dim(), 3u);
  EXPECT_EQ(v.embeddings[1], (std::vector<float>{0, 1, 0}));
  EXPECT_EQ(v.embeddings[2], (std::vector<float>{0, 0, 1}));
}

// The error for a vocabulary document, read as from "v.json".
std::string BadVocabulary(const json& j) {
  const Error e = testing::CatchError([&] { NamerVocabularyFromJson(j, "v.json"); });
  EXPECT_EQ(e.kind(), ErrorKind::kBadInput);
  EXPECT_EQ(e.file().rfind("v.json", 0), 0u) << e.what();
  return e.what();
}

TEST(VocabularyFile, MalformedFilesAreClearErrors) {
  const json good = NamerVocabularyToJson(ThreeNames());
  auto with = [&](const std::string& key, const json& value) {
    json j = good;
    j[key] = value;
    return j;
  };
  EXPECT_NE(BadVocabulary(with("format", "fungraph-graph")).find("fungraph-namer-vocabulary"),
            std::string::npos);
  EXPECT_NE(BadVocabulary(with("version", 2)).find("2"), std::string::npos);
  json no_names = good;
  no_names.erase("names");
  EXPECT_NE(BadVocabulary(no_names).find("names"), std::string::npos);
  EXPECT_NE(BadVocabulary(with("names", json::array())).find("no names"), std::string::npos);
  EXPECT_NE(BadVocabulary(with("names", {"a", 3, "c"})).find("names[1]"), std::string::npos);
  EXPECT_NE(BadVocabulary(with("names", {"a", "b", "a"})).find("duplicate"), std::string::npos);
  EXPECT_NE(BadVocabulary(with("names", {"a", "b"})).find("3 embeddings for 2 names"),
            std::string::npos);
  EXPECT_NE(BadVocabulary(with("embeddings", {{1, 0, 0}, {0, 1}, {0, 0, 1}}))
                .find("embeddings[1]: every embedding must have the same length"),
            std::string::npos);
  EXPECT_NE(BadVocabulary(with("embeddings", {{1, 0, 0}, {0, 0, 0}, {0, 0, 1}})).find("all zero"),
            std::string::npos);
  EXPECT_NE(BadVocabulary(with("embeddings", {{1, 0, 0}, {0, "x", 0}, {0, 0, 1}}))
                .find("embeddings[1]: expected finite numbers"),
            std::string::npos);
}

TEST(VocabularyFile, MissingFileIsMissingInput) {
  testing::TempDir dir;
  EXPECT_EQ(testing::CatchError([&] { ReadNamerVocabulary(dir / "absent.json"); }).kind(),
            ErrorKind::kMissingInput);
}

bool HavePython() { return std::system("python3 -c pass > /dev/null 2>&1") == 0; }

// scripts/detect_gpu.py --write-vocabulary needs CLIP; its writer runs here through
// --self-test-vocabulary (one-hot stand-in embeddings) and must satisfy the C++ reader.
TEST(DetectGpuVocabulary, SelfTestFileReadsBackAndNames) {
  if (!HavePython()) GTEST_SKIP() << "skipped: python3 not found";
  testing::TempDir dir;
  const auto out = dir / "vocabulary.json";
  const std::string cmd = "PYTHONDONTWRITEBYTECODE=1 python3 '" +
                          (testing::SourceDir() / "scripts" / "detect_gpu.py").string() +
                          "' --self-test-vocabulary '" + out.string() + "'";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  const NamerVocabulary v = ReadNamerVocabulary(out);
  ASSERT_GT(v.names.size(), 20u);
  EXPECT_EQ(v.names.front(), "cabinet door handle");
  EXPECT_EQ(v.dim(), v.names.size());
  const VocabularyElementNamer namer(v);
  std::vector<float> feature(v.dim(), 0.01f);
  feature[3] = 0.9f;
  EXPECT_EQ(namer.ClosestName(feature), 3u);
}

}  // namespace
}  // namespace fungraph::graph
