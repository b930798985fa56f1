#include "fungraph/query/llm_grounder.h"

#include <algorithm>
#include <regex>
#include <set>

#include "fungraph/core/affordance.h"
#include "fungraph/core/error.h"
#include "fungraph/core/json_parse.h"
#include "fungraph/io/graph_json.h"
#include "fungraph/llm/reply_json.h"

namespace fungraph::query {
namespace {

// The affordance names come from core's one list (their order is the class-id order, so the
// prompt bytes, and the response-cache keys made from them, stay the same).
const std::string& SystemPrompt() {
  static const std::string prompt =
      "You ground household tasks in a 3D scene graph. The graph is JSON: objects with id, label, "
      "center and extent in metres (z is up), relations to other objects, and parts: functional "
      "elements (handles, knobs, buttons, switches, pedals, sockets) with id, label, affordance "
      "(" +
      ValidAffordanceNames() +
      "), center and extent. Given a task, answer with the ids of the functional element(s) an "
      "agent must interact with to accomplish it; several when the task needs several. Reply with "
      "only a JSON object: {\"node_ids\": [\"F1\"], \"explanation\": \"one sentence\", "
      "\"confidence\": 0.8}";
  return prompt;
}

// answer_kind "objects" (the ConceptGraphs-style baseline): the model names object nodes.
constexpr const char* kSystemPromptObjects =
    "You ground household tasks in a 3D scene graph. The graph is JSON: objects with id, label, "
    "center and extent in metres (z is up) and relations to other objects. Given a task, answer "
    "with the id of the object an agent must interact with to accomplish it; several when the "
    "task needs several. Reply with only a JSON object: {\"node_ids\": [\"O1\"], "
    "\"explanation\": \"one sentence\", \"confidence\": 0.8}";

}  // namespace

llm::ChatRequest BuildChatRequest(const SceneGraph& graph, const std::string& task,
                                  const QueryOptions& options) {
  llm::ChatRequest request;
  request.temperature = options.llm_temperature;
  request.max_tokens = options.llm_max_tokens;
  request.want_json = true;
  request.messages = {
      {"system",
       options.answer_kind == kAnswerObjects ? std::string(kSystemPromptObjects) : SystemPrompt(),
       {}},
      {"user", "Scene graph:\n" + DumpJson(io::CompactGraphJson(graph)) + "\n\nTask: " + task, {}}};
  return request;
}

LlmReply ParseGroundingReply(const std::string& content) {
  LlmReply reply;
  std::set<std::string> seen;
  auto add = [&](const std::string& id) {
    if (seen.insert(id).second) reply.node_ids.push_back(id);
  };
  const nlohmann::json answer = llm::FirstJsonObject(content);
  if (answer.is_object() && answer.contains("node_ids") && answer["node_ids"].is_array()) {
    for (const auto& id : answer["node_ids"]) {
      if (id.is_string())
        add(id.get<std::string>());
      else if (id.is_number_integer())
        add("F" + std::to_string(id.get<long long>()));
    }
    if (answer.contains("explanation") && answer["explanation"].is_string())
      reply.explanation = answer["explanation"].get<std::string>();
    if (answer.contains("confidence") && answer["confidence"].is_number())
      reply.confidence = std::clamp(answer["confidence"].get<double>(), 0.0, 1.0);
    return reply;
  }
  // Prose fallback: every token that looks like a node id.
  static const std::regex kId(R"(\b[OF][0-9]+\b)");
  for (auto it = std::sregex_iterator(content.begin(), content.end(), kId);
       it != std::sregex_iterator(); ++it)
    add(it->str());
  reply.explanation = content.substr(0, 300);
  return reply;
}

LlmGrounder::LlmGrounder(QueryOptions options, llm::ChatClient& client)
    : options_(std::move(options)), client_(client) {
  QueryOptions::Table().Validate(options_, "LLM grounder options");
}

GroundingAnswer LlmGrounder::Ground(const SceneGraph& graph, const TaskQuery& query) {
  GroundingAnswer answer;
  answer.desc_id = query.desc_id;
  answer.description = query.description;
  const llm::ChatReply chat =
      client_.Complete(BuildChatRequest(graph, query.description, options_));
  const LlmReply reply = ParseGroundingReply(chat.content);
  std::vector<std::string> unknown;
  std::vector<std::string> lifted;  // objects mode: elements replaced by their parent objects
  for (const auto& id : reply.node_ids) {
    const GraphNode* n = graph.find(id);
    if (!n) {
      unknown.push_back(id);
      continue;
    }
    std::string keep = id;
    if (options_.answer_kind == kAnswerObjects && n->kind == NodeKind::kElement) {
      if (n->parent_id.empty() || !graph.has(n->parent_id)) {
        unknown.push_back(id + " (element without parent object)");
        continue;
      }
      keep = n->parent_id;
      lifted.push_back(id + "->" + keep);
    }
    if (std::find(answer.node_ids.begin(), answer.node_ids.end(), keep) == answer.node_ids.end())
      answer.node_ids.push_back(keep);
  }
  std::string why = "llm: " + reply.explanation;
  if (!unknown.empty()) {
    why += " [dropped ids not in the graph:";
    for (const auto& id : unknown) why += " " + id;
    why += "]";
  }
  if (!lifted.empty()) {
    why += " [elements answered by their objects:";
    for (const auto& l : lifted) why += " " + l;
    why += "]";
  }
  if (answer.node_ids.empty()) why += " [no valid node id]";
  answer.explanation = why;
  if (!answer.node_ids.empty()) {
    const double stated = reply.confidence >= 0 ? reply.confidence : 1.0;
    // Invented ids lower our trust in the rest of the answer.
    const double valid_share = static_cast<double>(reply.node_ids.size() - unknown.size()) /
                               static_cast<double>(reply.node_ids.size());
    answer.confidence = stated * valid_share;
  }
  ClassifyNodeIds(graph, answer);
  return answer;
}

}  // namespace fungraph::query
