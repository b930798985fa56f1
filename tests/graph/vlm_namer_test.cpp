// The VLM element namer: view choice by projection, the drawn boxes, the request it sends and the
// fallback to the rules, with a scripted chat client (no network).

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "fungraph/graph/group_naming.h"
#include "fungraph/graph/labels.h"
#include "graph/vlm_test_util.h"

namespace fungraph::graph {
namespace {

using testing::ScriptedChat;
using testing::TinySequence;

Eigen::AlignedBox3d Box(Eigen::Vector3d lo, Eigen::Vector3d hi) { return {lo, hi}; }

SceneGraph Fridge() {
  SceneGraph g;
  GraphNode fridge;
  fridge.id = "O1";
  fridge.label = "refrigerator";
  fridge.bbox_m = Box({-0.4, -0.9, 2.5}, {0.4, 0.9, 3.2});
  fridge.center_m = fridge.bbox_m.center();
  g.AddNode(fridge);
  GraphNode handle;
  handle.id = "F1";
  handle.kind = NodeKind::kElement;
  handle.label = "hook_pull";
  handle.affordance = Affordance::kHookPull;
  handle.parent_id = "O1";
  handle.bbox_m = Box({0.2, -0.3, 2.45}, {0.25, 0.1, 2.5});
  handle.center_m = handle.bbox_m.center();
  g.AddNode(handle);
  GraphNode away;  // behind every camera
  away.id = "F2";
  away.kind = NodeKind::kElement;
  away.label = "tip_push";
  away.affordance = Affordance::kTipPush;
  away.bbox_m = Box({0, 0, -5}, {0.1, 0.1, -4.9});
  away.center_m = away.bbox_m.center();
  g.AddNode(away);
  return g;
}

TEST(VlmNamer, PicksTheLargestUnclippedView) {
  const SceneGraph g = Fridge();
  // Frame 1 is nearer (larger box); frame 2 is so near that the box leaves the image.
  TinySequence seq({{0, 0, -1}, {0, 0, 0}, {0.2, 0, 2.3}});
  const auto view = BestNamingView(seq, g.get("F1"), g.find("O1"));
  ASSERT_TRUE(view.has_value());
  EXPECT_EQ(view->frame_idx, 1u);
  EXPECT_TRUE(view->parent_px.has_value());
  EXPECT_GT(view->element_area_px2, 100);
  EXPECT_FALSE(BestNamingView(seq, g.get("F2"), nullptr).has_value());
}

TEST(VlmNamer, PrefersTheFramesTheElementWasDetectedIn) {
  SceneGraph g = Fridge();
  // Detected in frame 0 (small) and frame 2 (larger box); the parent in frame 2 only. Projection
  // alone would choose frame 1.
  g.get("F1").sources = {{"0", 300, 200, 310, 220, 0.9}, {"2", 100.4, 50, 140, 90.5, 0.8}};
  g.get("O1").sources = {{"2", 20, 10, 600, 470, 0.9}};
  TinySequence seq({{0, 0, -1}, {0, 0, 0}, {0.2, 0, 2.3}});
  const auto view = BestNamingView(seq, g.get("F1"), g.find("O1"));
  ASSERT_TRUE(view.has_value());
  EXPECT_EQ(view->frame_idx, 2u);
  EXPECT_EQ(view->element_px, cv::Rect(100, 50, 40, 41));
  ASSERT_TRUE(view->parent_px.has_value());
  EXPECT_EQ(*view->parent_px, cv::Rect(20, 10, 580, 460));
  // Sources of frames the sequence lacks are passed over: projection again.
  g.get("F1").sources = {{"9", 0, 0, 300, 300, 0.9}};
  EXPECT_EQ(BestNamingView(seq, g.get("F1"), g.find("O1"))->frame_idx, 1u);
}

TEST(VlmNamer, SendsTheDrawnViewAndUsesTheName) {
  const SceneGraph g = Fridge();
  TinySequence seq({{0, 0, -1}, {0, 0, 0}});
  ScriptedChat chat("```json\n{\"name\": \"Freezer Handle.\"}\n```");
  const auto names = VlmElementNamer(chat, seq, true).Name(g);
  EXPECT_EQ(names.at("F1"), "freezer handle");
  EXPECT_EQ(names.at("F2"), "light switch");  // no view: the rules
  ASSERT_EQ(chat.requests.size(), 1u);
  const llm::ChatRequest& r = chat.requests[0];
  EXPECT_TRUE(r.want_json);
  const llm::ChatMessage& user = r.messages.back();
  EXPECT_NE(user.text.find("refrigerator"), std::string::npos) << user.text;
  EXPECT_NE(user.text.find("blue box"), std::string::npos) << user.text;
  EXPECT_NE(user.text.find("hook_pull"), std::string::npos) << user.text;
  ASSERT_EQ(user.images.size(), 1u);
  EXPECT_EQ(user.images[0].mime, "image/jpeg");
  const cv::Mat image =
      cv::imdecode(std::vector<uchar>(user.images[0].bytes.begin(), user.images[0].bytes.end()),
                   cv::IMREAD_COLOR);
  ASSERT_FALSE(image.empty());
  // The element box in green, the parent's in blue (JPEG: colours approximately).
  int green = 0, blue = 0;
  for (int y = 0; y < image.rows; ++y)
    for (int x = 0; x < image.cols; ++x) {
      const cv::Vec3b c = image.at<cv::Vec3b>(y, x);
      green += c[1] > 150 && c[0] < 100 && c[2] < 100;
      blue += c[0] > 150 && c[1] < 150 && c[2] < 100;
    }
  EXPECT_GT(green, 50);
  EXPECT_GT(blue, 50);
}

// A refrigerator with two handles, detected with both in frame 1, with one in frame 0; a third
// element (a dispenser button) was only ever detected in frame 2, where the fridge was not.
SceneGraph FridgeWithSources() {
  SceneGraph g = Fridge();
  g.get("O1").sources = {{"0", 10, 10, 600, 470, 0.9}, {"1", 20, 10, 620, 470, 0.9}};
  g.get("F1").sources = {{"0", 300, 200, 320, 300, 0.8}, {"1", 310, 200, 330, 300, 0.8}};
  GraphNode upper = g.get("F1");
  upper.id = "F3";
  upper.sources = {{"1", 310, 50, 330, 150, 0.7}};
  upper.bbox_m = Box({0.2, 0.3, 2.45}, {0.25, 0.6, 2.5});
  g.AddNode(upper);
  GraphNode button = g.get("F1");
  button.id = "F4";
  button.affordance = Affordance::kTipPush;
  button.label = "tip_push";
  button.sources = {{"2", 100, 100, 120, 120, 0.6}};
  g.AddNode(button);
  return g;
}

TEST(VlmNamer, GroupViewsCoverTheElementsDetectedWithTheirObject) {
  const SceneGraph g = FridgeWithSources();
  TinySequence seq({{0, 0, 0}, {0, 0, 0}, {0, 0, 0}});
  const auto views = GroupNamingViews(seq, g, g.get("O1"));
  ASSERT_EQ(views.size(), 1u);  // frame 1 shows both handles; F4 never appears with the fridge
  EXPECT_EQ(views[0].frame_idx, 1u);
  EXPECT_EQ(views[0].parent_px, cv::Rect(20, 10, 600, 460));
  ASSERT_EQ(views[0].elements.size(), 2u);
  EXPECT_EQ(views[0].elements[0].first, "F1");
  EXPECT_EQ(views[0].elements[1], (std::pair<std::string, cv::Rect>{"F3", {310, 50, 20, 100}}));
  EXPECT_EQ(
      GroupNamesFromReply("{\"names\": {\"2\": \"Freezer Handle.\", \"3\": \"x\"}}", views[0]),
      (std::map<std::string, std::string>{{"F3", "freezer handle"}}));
}

TEST(VlmNamer, ContextNamesEachGroupInOneRequest) {
  const SceneGraph g = FridgeWithSources();
  TinySequence seq({{0, 0, 0}, {0, 0, 0}, {0, 0, 0}});
  // The group reply, then the replies for F2 (no sources, no view: not asked) and F4 (alone).
  ScriptedChat chat(std::vector<std::string>{
      "```json\n{\"1\": \"fridge handle\", \"2\": \"freezer handle\"}\n```",
      "{\"name\": \"dispenser button\"}"});
  const auto names = VlmElementNamer(chat, seq, true).Name(g);
  ASSERT_EQ(chat.requests.size(), 2u);
  const std::string& group_text = chat.requests[0].messages.back().text;
  EXPECT_NE(group_text.find("blue box marks a refrigerator"), std::string::npos) << group_text;
  EXPECT_NE(group_text.find("1 (hook_pull), 2 (hook_pull)"), std::string::npos) << group_text;
  EXPECT_EQ(names.at("F1"), "fridge handle");
  EXPECT_EQ(names.at("F3"), "freezer handle");
  EXPECT_EQ(names.at("F4"), "dispenser button");  // named alone: never seen with the fridge
  EXPECT_EQ(names.at("F2"), "light switch");      // no view: the rules
  // Without context every element is asked alone.
  ScriptedChat alone("{\"name\": \"handle\"}");
  VlmElementNamer(alone, seq, false).Name(g);
  EXPECT_EQ(alone.requests.size(), 3u);
}

TEST(VlmNamer, NoContextDrawsAndNamesOnlyTheElement) {
  const SceneGraph g = Fridge();
  TinySequence seq({{0, 0, 0}});
  ScriptedChat chat("{\"name\": \"handle\"}");
  const VlmElementNamer namer(chat, seq, false);
  EXPECT_EQ(namer.name(), "vlm-nocontext");
  EXPECT_EQ(namer.Name(g).at("F1"), "handle");
  const llm::ChatMessage& user = chat.requests.at(0).messages.back();
  EXPECT_EQ(user.text.find("refrigerator"), std::string::npos) << user.text;
  EXPECT_EQ(user.text.find("blue"), std::string::npos) << user.text;
  const cv::Mat image =
      cv::imdecode(std::vector<uchar>(user.images[0].bytes.begin(), user.images[0].bytes.end()),
                   cv::IMREAD_COLOR);
  int blue = 0;
  for (int y = 0; y < image.rows; ++y)
    for (int x = 0; x < image.cols; ++x) {
      const cv::Vec3b c = image.at<cv::Vec3b>(y, x);
      blue += c[0] > 150 && c[1] < 150 && c[2] < 100;
    }
  EXPECT_EQ(blue, 0);
}

TEST(VlmNamer, UnusableRepliesKeepTheRuleNames) {
  const SceneGraph g = Fridge();
  TinySequence seq({{0, 0, 0}});
  for (const char* reply : {"I cannot help with that.", "{\"label\": \"x\"}", "{\"name\": \"\"}"}) {
    ScriptedChat chat(reply);
    EXPECT_EQ(VlmElementNamer(chat, seq, true).Name(g), RuleElementNamer().Name(g)) << reply;
  }
}

}  // namespace
}  // namespace fungraph::graph
