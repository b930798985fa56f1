#include "fungraph/graph/group_naming.h"

#include <algorithm>
#include <cctype>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <set>

#include "fungraph/core/affordance.h"
#include "fungraph/graph/source_views.h"
#include "fungraph/llm/reply_json.h"

namespace fungraph::graph {
namespace {

// The frame's candidate group: the parent's box and the uncovered elements detected there.
struct Candidate {
  GroupNamingView view;
  double parent_area = 0;
};

Candidate CandidateIn(const io::Sequence& sequence, size_t frame_idx, const std::string& frame_id,
                      const GraphNode& parent, const std::vector<const GraphNode*>& elements,
                      const std::set<std::string>& covered) {
  const PinholeIntrinsics& k = sequence.info(frame_idx).intrinsics;
  Candidate c;
  c.view.frame_idx = frame_idx;
  c.view.parent_id = parent.id;
  c.view.parent_px = ClipToImage(*SourceBoxInFrame(parent, frame_id), k);
  c.parent_area = c.view.parent_px.area();
  for (const GraphNode* e : elements) {
    if (covered.count(e->id)) continue;
    if (const auto box = SourceBoxInFrame(*e, frame_id)) {
      const cv::Rect clipped = ClipToImage(*box, k);
      if (clipped.area() > 0) c.view.elements.emplace_back(e->id, clipped);
    }
  }
  return c;
}

bool Better(const Candidate& a, const Candidate& b) {  // b is the best so far
  if (a.view.elements.size() != b.view.elements.size())
    return a.view.elements.size() > b.view.elements.size();
  return a.parent_area > b.parent_area;  // equal: the earlier frame stays
}

}  // namespace

std::string CleanElementName(std::string name) {
  name.erase(0, name.find_first_not_of(" \t\n"));
  name.erase(name.find_last_not_of(" \t\n.") + 1);
  std::transform(name.begin(), name.end(), name.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return name.size() <= 60 ? name : "";
}

std::vector<GroupNamingView> GroupNamingViews(const io::Sequence& sequence, const SceneGraph& graph,
                                              const GraphNode& parent) {
  const std::map<std::string, size_t> frames = FrameIndexById(sequence);
  std::vector<const GraphNode*> elements;
  for (const std::string& id : graph.ChildrenOf(parent.id)) elements.push_back(&graph.get(id));
  // The parent's frames, in sequence order.
  std::set<std::pair<size_t, std::string>> parent_frames;
  for (const NodeSource& s : parent.sources)
    if (const auto f = frames.find(s.frame_id); f != frames.end())
      parent_frames.emplace(f->second, s.frame_id);
  std::vector<GroupNamingView> views;
  std::set<std::string> covered;
  while (covered.size() < elements.size()) {
    std::optional<Candidate> best;
    for (const auto& [frame_idx, frame_id] : parent_frames) {
      Candidate c = CandidateIn(sequence, frame_idx, frame_id, parent, elements, covered);
      if (!c.view.elements.empty() && (!best || Better(c, *best))) best = std::move(c);
    }
    if (!best) break;
    for (const auto& [id, box] : best->view.elements) covered.insert(id);
    views.push_back(std::move(best->view));
  }
  return views;
}

cv::Mat DrawGroupNamingView(const cv::Mat& rgb, const GroupNamingView& view, int max_side_px) {
  cv::Mat out = rgb.clone();
  const int thickness = std::max(2, out.cols / 400);
  const double font_scale = std::max(0.5, out.cols / 1400.0);
  cv::rectangle(out, view.parent_px, cv::Scalar(255, 80, 0), thickness);  // blue (BGR)
  for (size_t k = 0; k < view.elements.size(); ++k) {
    const cv::Rect& box = view.elements[k].second;
    cv::rectangle(out, box, cv::Scalar(0, 220, 0), thickness);  // green
    const std::string number = std::to_string(k + 1);
    int baseline = 0;
    const cv::Size text =
        cv::getTextSize(number, cv::FONT_HERSHEY_SIMPLEX, font_scale, thickness, &baseline);
    const cv::Point origin(box.x, std::max(text.height, box.y - thickness));
    cv::rectangle(out,
                  cv::Rect(origin.x, origin.y - text.height, text.width, text.height + baseline),
                  cv::Scalar(0, 220, 0), cv::FILLED);
    cv::putText(out, number, origin, cv::FONT_HERSHEY_SIMPLEX, font_scale, cv::Scalar(0, 0, 0),
                thickness);
  }
  return FitLongerSide(std::move(out), max_side_px);
}

llm::ChatRequest VlmGroupNamingRequest(const SceneGraph& graph, const GroupNamingView& view,
                                       const std::string& jpeg) {
  std::string elements;
  for (size_t k = 0; k < view.elements.size(); ++k) {
    const GraphNode& e = graph.get(view.elements[k].first);
    const std::string current = e.affordance ? std::string(AffordanceName(*e.affordance)) : e.label;
    elements += (k ? ", " : "") + std::to_string(k + 1) + " (" + current + ")";
  }
  const std::string text =
      "The blue box marks a " + graph.get(view.parent_id).label +
      ". The numbered green boxes mark its functional elements, with their current labels (the "
      "kind of interaction): " +
      elements +
      ". Give each element a short, concrete name that uses the object's context (e.g. \"freezer "
      "handle\", \"oven knob\", \"light switch\"). Reply with only a JSON object from number to "
      "name: {\"1\": \"...\", ...}";
  llm::ChatRequest request;
  request.want_json = true;
  request.max_tokens = 32 + 24 * static_cast<int>(view.elements.size());
  request.messages = {
      {"system", "You name the functional elements of objects in photos of rooms.", {}},
      {"user", text, {{"image/jpeg", jpeg}}}};
  return request;
}

std::map<std::string, std::string> GroupNamesFromReply(const std::string& content,
                                                       const GroupNamingView& view) {
  std::map<std::string, std::string> names;
  nlohmann::json answer = llm::FirstJsonObject(content);
  if (!answer.is_object()) return names;
  if (answer.contains("names") && answer["names"].is_object()) answer = answer["names"];
  for (size_t k = 0; k < view.elements.size(); ++k) {
    const std::string key = std::to_string(k + 1);
    if (!answer.contains(key) || !answer[key].is_string()) continue;
    const std::string name = CleanElementName(answer[key].get<std::string>());
    if (!name.empty()) names[view.elements[k].first] = name;
  }
  return names;
}

}  // namespace fungraph::graph
