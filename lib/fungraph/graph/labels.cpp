#include "fungraph/graph/labels.h"

#include <algorithm>
#include <cctype>

#include "fungraph/core/error.h"
#include "fungraph/core/json_parse.h"

namespace fungraph::graph {
namespace {

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

bool Has(const std::string& text, const char* word) { return text.find(word) != std::string::npos; }

std::string Noun(Affordance a) {
  switch (a) {
    case Affordance::kRotate:
      return "knob";
    case Affordance::kKeyPress:
      return "button";
    case Affordance::kTipPush:
      return "switch";
    case Affordance::kHookPull:
      return "handle";
    case Affordance::kPinchPull:
      return "knob";
    case Affordance::kHookTurn:
      return "handle";
    case Affordance::kFootPush:
      return "pedal";
    case Affordance::kPlugIn:
      return "socket";
    case Affordance::kUnplug:
      return "plug";
    case Affordance::kExclude:
      return "element";
  }
  return "element";
}

double Height(const GraphNode& n, const std::string& up) {
  const int axis = up.back() == 'x' ? 0 : up.back() == 'y' ? 1 : 2;
  return (up.front() == '-' ? -1.0 : 1.0) * n.center_m[axis];
}

}  // namespace

std::string RuleElementName(const std::string& parent_label, Affordance affordance) {
  const std::string p = Lower(parent_label);
  const std::string noun = Noun(affordance);
  if (p.empty() || p == "wall") {
    if (affordance == Affordance::kTipPush || affordance == Affordance::kKeyPress)
      return "light switch";
    if (affordance == Affordance::kPlugIn || affordance == Affordance::kUnplug) return "socket";
    return noun;
  }
  if (Has(p, "oven") || Has(p, "stove")) {
    if (affordance == Affordance::kRotate)
      return (Has(p, "stove") ? "stove" : "oven") + std::string(" knob");
    if (affordance == Affordance::kHookPull) return "oven door handle";
  }
  if ((Has(p, "sink") || Has(p, "bathtub") || Has(p, "faucet")) &&
      (affordance == Affordance::kRotate || affordance == Affordance::kHookTurn ||
       affordance == Affordance::kHookPull))
    return "faucet handle";
  if (Has(p, "toilet") &&
      (affordance == Affordance::kKeyPress || affordance == Affordance::kTipPush))
    return "flush button";
  if ((Has(p, "bin") || Has(p, "trash") || Has(p, "garbage")) &&
      affordance == Affordance::kFootPush)
    return "bin pedal";
  if (Has(p, "radiator") && affordance == Affordance::kRotate) return "radiator valve";
  if (Has(p, "refrigerator") || Has(p, "fridge")) {
    if (affordance == Affordance::kHookPull || affordance == Affordance::kHookTurn)
      return "refrigerator handle";
  }
  if (Has(p, "door") && affordance == Affordance::kHookTurn) return "door handle";
  if (Has(p, "window") && affordance == Affordance::kHookTurn) return "window handle";
  if (affordance == Affordance::kTipPush || affordance == Affordance::kKeyPress)
    return p + (affordance == Affordance::kTipPush ? " switch" : " button");
  return p + " " + noun;
}

std::map<std::string, std::string> RuleElementNamer::Name(const SceneGraph& graph) const {
  std::map<std::string, std::string> names;
  for (const GraphNode& n : graph.nodes()) {
    if (n.kind != NodeKind::kElement) continue;
    const GraphNode* parent = n.parent_id.empty() ? nullptr : graph.find(n.parent_id);
    const std::string parent_label = parent ? parent->label : "";
    names[n.id] = n.affordance ? RuleElementName(parent_label, *n.affordance)
                               : (n.label.empty() ? "element" : n.label);
  }
  // A refrigerator with several handles: the highest one opens the freezer.
  for (const GraphNode& o : graph.nodes()) {
    if (o.kind != NodeKind::kObject) continue;
    const std::string p = Lower(o.label);
    if (!Has(p, "refrigerator") && !Has(p, "fridge")) continue;
    const GraphNode* top = nullptr;
    int handles = 0;
    for (const std::string& id : graph.ChildrenOf(o.id)) {
      if (names[id] != "refrigerator handle") continue;
      const GraphNode& e = graph.get(id);
      ++handles;
      if (!top || Height(e, up_axis_) > Height(*top, up_axis_)) top = &e;
    }
    if (handles >= 2) names[top->id] = "freezer handle";
  }
  return names;
}

nlohmann::json ChatCompletionsRequest(const std::string& model,
                                      const std::vector<ChatMessage>& messages) {
  nlohmann::json msgs = nlohmann::json::array();
  for (const auto& m : messages) msgs.push_back({{"role", m.role}, {"content", m.content}});
  return {{"model", model}, {"messages", msgs}, {"temperature", 0}};
}

std::string ParseChatCompletionsResponse(const nlohmann::json& response,
                                         const std::string& source) {
  if (!response.is_object() || !response.contains("choices") || !response["choices"].is_array() ||
      response["choices"].empty() || !response["choices"][0].contains("message") ||
      !response["choices"][0]["message"].contains("content") ||
      !response["choices"][0]["message"]["content"].is_string())
    ThrowBadInput(source, "not a chat-completions response: expected choices[0].message.content",
                  BriefJson(response, 200));
  return response["choices"][0]["message"]["content"].get<std::string>();
}

std::vector<ChatMessage> ElementNamingPrompt(const SceneGraph& graph,
                                             const std::string& object_id) {
  const GraphNode& o = graph.get(object_id);
  nlohmann::json elements = nlohmann::json::array();
  for (const std::string& id : graph.ChildrenOf(object_id)) {
    const GraphNode& e = graph.get(id);
    elements.push_back(
        {{"id", id},
         {"affordance", e.affordance ? std::string(AffordanceName(*e.affordance)) : ""},
         {"center", {e.center_m.x(), e.center_m.y(), e.center_m.z()}}});
  }
  nlohmann::json user = {{"object", {{"id", o.id}, {"label", o.label}}}, {"elements", elements}};
  return {{"system",
           "You name the functional elements of an object in a 3D scene graph. Answer only with a "
           "JSON object mapping each element id to a short, concrete name that uses the object's "
           "context (e.g. \"freezer handle\", \"oven knob\", \"light switch\")."},
          {"user", DumpJson(user)}};
}

std::map<std::string, std::string> ChatElementNamer::Name(const SceneGraph& graph) const {
  std::map<std::string, std::string> names = rules_.Name(graph);
  for (const GraphNode& o : graph.nodes()) {
    if (o.kind != NodeKind::kObject || graph.ChildrenOf(o.id).empty()) continue;
    const std::string reply = client_.Complete(ElementNamingPrompt(graph, o.id));
    const auto parsed = TryParseJson(reply);
    if (!parsed || !parsed->is_object()) continue;  // unusable reply: keep the rule names
    const nlohmann::json& answer = *parsed;
    for (const std::string& id : graph.ChildrenOf(o.id))
      if (answer.contains(id) && answer[id].is_string() && !answer[id].get<std::string>().empty())
        names[id] = answer[id].get<std::string>();
  }
  return names;
}

std::string RuleChatClient::Complete(const std::vector<ChatMessage>& messages) const {
  for (const ChatMessage& m : messages) {
    if (m.role != "user") continue;
    const nlohmann::json q = TryParseJson(m.content).value_or(nullptr);
    if (!q.is_object() || !q.contains("object") || !q.contains("elements")) continue;
    const std::string label = q["object"].value("label", "");
    nlohmann::json answer = nlohmann::json::object();
    for (const auto& e : q["elements"]) {
      const auto a = FindAffordance(e.value("affordance", ""));
      answer[e.value("id", "")] = a ? RuleElementName(label, *a) : "element";
    }
    return DumpJson(answer);
  }
  return "{}";
}

}  // namespace fungraph::graph
