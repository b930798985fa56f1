#pragma once
// The one OpenAI-compatible chat-completions client of fungraph (docs/llm.md), used by grounding
// (query/llm_grounder.h), element naming (graph/labels.h) and the relation vote. It sends text and
// image content parts (base64 PNG / JPEG), asks for JSON replies when the step wants them and the
// server offers JSON mode, counts usage and cost, and keeps a response cache on disk keyed by the
// hash of the whole request body (model, messages, images, options; never the API key), so a
// rerun answers from the cache, free and byte-identical, and --llm-offline needs no server.
//
// Configuration: the "llm" option group below; url / model empty = $FUNGRAPH_LLM_URL /
// $FUNGRAPH_LLM_MODEL, else http://127.0.0.1:8000 and gpt-4o. The key is read from the
// environment variable named by llm.api_key_env and is never logged, cached or written.

#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "fungraph/core/options.h"
#include "fungraph/llm/http_transport.h"

namespace fungraph::llm {

struct LlmOptions {
  std::string url;                             // "" = $FUNGRAPH_LLM_URL, else http://127.0.0.1:8000
  std::string model;                           // "" = $FUNGRAPH_LLM_MODEL, else gpt-4o
  std::string api_key_env = "OPENAI_API_KEY";  // name of the env var holding the key
  double timeout_s = 120;                      // one request, end to end
  double connect_timeout_s = 10;
  std::string ca_bundle;  // PEM file of trusted CAs for https; "" = the system store
  int max_retries = 4;    // on 429, 5xx and dropped connections
  double backoff_s = 1;   // first retry delay, doubled per retry, jittered
  double backoff_max_s = 60;
  int retry_seed = 1;     // seed of the jitter (deterministic delays)
  int max_requests = 0;   // requests sent per run, retries included; 0 = no limit
  bool json_mode = true;  // send response_format json_object when a step wants JSON
  std::string cache_dir;  // response cache folder; "" = no cache
  bool offline = false;   // answer only from cache_dir; a missing entry is an error
  double usd_per_million_prompt_tokens = 0;  // for the cost in the usage report
  double usd_per_million_completion_tokens = 0;
  static const OptionTable<LlmOptions>& Table();
};

struct ImagePart {
  std::string mime;   // image/png or image/jpeg
  std::string bytes;  // the encoded file
};

struct ChatMessage {
  std::string role;  // system | user | assistant
  std::string text;
  std::vector<ImagePart> images;  // sent after the text as image_url parts
};

struct ChatRequest {
  std::vector<ChatMessage> messages;
  double temperature = 0;
  int max_tokens = 512;
  bool want_json = false;  // the step parses a JSON object from the reply
};

struct ChatReply {
  std::string content;
  int prompt_tokens = 0, completion_tokens = 0;
  bool from_cache = false;
};

struct ChatUsage {
  int requests = 0;       // answered by the server
  int http_attempts = 0;  // retries included
  int cache_hits = 0;
  long long prompt_tokens = 0, completion_tokens = 0;
  double cost_usd = 0;
};
nlohmann::json UsageJson(const ChatUsage& usage);

class ChatClient {
 public:
  virtual ~ChatClient() = default;
  // Throws fungraph::Error on transport failure, a non-2xx reply or an offline cache miss.
  virtual ChatReply Complete(const ChatRequest& request) = 0;
  virtual ChatUsage usage() const { return {}; }
};

// The request body (OpenAI chat-completions); `json_mode` adds response_format json_object when
// the request wants JSON.
nlohmann::json ChatRequestJson(const ChatRequest& request, const std::string& model,
                               bool json_mode);
// choices[0].message.content and usage of a chat-completions body; throws kBadInput naming
// `source` when the body is not one.
ChatReply ParseChatReply(const std::string& body, const std::string& source);
std::string Base64(const std::string& bytes);
// Hex SHA-256 of the request body: the cache key.
std::string RequestKey(const nlohmann::json& body);

// The full chat-completions URL for a server root, ".../v1" or the endpoint itself.
std::string ChatCompletionsUrl(std::string base);

class OpenAiChatClient : public ChatClient {
 public:
  // Resolves the environment fallbacks and validates `options` (kConfig on violations).
  explicit OpenAiChatClient(LlmOptions options);
  ChatReply Complete(const ChatRequest& request) override;
  ChatUsage usage() const override;
  const std::string& url() const { return url_; }
  const std::string& model() const { return model_; }
  HttpTransport& transport() { return transport_; }

 private:
  std::filesystem::path CachePath(const std::string& key) const;

  LlmOptions options_;
  std::string url_, model_, api_key_;
  HttpTransport transport_;
  ChatUsage usage_;
};

// The OpenAI-compatible client per `options` (kConfig on invalid options).
std::unique_ptr<ChatClient> MakeChatClient(const LlmOptions& options);

}  // namespace fungraph::llm
