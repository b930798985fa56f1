#include "fungraph/query/llm_grounder.h"

#include <algorithm>
#include <cstdlib>
#include <regex>
#include <set>

#include "fungraph/core/error.h"
#include "fungraph/core/json_parse.h"
#include "fungraph/io/graph_json.h"

namespace fungraph::query {
namespace {

constexpr const char* kSystemPrompt =
    "You ground household tasks in a 3D scene graph. The graph is JSON: objects with id, label, "
    "center and extent in metres (z is up), relations to other objects, and parts: functional "
    "elements (handles, knobs, buttons, switches, pedals, sockets) with id, label, affordance "
    "(rotate, key_press, tip_push, hook_pull, pinch_pull, hook_turn, foot_push, plug_in, unplug), "
    "center and extent. Given a task, answer with the ids of the functional element(s) an agent "
    "must interact with to accomplish it; several when the task needs several. Reply with only a "
    "JSON object: {\"node_ids\": [\"F1\"], \"explanation\": \"one sentence\", \"confidence\": 0.8}";

// answer_kind "objects" (the ConceptGraphs-style baseline): the model names object nodes.
constexpr const char* kSystemPromptObjects =
    "You ground household tasks in a 3D scene graph. The graph is JSON: objects with id, label, "
    "center and extent in metres (z is up) and relations to other objects. Given a task, answer "
    "with the id of the object an agent must interact with to accomplish it; several when the "
    "task needs several. Reply with only a JSON object: {\"node_ids\": [\"O1\"], "
    "\"explanation\": \"one sentence\", \"confidence\": 0.8}";

std::string EnvOr(const char* name, const std::string& fallback) {
  const char* v = std::getenv(name);
  return v && *v ? std::string(v) : fallback;
}

// The first balanced {...} in `text` that parses as a JSON object, or null.
nlohmann::json FirstJsonObject(const std::string& text) {
  for (size_t start = text.find('{'); start != std::string::npos;
       start = text.find('{', start + 1)) {
    int depth = 0;
    bool in_string = false, escape = false;
    for (size_t i = start; i < text.size(); ++i) {
      const char c = text[i];
      if (in_string) {
        if (escape)
          escape = false;
        else if (c == '\\')
          escape = true;
        else if (c == '"')
          in_string = false;
        continue;
      }
      if (c == '"')
        in_string = true;
      else if (c == '{')
        ++depth;
      else if (c == '}' && --depth == 0) {
        const auto j = TryParseJson(text.substr(start, i - start + 1));
        if (j && j->is_object()) return *j;
        break;
      }
    }
  }
  return nullptr;
}

}  // namespace

LlmEndpoint ResolveLlmEndpoint(const QueryOptions& options) {
  LlmEndpoint e;
  std::string base = options.llm_url.empty() ? EnvOr("FUNGRAPH_LLM_URL", "http://127.0.0.1:8000")
                                             : options.llm_url;
  while (!base.empty() && base.back() == '/') base.pop_back();
  // Accept the server root, ".../v1" or the full endpoint.
  const std::string endpoint = "/chat/completions";
  if (base.size() >= endpoint.size() &&
      base.compare(base.size() - endpoint.size(), endpoint.size(), endpoint) == 0)
    e.url = base;
  else if (base.size() >= 3 && base.compare(base.size() - 3, 3, "/v1") == 0)
    e.url = base + endpoint;
  else
    e.url = base + "/v1" + endpoint;
  ParseHttpUrl(e.url);  // reject https and malformed URLs at construction
  e.model = options.llm_model.empty() ? EnvOr("FUNGRAPH_LLM_MODEL", "gpt-4o") : options.llm_model;
  if (!options.llm_api_key_env.empty()) e.api_key = EnvOr(options.llm_api_key_env.c_str(), "");
  return e;
}

nlohmann::json BuildChatRequest(const SceneGraph& graph, const std::string& task,
                                const std::string& model, const QueryOptions& options) {
  nlohmann::json request;
  request["model"] = model;
  request["temperature"] = options.llm_temperature;
  request["max_tokens"] = options.llm_max_tokens;
  request["messages"] = nlohmann::json::array(
      {{{"role", "system"},
        {"content", options.answer_kind == kAnswerObjects ? kSystemPromptObjects : kSystemPrompt}},
       {{"role", "user"},
        {"content",
         "Scene graph:\n" + DumpJson(io::CompactGraphJson(graph)) + "\n\nTask: " + task}}});
  return request;
}

LlmReply ParseChatResponse(const std::string& body, const std::string& source) {
  const nlohmann::json j = TryParseJson(body).value_or(nullptr);
  if (!j.is_object())
    ThrowBadInput(source, "LLM response is not JSON", body.substr(0, 200),
                  "expected an OpenAI chat-completions response");
  if (!j.contains("choices") || !j["choices"].is_array() || j["choices"].empty() ||
      !j["choices"][0].is_object() || !j["choices"][0].contains("message") ||
      !j["choices"][0]["message"].contains("content") ||
      !j["choices"][0]["message"]["content"].is_string())
    ThrowBadInput(source, "LLM response has no choices[0].message.content string",
                  body.substr(0, 200), "expected an OpenAI chat-completions response");
  const std::string content = j["choices"][0]["message"]["content"].get<std::string>();
  LlmReply reply;
  std::set<std::string> seen;
  auto add = [&](const std::string& id) {
    if (seen.insert(id).second) reply.node_ids.push_back(id);
  };
  const nlohmann::json answer = FirstJsonObject(content);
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

LlmGrounder::LlmGrounder(QueryOptions options)
    : options_(std::move(options)), endpoint_(ResolveLlmEndpoint(options_)) {
  QueryOptions::Table().Validate(options_, "LLM grounder options");
}

GroundingAnswer LlmGrounder::Ground(const SceneGraph& graph, const TaskQuery& query) {
  GroundingAnswer answer;
  answer.desc_id = query.desc_id;
  answer.description = query.description;
  HttpRequest request;
  request.headers["Content-Type"] = "application/json";
  request.headers["Accept"] = "application/json";
  if (!endpoint_.api_key.empty()) request.headers["Authorization"] = "Bearer " + endpoint_.api_key;
  request.body = DumpJson(BuildChatRequest(graph, query.description, endpoint_.model, options_));
  const HttpResponse response =
      HttpSend(ParseHttpUrl(endpoint_.url), request, options_.llm_timeout_s);
  if (response.status < 200 || response.status > 299)
    ThrowBadInput(endpoint_.url, "LLM server answered HTTP " + std::to_string(response.status),
                  response.body.substr(0, 300),
                  "check query.llm_model and the API key variable " + options_.llm_api_key_env);
  const LlmReply reply = ParseChatResponse(response.body, endpoint_.url);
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
  std::string why = "llm " + endpoint_.model + ": " + reply.explanation;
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
