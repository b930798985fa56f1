#include "fungraph/query/task_parser.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <nlohmann/json.hpp>

#include "support/test_support.h"

namespace fungraph::query {
namespace {

using A = Affordance;

double WeightOf(const ParsedTask& t, Affordance a) {
  for (const auto& aw : t.affordances)
    if (aw.affordance == a) return aw.weight;
  return 0;
}

Affordance TopAffordance(const ParsedTask& t) {
  EXPECT_FALSE(t.affordances.empty()) << t.text;
  return t.affordances.empty() ? A::kExclude : t.affordances.front().affordance;
}

std::string TargetOf(const ParsedTask& t) { return t.target ? t.target->concept_name : ""; }

TEST(Tokenize, DropsPossessivesPunctuationAndCase) {
  EXPECT_EQ(Tokenize("Adjust the stovetop's heat."),
            (std::vector<std::string>{"adjust", "the", "stovetop", "heat"}));
  EXPECT_EQ(Tokenize("Open the room\xE2\x80\x99s window, please!"),
            (std::vector<std::string>{"open", "the", "room", "window", "please"}));
  EXPECT_EQ(Tokenize("the left-hand light-switch"),
            (std::vector<std::string>{"the", "left-hand", "light", "switch"}));
}

TEST(ParseTask, TopDrawerOfTheDresser) {
  const auto t = ParseTask("Open the top drawer of the dresser");
  EXPECT_EQ(t.verb, "open");
  EXPECT_EQ(TargetOf(t), "dresser");
  ASSERT_TRUE(t.part);
  EXPECT_EQ(t.part->concept_name, "drawer");
  EXPECT_EQ(t.vertical, Vertical::kTop);
  EXPECT_EQ(t.horizontal, Horizontal::kNone);
  // A drawer is pulled: hook_pull and pinch_pull lead, rotate is not expected.
  EXPECT_DOUBLE_EQ(WeightOf(t, A::kHookPull), 1.0);
  EXPECT_DOUBLE_EQ(WeightOf(t, A::kPinchPull), 1.0);
  EXPECT_EQ(WeightOf(t, A::kRotate), 0.0);
  EXPECT_FALSE(t.want_all);
  EXPECT_TRUE(t.Complete());
}

TEST(ParseTask, LightByTheDoorIsASwitchNearADoor) {
  const auto t = ParseTask("Turn on the light by the door");
  EXPECT_EQ(t.verb, "turn on");
  EXPECT_EQ(TargetOf(t), "light");
  ASSERT_EQ(t.references.size(), 1u);
  EXPECT_EQ(t.references[0].relation, Relation::kNear);
  EXPECT_EQ(t.references[0].nouns[0].concept_name, "door");
  EXPECT_DOUBLE_EQ(WeightOf(t, A::kTipPush), 1.0);
  EXPECT_DOUBLE_EQ(WeightOf(t, A::kKeyPress), 1.0);
}

TEST(ParseTask, ParticleAtTheEnd) {
  const auto t = ParseTask("Switch the ceiling light off");
  EXPECT_EQ(t.verb, "turn off");
  EXPECT_EQ(TargetOf(t), "light");
  EXPECT_EQ(t.target->phrase, "ceiling light");
}

TEST(ParseTask, FreezerAndStovetop) {
  const auto f = ParseTask("Open the freezer");
  EXPECT_EQ(TargetOf(f), "freezer");
  EXPECT_EQ(TopAffordance(f), A::kHookPull);
  const auto s = ParseTask("Adjust the stovetop's heat");
  EXPECT_EQ(s.verb, "adjust");
  EXPECT_EQ(TargetOf(s), "stove");
  EXPECT_EQ(TopAffordance(s), A::kRotate);
}

TEST(ParseTask, VerbsMapToTheirAffordances) {
  EXPECT_EQ(TopAffordance(ParseTask("Flush the toilet")), A::kTipPush);
  EXPECT_EQ(TopAffordance(ParseTask("Plug the device in one of the sockets next to the radiator")),
            A::kPlugIn);
  EXPECT_EQ(TopAffordance(ParseTask("Unplug the TV from the power supply")), A::kUnplug);
  EXPECT_EQ(TopAffordance(ParseTask("Step on the pedal of the trash can")), A::kFootPush);
  EXPECT_EQ(TopAffordance(ParseTask("Type using the keyboard on the desk")), A::kKeyPress);
  EXPECT_EQ(TopAffordance(ParseTask("Turn the knob of the radiator")), A::kRotate);
  EXPECT_EQ(TopAffordance(ParseTask("Open the black bin next to the toilet")), A::kFootPush);
  // The element noun decides between the verb's alternatives: a cabinet knob is pinched.
  const auto knob = ParseTask("Open the cabinet door using the knob");
  EXPECT_EQ(TopAffordance(knob), A::kPinchPull);
  EXPECT_EQ(WeightOf(knob, A::kHookPull), 0.0);
}

TEST(ParseTask, InstrumentBecomesTheTarget) {
  const auto t = ParseTask("Turn on the TV using the remote control on the table");
  EXPECT_EQ(TargetOf(t), "remote");
  ASSERT_TRUE(t.goal);
  EXPECT_EQ(t.goal->concept_name, "tv");
  ASSERT_EQ(t.references.size(), 1u);
  EXPECT_EQ(t.references[0].relation, Relation::kOn);
  EXPECT_EQ(t.references[0].nouns[0].concept_name, "table");
  EXPECT_EQ(TopAffordance(t), A::kKeyPress);

  const auto r =
      ParseTask("Adjust the room's temperature using the radiator dial next to the curtain");
  EXPECT_EQ(TargetOf(r), "radiator");
  ASSERT_TRUE(r.element);
  EXPECT_EQ(r.element->concept_name, "dial");
  ASSERT_EQ(r.references.size(), 1u);
  EXPECT_EQ(r.references[0].nouns[0].concept_name, "curtain");
  EXPECT_EQ(TopAffordance(r), A::kRotate);
}

TEST(ParseTask, SeveralQualifiersAndSupportedReferences) {
  const auto t = ParseTask("Open the top right drawer of the cabinet with the TV on top");
  EXPECT_EQ(t.vertical, Vertical::kTop);
  EXPECT_EQ(t.horizontal, Horizontal::kRight);
  EXPECT_EQ(TargetOf(t), "cabinet");
  ASSERT_EQ(t.references.size(), 1u);
  EXPECT_EQ(t.references[0].relation, Relation::kSupports);
  EXPECT_EQ(t.references[0].nouns[0].concept_name, "tv");

  const auto v = ParseTask(
      "Open the top left drawer of the wooden cabinet with the flower vase and the picture on top");
  EXPECT_EQ(v.horizontal, Horizontal::kLeft);
  EXPECT_EQ(v.attributes, std::vector<std::string>{"wooden"});
  ASSERT_EQ(v.references.size(), 1u);
  EXPECT_EQ(v.references[0].relation, Relation::kSupports);
  ASSERT_EQ(v.references[0].nouns.size(), 2u);
  EXPECT_EQ(v.references[0].nouns[0].concept_name, "vase");
  EXPECT_EQ(v.references[0].nouns[1].concept_name, "picture");
}

TEST(ParseTask, SideOfAReferenceIsARelationNotAQualifier) {
  const auto t = ParseTask("Open the nightstand drawer on the right side of the bed");
  EXPECT_EQ(TargetOf(t), "nightstand");
  EXPECT_EQ(t.horizontal, Horizontal::kNone);
  ASSERT_EQ(t.references.size(), 1u);
  EXPECT_EQ(t.references[0].relation, Relation::kRightOf);
  EXPECT_EQ(t.references[0].nouns[0].concept_name, "bed");

  const auto l = ParseTask("Turn on the lamp on the nightstand located to the left of the bed");
  EXPECT_EQ(TargetOf(l), "lamp");
  ASSERT_EQ(l.references.size(), 2u);
  EXPECT_EQ(l.references[0].relation, Relation::kOn);
  EXPECT_EQ(l.references[1].relation, Relation::kLeftOf);
}

TEST(ParseTask, BetweenTakesTwoNouns) {
  const auto t =
      ParseTask("Open the bottom drawer of the wooden cabinet between the window and the bed");
  EXPECT_EQ(t.vertical, Vertical::kBottom);
  ASSERT_EQ(t.references.size(), 1u);
  EXPECT_EQ(t.references[0].relation, Relation::kBetween);
  ASSERT_EQ(t.references[0].nouns.size(), 2u);
  EXPECT_EQ(t.references[0].nouns[0].concept_name, "window");
  EXPECT_EQ(t.references[0].nouns[1].concept_name, "bed");
}

TEST(ParseTask, OrdinalsAndCounts) {
  const auto t = ParseTask("Open the second drawer from the bottom");
  EXPECT_EQ(t.ordinal, 2);
  EXPECT_EQ(t.ordinal_from, OrdinalFrom::kBottom);
  EXPECT_EQ(TargetOf(t), "drawer");
  EXPECT_EQ(ParseTask("Open the last drawer").ordinal, -1);
  EXPECT_TRUE(ParseTask("Open both doors of the wardrobe").want_all);
  EXPECT_TRUE(ParseTask("Open the doors of the wardrobe").want_all);
  EXPECT_FALSE(ParseTask("Plug the charger in one of the sockets").want_all);
  EXPECT_TRUE(ParseTask("Close all the kitchen drawers").want_all);
  EXPECT_FALSE(ParseTask("Open the chest of drawers").want_all);  // a phrase, not a plural
  EXPECT_EQ(TargetOf(ParseTask("Open the chest of drawers")), "dresser");
}

TEST(ParseTask, MiddleAndCompoundNouns) {
  const auto t = ParseTask("Open the left drawer of the center table");
  EXPECT_EQ(t.horizontal, Horizontal::kLeft);
  EXPECT_EQ(t.vertical, Vertical::kNone);  // "center table" is a noun
  EXPECT_EQ(TargetOf(t), "table");
  const auto m = ParseTask("Open the top middle drawer");
  EXPECT_EQ(m.vertical, Vertical::kTop);
  EXPECT_EQ(m.horizontal, Horizontal::kMiddle);
  EXPECT_EQ(ParseTask("Open the middle drawer of the dresser").vertical, Vertical::kMiddle);
}

TEST(ParseTask, UnknownWordsAreReportedNotGuessed) {
  const auto t = ParseTask("Frobnicate the zorblax");
  EXPECT_TRUE(t.verb.empty());
  EXPECT_FALSE(t.target);
  EXPECT_FALSE(t.Complete());
  EXPECT_EQ(t.unknown_words, (std::vector<std::string>{"frobnicate", "zorblax"}));
  const auto e = ParseTask("");
  EXPECT_TRUE(e.affordances.empty());
}

TEST(LabelMatch, ExactSynonymBroaderAndSibling) {
  const auto fridge = ParseTask("Open the fridge").target.value();
  EXPECT_DOUBLE_EQ(LabelMatch(fridge, "fridge handle"), 1.0);
  EXPECT_DOUBLE_EQ(LabelMatch(fridge, "refrigerator"), 0.85);
  EXPECT_DOUBLE_EQ(LabelMatch(fridge, "freezer_handle"), 0.6);  // narrower concept
  EXPECT_DOUBLE_EQ(LabelMatch(fridge, "oven"), 0.0);
  const auto dresser = ParseTask("Open the dresser").target.value();
  EXPECT_DOUBLE_EQ(LabelMatch(dresser, "cabinet"), 0.6);     // broader concept
  EXPECT_DOUBLE_EQ(LabelMatch(dresser, "nightstand"), 0.3);  // sibling under cabinet
  EXPECT_EQ(ConceptOf("trash can"), "bin");
  EXPECT_EQ(ConceptOf("shelves"), "shelf");
  EXPECT_EQ(ConceptOf("zorblax"), "");
}

// Every real pre-release description (CVPR'24 OpenSun3D track 2) must parse to at least one
// affordance and an object, part or element noun.
TEST(ParseTask, CoversTheRealPreReleaseDescriptions) {
  const auto dir = testing::SharedDataDir("scenefun3d-dev-json");
  FUNGRAPH_REQUIRE_SHARED(dir, "scenefun3d-dev-json/descriptions_dev.json");
  std::ifstream in(dir / "descriptions_dev.json");
  const auto j = nlohmann::json::parse(in);
  ASSERT_TRUE(j.is_array());
  ASSERT_EQ(j.size(), 29u);  // SOURCES.md
  size_t complete = 0, with_target = 0;
  for (const auto& d : j) {
    const auto t = ParseTask(d.at("description").get<std::string>());
    complete += t.Complete() ? 1 : 0;
    with_target += t.target ? 1 : 0;
    EXPECT_TRUE(t.Complete()) << t.text << " -> " << t.Summary();
    RecordProperty("parse_" + d.at("desc_id").get<std::string>(), t.Summary());
  }
  std::cout << "[ coverage ] " << complete << "/" << j.size()
            << " pre-release descriptions parse to an affordance and a noun; " << with_target
            << " name a target object\n";
  EXPECT_EQ(complete, j.size());
}

}  // namespace
}  // namespace fungraph::query
