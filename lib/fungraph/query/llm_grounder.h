#pragma once
// The paper's grounder (Sec. IV): the compact graph JSON (io::CompactGraphJson: id, center,
// extent, label, relations, affordance) and the task go to an LLM through an OpenAI-compatible
// POST <base>/v1/chat/completions; the node ids it returns are validated against the graph.
// GPT-4o is not reachable from our machines: this is the real client, tested against a local
// fake server; point query.llm_url at any compatible server (vLLM, llama.cpp, Ollama, a proxy).
//
// Configuration: query.llm_url / query.llm_model (empty = $FUNGRAPH_LLM_URL / $FUNGRAPH_LLM_MODEL,
// else http://127.0.0.1:8000 and gpt-4o); the API key is read from the environment variable
// named by query.llm_api_key_env (default OPENAI_API_KEY) and sent as "Authorization: Bearer";
// it is never logged or written.

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "fungraph/query/grounding.h"
#include "fungraph/query/http_client.h"

namespace fungraph::query {

// The endpoint actually used after applying the environment fallbacks.
struct LlmEndpoint {
  std::string url;  // full chat-completions URL
  std::string model;
  std::string api_key;  // may be empty (local servers need none)
};
LlmEndpoint ResolveLlmEndpoint(const QueryOptions& options);

// The chat-completions request body for one task.
nlohmann::json BuildChatRequest(const SceneGraph& graph, const std::string& task,
                                const std::string& model, const QueryOptions& options);

// What the model said: node ids in its order (duplicates removed), its reason and confidence.
struct LlmReply {
  std::vector<std::string> node_ids;
  std::string explanation;
  double confidence = -1;  // -1 = not given
};
// Parses a chat-completions response body: choices[0].message.content holding a JSON object
// {"node_ids": [...], "explanation": "...", "confidence": x}, possibly inside ``` fences or
// surrounded by prose; as a fallback, ids written in prose ("F3 and F7"). Throws kBadInput
// naming `source` when the body is not a chat-completions response.
LlmReply ParseChatResponse(const std::string& body, const std::string& source);

class LlmGrounder : public Grounder {
 public:
  explicit LlmGrounder(QueryOptions options);
  std::string name() const override { return "llm"; }
  // With query.answer_kind "objects" the prompt asks for object ids, and element ids the model
  // still returns are replaced by their parent objects (named in the explanation).
  std::string answer_kind() const override { return options_.answer_kind; }
  // Throws (see HttpSend) when the server is unreachable or answers with a non-2xx status.
  // Ids the graph does not have are dropped and named in the explanation.
  GroundingAnswer Ground(const SceneGraph& graph, const TaskQuery& query) override;
  const LlmEndpoint& endpoint() const { return endpoint_; }

 private:
  QueryOptions options_;
  LlmEndpoint endpoint_;
};

}  // namespace fungraph::query
