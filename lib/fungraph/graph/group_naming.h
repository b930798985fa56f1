#pragma once
// The paper's "GPT-Context" prompt (Sec. III-C, Table V): "we prompt a visual language model for
// each group of object and its associated functional elements ... Each element in the image
// prompt is annotated using the bounding box and the current label name." A group view is a
// frame in which the object and some of its elements were detected (GraphNode::sources); the
// elements are numbered in it and the model names them all in one reply.

#include <map>
#include <opencv2/core/mat.hpp>
#include <string>
#include <utility>
#include <vector>

#include "fungraph/core/scene_graph.h"
#include "fungraph/io/sequence.h"
#include "fungraph/llm/chat_client.h"

namespace fungraph::graph {

// A model's name for an element, trimmed of spaces and a final period and lowercased; "" when
// empty or longer than 60 characters.
std::string CleanElementName(std::string name);

struct GroupNamingView {
  size_t frame_idx = 0;
  std::string parent_id;
  cv::Rect parent_px;
  std::vector<std::pair<std::string, cv::Rect>> elements;  // element id, box; numbered 1.. in order
};

// Views that cover the elements of `parent` detected in a frame together with it: greedily the
// frame with the most elements not covered yet (ties: the larger parent box, then the earlier
// frame), until no frame adds one. Elements in node order; boxes clipped to the image.
std::vector<GroupNamingView> GroupNamingViews(const io::Sequence& sequence, const SceneGraph& graph,
                                              const GraphNode& parent);

// The frame with the parent's box in blue and each element's in green with its number, scaled so
// its longer side is at most `max_side_px`.
cv::Mat DrawGroupNamingView(const cv::Mat& rgb, const GroupNamingView& view,
                            int max_side_px = 1024);

// The request for one group: the parent's label and each numbered element's current label.
llm::ChatRequest VlmGroupNamingRequest(const SceneGraph& graph, const GroupNamingView& view,
                                       const std::string& jpeg);

// Element id -> name from a reply {"1": "freezer handle", "2": "..."} (also inside
// {"names": {...}}, fenced or within prose): numbers of the view only, names of at most 60
// characters, lowercased; everything else is left out.
std::map<std::string, std::string> GroupNamesFromReply(const std::string& content,
                                                       const GroupNamingView& view);

}  // namespace fungraph::graph
