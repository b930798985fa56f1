// GT construction from annotations exactly as the official preparation scripts (hand-built).

#include "fungraph/eval/gt_build.h"

#include <gtest/gtest.h>

#include "fungraph/core/error.h"
#include "fungraph/eval/segmentation_ap.h"

namespace fungraph::eval {
namespace {

Annotation Ann(std::string id, std::optional<Affordance> label, std::vector<uint32_t> idx) {
  Annotation a;
  a.annot_id = std::move(id);
  a.label = label;
  a.indices = std::move(idx);
  return a;
}

SceneAnnotations Scene() {
  SceneAnnotations s;
  s.visit_id = "420683";
  s.annotations = {Ann("a", Affordance::kHookPull, {0, 1, 2, 3}),
                   Ann("x1", Affordance::kExclude, {3, 9}),
                   Ann("b", Affordance::kRotate, {2, 4}),  // overwrites vertex 2
                   Ann("c", Affordance::kUnplug, {}),      // empty: k still advances
                   Ann("x2", Affordance::kExclude, {8}),
                   Ann("d", Affordance::kKeyPress, {7, 8})};
  return s;
}

TEST(GtBuild, Task1ValuesOverwriteAndExclusionWins) {
  const auto ids = BuildTask1Gt(Scene(), 10, "ann.json");
  // a: 4*1000+0+1, b: 1*1000+1+1, c: k=2, d: 2*1000+3+1; exclude {3, 8, 9}.
  const std::vector<uint32_t> expected = {4001, 4001, 1002, 255, 1002, 0, 0, 2004, 255, 255};
  EXPECT_EQ(ids, expected);
}

TEST(GtBuild, Task2ExclusionFirstThenAnnotationsOverwrite) {
  TaskDescription d;
  d.desc_id = "d1";
  d.annot_ids = {"d", "a"};
  const auto ids = BuildTask2Gt(Scene(), d, 10, "desc.json");
  // 255 at {3, 8, 9}; d -> 1 at {7, 8}; a -> 2 at {0,1,2,3}.
  const std::vector<uint32_t> expected = {2, 2, 2, 2, 0, 0, 0, 1, 1, 255};
  EXPECT_EQ(ids, expected);
}

TEST(GtBuild, ErrorsNameTheFileAndValue) {
  auto s = Scene();
  s.annotations[0].label.reset();
  try {
    BuildTask1Gt(s, 10, "ann.json");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("ann.json"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("no label"), std::string::npos);
  }
  try {
    BuildTask1Gt(Scene(), 9, "ann.json");  // index 9 out of range
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("9"), std::string::npos);
  }
  TaskDescription d;
  d.desc_id = "d1";
  d.annot_ids = {"nope"};
  try {
    BuildTask2Gt(Scene(), d, 10, "desc.json");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("nope"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("desc.json"), std::string::npos);
  }
}

TEST(GtBuild, ExcludedIndicesAreTheUnion) {
  EXPECT_EQ(ExcludedIndices(Scene(), 10, "a"), (std::vector<uint32_t>{3, 8, 9}));
}

}  // namespace
}  // namespace fungraph::eval
