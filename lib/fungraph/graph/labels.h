#pragma once
// Context-based label refinement (paper Sec. III-C): each functional element gets a concrete name
// from its parent object and affordance ("freezer handle", "oven knob", "light switch").
//   RuleElementNamer  - deterministic rule set, the default (no model needed).
//   ChatElementNamer  - asks a chat model (the paper uses GPT-4o, a VLM) through ChatClient with
//                       the parent label and its elements; answers that do not parse, or that
//                       name unknown ids, fall back to the rules for those elements.
// ChatClient is an interface only: an OpenAI-compatible chat-completions transport is NOT built in
// (no network here). ChatCompletionsRequest()/ParseChatCompletionsResponse() give the exact
// request body and response parsing such a transport needs; RuleChatClient is a deterministic
// offline client that answers the namer's prompt with the rule set (for tests and demos).

#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "fungraph/core/scene_graph.h"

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

struct ChatMessage {
  std::string role;  // "system" | "user" | "assistant"
  std::string content;
};

class ChatClient {
 public:
  virtual ~ChatClient() = default;
  // The assistant's reply text. Throws fungraph::Error on transport failure.
  virtual std::string Complete(const std::vector<ChatMessage>& messages) const = 0;
};

// Body of POST {base_url}/chat/completions (OpenAI-compatible), temperature 0 for repeatability.
nlohmann::json ChatCompletionsRequest(const std::string& model,
                                      const std::vector<ChatMessage>& messages);
// choices[0].message.content of a chat-completions response; throws kBadInput naming `source`.
std::string ParseChatCompletionsResponse(const nlohmann::json& response, const std::string& source);

// Prompt for one object and its elements; the expected answer is a JSON object
// {"<element id>": "<name>", ...}.
std::vector<ChatMessage> ElementNamingPrompt(const SceneGraph& graph, const std::string& object_id);

class ChatElementNamer : public ElementNamer {
 public:
  ChatElementNamer(const ChatClient& client, std::string up_axis = "z")
      : client_(client), rules_(std::move(up_axis)) {}
  std::string name() const override { return "chat"; }
  std::map<std::string, std::string> Name(const SceneGraph& graph) const override;

 private:
  const ChatClient& client_;
  RuleElementNamer rules_;
};

// Offline, deterministic: reads the element ids and affordances back from ElementNamingPrompt's
// user message and answers with RuleElementName.
class RuleChatClient : public ChatClient {
 public:
  std::string Complete(const std::vector<ChatMessage>& messages) const override;
};

}  // namespace fungraph::graph
