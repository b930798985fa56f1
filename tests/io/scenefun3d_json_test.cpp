#include "fungraph/io/scenefun3d_json.h"

#include <gtest/gtest.h>

#include <numeric>
#include <set>

#include "fungraph/io/files.h"
#include "io_test_util.h"
#include "support/eigen_matchers.h"
#include "support/test_support.h"

namespace fungraph::io {
namespace {
using fungraph::testing::EigenNear;
using fungraph::testing::ExpectError;
using fungraph::testing::IsometryNear;
using fungraph::testing::TempDir;
using fungraph::testing::WriteText;

TEST(Annotations, ReleaseFormatWithLabelsAndEmptyIndices) {
  TempDir dir;
  WriteText(dir / "a.json", R"({"visit_id": "420673", "annotations": [
      {"annot_id": "u1", "indices": [5, 1, 3], "label": "hook_pull"},
      {"annot_id": "u2", "indices": [], "label": "exclude"},
      {"annot_id": "u3", "indices": [3], "label": "rotate"}]})");
  const auto scenes = ReadAnnotationsFile(dir / "a.json");
  ASSERT_EQ(scenes.size(), 1u);
  const SceneAnnotations& s = scenes[0];
  EXPECT_EQ(s.visit_id, "420673");
  EXPECT_FALSE(s.prerelease_format);
  ASSERT_EQ(s.annotations.size(), 3u);
  EXPECT_EQ(s.annotations[0].indices, (std::vector<uint32_t>{5, 1, 3}));  // file order kept
  EXPECT_EQ(s.annotations[0].label, Affordance::kHookPull);
  EXPECT_EQ(s.annotations[1].label, Affordance::kExclude);
  EXPECT_TRUE(s.annotations[1].indices.empty());
  // Round trip through the writer, both variants.
  WriteAnnotations(dir / "b.json", s);
  const auto back = ReadAnnotationsFile(dir / "b.json");
  ASSERT_EQ(back.size(), 1u);
  EXPECT_EQ(back[0].visit_id, "420673");
  EXPECT_EQ(back[0].annotations[2].annot_id, "u3");
  EXPECT_EQ(back[0].annotations[2].label, Affordance::kRotate);
  EXPECT_EQ(back[0].annotations[0].indices, s.annotations[0].indices);
  SceneAnnotations pre = s;
  pre.prerelease_format = true;
  for (auto& a : pre.annotations) a.label.reset();
  WriteAnnotations(dir / "c.json", pre);
  EXPECT_TRUE(ReadJsonFile(dir / "c.json").is_array());
  const auto pre_back = ReadAnnotationsFile(dir / "c.json");
  ASSERT_EQ(pre_back.size(), 1u);
  EXPECT_TRUE(pre_back[0].prerelease_format);
  EXPECT_FALSE(pre_back[0].annotations[0].label.has_value());
}

TEST(Annotations, IntegerVisitIdAndPrereleaseFlatListGroupedByVisit) {
  const nlohmann::json j = nlohmann::json::parse(R"([
      {"annot_id": "a", "visit_id": 7, "indices": [1]},
      {"annot_id": "b", "visit_id": 8, "indices": [2, 3]},
      {"annot_id": "c", "visit_id": 7, "indices": []}])");
  TempDir dir;
  WriteJsonAtomically(dir / "dev.json", j);
  const auto scenes = ReadAnnotationsFile(dir / "dev.json");
  ASSERT_EQ(scenes.size(), 2u);
  EXPECT_EQ(scenes[0].visit_id, "7");
  EXPECT_EQ(scenes[0].annotations.size(), 2u);
  EXPECT_EQ(scenes[0].annotations[1].annot_id, "c");
  EXPECT_EQ(scenes[1].visit_id, "8");
  ExpectError([&] { ParseAnnotations(j, "dev.json"); }, ErrorKind::kBadInput,
              {"dev.json", "several visits"});
  const auto one =
      ParseAnnotations(nlohmann::json::parse(R"({"visit_id": 420673, "annotations": []})"), "x");
  EXPECT_EQ(one.visit_id, "420673");
}

TEST(Annotations, UnknownLabelListsValidLabels) {
  TempDir dir;
  WriteText(
      dir / "420673_annotations.json",
      R"({"visit_id": 1, "annotations": [{"annot_id": "u9", "indices": [1], "label": "hook_push"}]})");
  ExpectError([&] { ReadAnnotationsFile(dir / "420673_annotations.json"); }, ErrorKind::kBadInput,
              {"420673_annotations.json", "hook_push", "u9", "hook_pull", "pinch_pull", "exclude"});
}

TEST(Annotations, MalformedEntriesNameFileAndValue) {
  TempDir dir;
  WriteText(dir / "a.json", R"({"annotations": [{"annot_id": "u1", "indices": [1, -4]}]})");
  ExpectError([&] { ReadAnnotationsFile(dir / "a.json"); }, ErrorKind::kBadInput,
              {"a.json", "u1", "-4"});
  WriteText(dir / "b.json", R"({"annotations": [{"indices": [1]}]})");
  ExpectError([&] { ReadAnnotationsFile(dir / "b.json"); }, ErrorKind::kBadInput,
              {"b.json", "annot_id"});
  WriteText(dir / "c.json", R"({"annotations": [)");
  ExpectError([&] { ReadAnnotationsFile(dir / "c.json"); }, ErrorKind::kBadInput,
              {"c.json", "JSON"});
  ExpectError([&] { ReadAnnotationsFile(dir / "none.json"); }, ErrorKind::kMissingInput,
              {"none.json"});
}

TEST(Annotations, DuplicateIdsNameFileVisitAndId) {
  TempDir dir;
  WriteText(dir / "a.json", R"({"visit_id": 7, "annotations": [
      {"annot_id": "u1", "indices": [1]}, {"annot_id": "u2", "indices": [2]},
      {"annot_id": "u1", "indices": [3]}]})");
  ExpectError([&] { ReadAnnotationsFile(dir / "a.json"); }, ErrorKind::kBadInput,
              {"a.json", "duplicate annot_id", "visit 7", "u1"});
  // Pre-release flat list: the same id in two visits is fine, twice in one is not.
  WriteText(dir / "b.json", R"([{"visit_id": 1, "annot_id": "u1", "indices": [1]},
      {"visit_id": 2, "annot_id": "u1", "indices": [1]}])");
  EXPECT_EQ(ReadAnnotationsFile(dir / "b.json").size(), 2u);
  WriteText(dir / "c.json", R"([{"visit_id": 1, "annot_id": "u1", "indices": [1]},
      {"visit_id": 1, "annot_id": "u1", "indices": [2]}])");
  ExpectError([&] { ReadAnnotationsFile(dir / "c.json"); }, ErrorKind::kBadInput,
              {"c.json", "duplicate annot_id", "u1"});
  WriteText(dir / "d.json", R"({"visit_id": 7, "descriptions": [
      {"desc_id": "d1", "description": "open it", "annot_id": ["u1"]},
      {"desc_id": "d1", "description": "close it", "annot_id": ["u2"]}]})");
  ExpectError([&] { ReadDescriptionsFile(dir / "d.json"); }, ErrorKind::kBadInput,
              {"d.json", "duplicate desc_id", "d1"});
}

TEST(ThreeDod, AbsurdCoordinatesAreBadInput) {
  TempDir dir;
  WriteText(dir / "b.json", R"({"data": [{"label": "bed", "segments": {"obbAligned": {
      "centroid": [1e300, 0, 0], "axesLengths": [1, 1, 1],
      "normalizedAxes": [1, 0, 0, 0, 1, 0, 0, 0, 1]}}}]})");
  ExpectError([&] { Read3dodAnnotation(dir / "b.json"); }, ErrorKind::kBadInput,
              {"b.json", "centroid", "absurd", "1e+300"});
}

TEST(Annotations, IndexBeyondVertexCountNamesAnnotationIndexAndCount) {
  SceneAnnotations s;
  s.annotations.push_back({"ok", {0, 9}, Affordance::kRotate});
  s.annotations.push_back({"bad-uuid", {3, 10}, Affordance::kTipPush});
  EXPECT_NO_THROW(CheckAnnotationIndices(s, 11, "a.json"));
  ExpectError([&] { CheckAnnotationIndices(s, 10, "420673_annotations.json"); },
              ErrorKind::kBadInput,
              {"420673_annotations.json", "bad-uuid", "10", "only 10 vertices"});
}

// The test split: no annot_id (ground truth private), per-visit file and flat challenge list.
TEST(Descriptions, TestSplitEntriesWithoutAnnotId) {
  TempDir dir;
  WriteText(dir / "test.json", R"({"visit_id": "470000", "descriptions": [
      {"desc_id": "t1", "description": "Open the top drawer"},
      {"desc_id": "t2", "annot_id": null, "description": "Turn on the lamp"}]})");
  const auto per_visit = ReadDescriptionsFile(dir / "test.json");
  ASSERT_EQ(per_visit.size(), 1u);
  ASSERT_EQ(per_visit[0].descriptions.size(), 2u);
  EXPECT_EQ(per_visit[0].descriptions[0].desc_id, "t1");
  EXPECT_EQ(per_visit[0].descriptions[0].text, "Open the top drawer");
  EXPECT_TRUE(per_visit[0].descriptions[0].annot_ids.empty());
  EXPECT_TRUE(per_visit[0].descriptions[1].annot_ids.empty());
  WriteText(dir / "flat.json",
            R"([{"visit_id": 470000, "desc_id": "a", "description": "x"},
                {"visit_id": 470001, "desc_id": "b", "description": "y"}])");
  const auto flat = ReadDescriptionsFile(dir / "flat.json");
  ASSERT_EQ(flat.size(), 2u);
  EXPECT_EQ(flat[1].visit_id, "470001");
  EXPECT_TRUE(flat[1].descriptions[0].annot_ids.empty());
  // Still refused: a description without desc_id or text, an annot_id of the wrong type.
  WriteText(dir / "bad.json", R"({"descriptions": [{"desc_id": "x", "annot_id": 4,
      "description": "t"}]})");
  ExpectError([&] { ReadDescriptionsFile(dir / "bad.json"); }, ErrorKind::kBadInput,
              {"bad.json", "x"});
  WriteText(dir / "bad2.json", R"({"descriptions": [{"annot_id": ["a"], "description": "t"}]})");
  ExpectError([&] { ReadDescriptionsFile(dir / "bad2.json"); }, ErrorKind::kBadInput,
              {"bad2.json", "desc_id"});
}

TEST(Descriptions, ReleaseAndPrereleaseVariantsRoundTrip) {
  TempDir dir;
  SceneDescriptions d{
      "420673", {{"d1", {"a1"}, "Open the top drawer"}, {"d2", {"a1", "a2"}, "Turn on the lamp"}}};
  WriteDescriptions(dir / "d.json", d);
  const auto back = ReadDescriptionsFile(dir / "d.json");
  ASSERT_EQ(back.size(), 1u);
  EXPECT_EQ(back[0].visit_id, "420673");
  ASSERT_EQ(back[0].descriptions.size(), 2u);
  EXPECT_EQ(back[0].descriptions[1].annot_ids, (std::vector<std::string>{"a1", "a2"}));
  EXPECT_EQ(back[0].descriptions[1].text, "Turn on the lamp");
  WriteText(dir / "flat.json",
            R"([{"desc_id": "x", "annot_id": ["a"], "visit_id": 5, "description": "t"},
                                    {"desc_id": "y", "annot_id": "b", "visit_id": "6", "description": "u"}])");
  const auto flat = ReadDescriptionsFile(dir / "flat.json");
  ASSERT_EQ(flat.size(), 2u);
  EXPECT_EQ(flat[1].visit_id, "6");
  EXPECT_EQ(flat[1].descriptions[0].annot_ids, (std::vector<std::string>{"b"}));
  WriteText(dir / "bad.json",
            R"({"descriptions": [{"desc_id": "x", "annot_id": [3], "description": "t"}]})");
  ExpectError([&] { ReadDescriptionsFile(dir / "bad.json"); }, ErrorKind::kBadInput,
              {"bad.json", "x", "3"});
}

TEST(Motions, ParseRoundTripAndErrors) {
  TempDir dir;
  WriteText(dir / "m.json", R"({"visit_id": "1", "motions": [
      {"motion_id": "m1", "annot_id": "a1", "motion_type": "rot", "motion_dir": [0, 0, 1],
       "motion_origin_idx": 42, "motion_viz_orient": "inwards"},
      {"motion_id": "m2", "annot_id": "a2", "motion_type": "trans", "motion_dir": [1, 0, 0],
       "motion_origin_idx": 7}]})");
  const SceneMotions m = ReadMotionsFile(dir / "m.json");
  ASSERT_EQ(m.motions.size(), 2u);
  EXPECT_EQ(m.motions[0].motion_type, "rot");
  EXPECT_EQ(m.motions[0].motion_dir, Eigen::Vector3d(0, 0, 1));
  EXPECT_EQ(m.motions[0].motion_origin_idx, 42);
  EXPECT_EQ(m.motions[0].motion_viz_orient, "inwards");
  EXPECT_FALSE(m.motions[1].motion_viz_orient.has_value());
  WriteMotions(dir / "m2.json", m);
  const SceneMotions back = ReadMotionsFile(dir / "m2.json");
  EXPECT_EQ(back.motions[1].annot_id, "a2");
  EXPECT_EQ(back.motions[1].motion_dir, Eigen::Vector3d(1, 0, 0));
  WriteText(dir / "bad.json",
            R"({"motions": [{"motion_id": "m9", "annot_id": "a", "motion_type": "spin",
      "motion_dir": [0, 0, 1], "motion_origin_idx": 1}]})");
  ExpectError([&] { ReadMotionsFile(dir / "bad.json"); }, ErrorKind::kBadInput,
              {"bad.json", "m9", "spin"});
}

TEST(ThreeDod, NormalizedAxesRowsAreBoxAxes) {
  TempDir dir;
  // Row 0 = (0, 1, 0), row 1 = (-1, 0, 0), row 2 = (0, 0, 1): a 90 degree turn about z.
  WriteText(dir / "v_3dod_annotation.json",
            R"({"data": [{"uid": "o1", "label": "cabinet", "segments":
      {"obbAligned": {"centroid": [1, 2, 3], "axesLengths": [2, 4, 6],
                      "normalizedAxes": [0, 1, 0, -1, 0, 0, 0, 0, 1]}}}]})");
  const auto boxes = Read3dodAnnotation(dir / "v_3dod_annotation.json");
  ASSERT_EQ(boxes.size(), 1u);
  EXPECT_EQ(boxes[0].label, "cabinet");
  EXPECT_EQ(boxes[0].uid, "o1");
  // Corner (+a/2, +b/2, +c/2) = centroid + 1 * row0 + 2 * row1 + 3 * row2 = (-1, 3, 6).
  const auto corners = boxes[0].box.Corners();
  EXPECT_THAT(corners[7], EigenNear(Eigen::Vector3d(-1, 3, 6), 1e-12));
  EXPECT_TRUE(boxes[0].box.Contains({1, 2 + 0.9, 3}));  // along axis 0 (half length 1)
  EXPECT_FALSE(boxes[0].box.Contains({1, 2 + 1.5, 3}));
  EXPECT_TRUE(boxes[0].box.Contains({1 + 1.9, 2, 3}));  // world x is -axis 1 (half length 2)
  Write3dodAnnotation(dir / "w.json", boxes);
  const auto back = Read3dodAnnotation(dir / "w.json");
  EXPECT_THAT(back[0].box.world_from_box, IsometryNear(boxes[0].box.world_from_box, 1e-9));
  EXPECT_EQ(back[0].box.extent_m, boxes[0].box.extent_m);
  WriteText(dir / "bad.json",
            R"({"data": [{"label": "x", "segments": {"obbAligned": {"centroid": [0, 0, 0],
      "axesLengths": [1, 1, 1], "normalizedAxes": [1, 0, 0, 0, 1, 0]}}}]})");
  ExpectError([&] { Read3dodAnnotation(dir / "bad.json"); }, ErrorKind::kBadInput,
              {"bad.json", "normalizedAxes"});
}

TEST(RealPrereleaseJson, AnnotationsAndDescriptionsOfTheDevSet) {
  const auto dir = fungraph::testing::SharedDataDir("scenefun3d-dev-json");
  FUNGRAPH_REQUIRE_SHARED(dir, "scenefun3d-dev-json");
  const auto scenes = ReadAnnotationsFile(dir / "annotations_dev.json");
  ASSERT_EQ(scenes.size(), 9u);
  size_t annotations = 0, indices = 0;
  std::set<std::string> ids;
  for (const auto& s : scenes) {
    EXPECT_TRUE(s.prerelease_format);
    annotations += s.annotations.size();
    for (const auto& a : s.annotations) {
      indices += a.indices.size();
      EXPECT_FALSE(a.label.has_value());
      ids.insert(a.annot_id);
    }
  }
  EXPECT_EQ(annotations, 35u);
  EXPECT_EQ(indices, 7597u);
  EXPECT_EQ(scenes[0].visit_id, "420683");
  EXPECT_EQ(scenes[0].annotations.size(), 7u);
  const auto descriptions = ReadDescriptionsFile(dir / "descriptions_dev.json");
  size_t count = 0;
  for (const auto& d : descriptions) {
    count += d.descriptions.size();
    for (const auto& t : d.descriptions)
      for (const auto& id : t.annot_ids) EXPECT_TRUE(ids.count(id)) << id;
  }
  EXPECT_EQ(count, 29u);
  EXPECT_EQ(descriptions[0].descriptions[0].text,
            "Open the nightstand drawer on the right side of the bed");
}

}  // namespace
}  // namespace fungraph::io
