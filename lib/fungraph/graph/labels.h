#pragma once
// Context-based label refinement (paper Sec. III-C): each functional element gets a concrete name
// from its parent object and affordance ("freezer handle", "oven knob", "light switch").
//   RuleElementNamer  - deterministic rule set, the default (no model needed).
//   ChatElementNamer  - asks a chat model, text only, with the parent label and its elements;
//                       answers that do not parse, or that name unknown ids, keep the rules.
//   VlmElementNamer   - the paper's "GPT-Context" (and, without the parent box, "GPT"): per
//                       element, the best view of the sequence with the element's box (and its
//                       parent's) drawn, sent as an image to a VLM that names the element.
// All model calls go through llm::ChatClient (llm/chat_client.h: https, retries, cache).
// RuleChatClient is a deterministic offline client that answers the namer's prompt with the rule
// set (tests and demos).

#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/core/mat.hpp>
#include <optional>
#include <string>
#include <vector>

#include "fungraph/core/scene_graph.h"
#include "fungraph/core/scene_types.h"
#include "fungraph/io/sequence.h"
#include "fungraph/llm/chat_client.h"

namespace fungraph::graph {

class ElementNamer {
 public:
  virtual ~ElementNamer() = default;
  virtual std::string name() const = 0;
  // Element node id -> contextual name, for the elements of `graph` (orphans included).
  virtual std::map<std::string, std::string> Name(const SceneGraph& graph) const = 0;
};

// The rule set (docs/pipeline.md has the table): a noun per affordance (rotate -> knob,
// hook_pull -> handle, tip_push -> switch/button, ...), object-specific words (oven/stove knob,
// faucet handle, flush button, pedal of a bin, light switch on a wall or orphan), and for a
// refrigerator with several handles the highest one is the "freezer handle".
std::string RuleElementName(const std::string& parent_label, Affordance affordance);
class RuleElementNamer : public ElementNamer {
 public:
  explicit RuleElementNamer(std::string up_axis = "z") : up_axis_(std::move(up_axis)) {}
  std::string name() const override { return "rules"; }
  std::map<std::string, std::string> Name(const SceneGraph& graph) const override;

 private:
  std::string up_axis_;
};

// Prompt for one object and its elements; the expected answer is a JSON object
// {"<element id>": "<name>", ...}.
std::vector<llm::ChatMessage> ElementNamingPrompt(const SceneGraph& graph,
                                                  const std::string& object_id);

class ChatElementNamer : public ElementNamer {
 public:
  // `client` must outlive the namer.
  ChatElementNamer(llm::ChatClient& client, std::string up_axis = "z")
      : client_(client), rules_(std::move(up_axis)) {}
  std::string name() const override { return "chat"; }
  std::map<std::string, std::string> Name(const SceneGraph& graph) const override;

 private:
  llm::ChatClient& client_;
  RuleElementNamer rules_;
};

// Where an element is best seen: the frame in which its 3D box projects largest with every
// corner in front of the camera and at least `min_inside` of the projected box inside the image.
// The graph does not record the frames a node was detected in, so the views are found by
// projection (no occlusion test). Boxes are in pixels, clipped to the image.
struct NamingView {
  size_t frame_idx = 0;
  cv::Rect element_px;
  std::optional<cv::Rect> parent_px;  // when the parent's box is in front of the camera
  double element_area_px2 = 0;
};
std::optional<NamingView> BestNamingView(const io::Sequence& sequence, const GraphNode& element,
                                         const GraphNode* parent, double min_inside = 0.8);

// The frame with the element's box in green and, with `with_parent`, the parent's in blue,
// scaled so its longer side is at most `max_side_px`.
cv::Mat DrawNamingView(const cv::Mat& rgb, const NamingView& view, bool with_parent,
                       int max_side_px = 1024);

// The request for one element: `with_parent` names the parent ("GPT-Context"), else only the
// element box is drawn and the parent is not named ("GPT"). `jpeg` is the drawn view.
llm::ChatRequest VlmNamingRequest(const GraphNode& element, const GraphNode* parent,
                                  const std::string& jpeg, bool with_parent);

class VlmElementNamer : public ElementNamer {
 public:
  // `client` and `sequence` must outlive the namer.
  VlmElementNamer(llm::ChatClient& client, const io::Sequence& sequence, bool with_parent,
                  std::string up_axis = "z")
      : client_(client),
        sequence_(sequence),
        with_parent_(with_parent),
        rules_(std::move(up_axis)) {}
  std::string name() const override { return with_parent_ ? "vlm" : "vlm-nocontext"; }
  // Elements without a usable view, or whose reply has no {"name": "..."}, keep the rule name
  // (counted in a warning).
  std::map<std::string, std::string> Name(const SceneGraph& graph) const override;

 private:
  llm::ChatClient& client_;
  const io::Sequence& sequence_;
  bool with_parent_;
  RuleElementNamer rules_;
};

// Offline, deterministic: reads the element ids and affordances back from ElementNamingPrompt's
// user message and answers with RuleElementName.
class RuleChatClient : public llm::ChatClient {
 public:
  llm::ChatReply Complete(const llm::ChatRequest& request) override;
};

}  // namespace fungraph::graph
