// The VLM element namer: view choice by projection, the drawn boxes, the request it sends and the
// fallback to the rules, with a scripted chat client (no network).

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "fungraph/graph/labels.h"

namespace fungraph::graph {
namespace {

// Frames of a camera at `positions` (world = camera frame axes: looking along +z), 640 x 480.
class TinySequence : public io::Sequence {
 public:
  explicit TinySequence(std::vector<Eigen::Vector3d> positions) {
    for (size_t i = 0; i < positions.size(); ++i) {
      FrameInfo f;
      f.frame_id = std::to_string(i);
      f.intrinsics = {640, 480, 500, 500, 320, 240};
      f.world_from_cam = Eigen::Translation3d(positions[i]) * Eigen::Isometry3d::Identity();
      infos_.push_back(f);
    }
  }
  std::string name() const override { return "tiny"; }
  size_t size() const override { return infos_.size(); }
  const FrameInfo& info(size_t i) const override { return infos_.at(i); }
  Frame Load(size_t i) const override {
    ++loads;
    return {infos_.at(i), cv::Mat(480, 640, CV_8UC3, cv::Scalar(40, 40, 40)), cv::Mat()};
  }
  const std::vector<SkippedFrame>& skipped() const override { return skipped_; }
  mutable int loads = 0;

 private:
  std::vector<FrameInfo> infos_;
  std::vector<SkippedFrame> skipped_;
};

class ScriptedChat : public llm::ChatClient {
 public:
  explicit ScriptedChat(std::string reply) : reply_(std::move(reply)) {}
  llm::ChatReply Complete(const llm::ChatRequest& request) override {
    requests.push_back(request);
    return {reply_};
  }
  std::vector<llm::ChatRequest> requests;

 private:
  std::string reply_;
};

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
