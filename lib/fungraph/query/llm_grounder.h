#pragma once
// The paper's grounder (Sec. IV): the compact graph JSON (io::CompactGraphJson: id, center,
// extent, label, relations, affordance) and the task go to an LLM through the chat client
// (llm/chat_client.h: OpenAI-compatible, http or https, retries, response cache); the node ids it
// returns are validated against the graph. Point llm.url at GPT-4o or any compatible server
// (vLLM, llama.cpp, Ollama, a proxy): docs/llm.md.

#include <string>
#include <vector>

#include "fungraph/llm/chat_client.h"
#include "fungraph/query/grounding.h"

namespace fungraph::query {

// The chat request for one task (the reply is parsed as JSON: JSON mode where the server has it).
llm::ChatRequest BuildChatRequest(const SceneGraph& graph, const std::string& task,
                                  const QueryOptions& options);

// What the model said: node ids in its order (duplicates removed), its reason and confidence.
struct LlmReply {
  std::vector<std::string> node_ids;
  std::string explanation;
  double confidence = -1;  // -1 = not given
};
// Parses the reply text: a JSON object {"node_ids": [...], "explanation": "...", "confidence": x},
// possibly inside ``` fences or surrounded by prose; as a fallback, ids written in prose
// ("F3 and F7").
LlmReply ParseGroundingReply(const std::string& content);

class LlmGrounder : public Grounder {
 public:
  // `client` must outlive the grounder.
  LlmGrounder(QueryOptions options, llm::ChatClient& client);
  std::string name() const override { return "llm"; }
  // With query.answer_kind "objects" the prompt asks for object ids, and element ids the model
  // still returns are replaced by their parent objects (named in the explanation).
  std::string answer_kind() const override { return options_.answer_kind; }
  // Throws (see llm::ChatClient::Complete) when no reply can be had. Ids the graph does not have
  // are dropped and named in the explanation.
  GroundingAnswer Ground(const SceneGraph& graph, const TaskQuery& query) override;

 private:
  QueryOptions options_;
  llm::ChatClient& client_;
};

}  // namespace fungraph::query
