#include "fungraph/llm/chat_client.h"

#include <openssl/evp.h>

#include <cstdlib>

#include "fungraph/core/error.h"
#include "fungraph/core/json_parse.h"
#include "fungraph/core/logging.h"
#include "fungraph/io/files.h"

namespace fungraph::llm {
namespace {

constexpr const char* kCacheFormat = "fungraph-llm-cache";

std::string EnvOr(const char* name, const std::string& fallback) {
  const char* v = std::getenv(name);
  return v && *v ? std::string(v) : fallback;
}

bool EndsWith(const std::string& s, const std::string& tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

nlohmann::json MessageJson(const ChatMessage& m) {
  if (m.images.empty()) return {{"role", m.role}, {"content", m.text}};
  nlohmann::json parts = nlohmann::json::array({{{"type", "text"}, {"text", m.text}}});
  for (const ImagePart& image : m.images)
    parts.push_back(
        {{"type", "image_url"},
         {"image_url", {{"url", "data:" + image.mime + ";base64," + Base64(image.bytes)}}}});
  return {{"role", m.role}, {"content", parts}};
}

int UsageField(const nlohmann::json& usage, const char* name) {
  return usage.is_object() && usage.contains(name) && usage[name].is_number_integer()
             ? usage[name].get<int>()
             : 0;
}

}  // namespace

const OptionTable<LlmOptions>& LlmOptions::Table() {
  using O = LlmOptions;
  static const OptionTable<O> t(
      "llm",
      {Opt("url", &O::url, "",
           "OpenAI-compatible server (http or https); empty = $FUNGRAPH_LLM_URL or "
           "http://127.0.0.1:8000"),
       Opt("model", &O::model, "", "model name; empty = $FUNGRAPH_LLM_MODEL or gpt-4o"),
       Opt("api_key_env", &O::api_key_env, "",
           "environment variable holding the API key (sent as a Bearer token, never written)"),
       Opt("timeout_s", &O::timeout_s, "s", "time limit of one request",
           AllOf({GreaterThan(0.0), InRange(0.0, 3600.0)})),
       Opt("connect_timeout_s", &O::connect_timeout_s, "s", "time limit of connecting",
           AllOf({GreaterThan(0.0), InRange(0.0, 600.0)})),
       Opt("ca_bundle", &O::ca_bundle, "", "PEM file of trusted CAs for https; empty = system"),
       Opt("max_retries", &O::max_retries, "", "retries on 429, 5xx and dropped connections",
           InRange(0, 20)),
       Opt("backoff_s", &O::backoff_s, "s", "first retry delay (doubles per retry, jittered)",
           InRange(0.0, 600.0)),
       Opt("backoff_max_s", &O::backoff_max_s, "s", "longest wait between retries",
           InRange(0.0, 3600.0)),
       Opt("retry_seed", &O::retry_seed, "", "seed of the retry jitter", AtLeast(0.0)),
       Opt("max_requests", &O::max_requests, "",
           "requests per run, retries included (0 = no limit)", InRange(0, 1e9)),
       Opt("json_mode", &O::json_mode, "",
           "ask for JSON replies (response_format json_object) where a step parses JSON"),
       Opt("cache_dir", &O::cache_dir, "", "response cache folder (--llm-cache); empty = none"),
       Opt("offline", &O::offline, "",
           "answer only from cache_dir (--llm-offline); a missing entry is an error"),
       Opt("usd_per_million_prompt_tokens", &O::usd_per_million_prompt_tokens, "USD",
           "price for the cost in the usage report", InRange(0.0, 1e6)),
       Opt("usd_per_million_completion_tokens", &O::usd_per_million_completion_tokens, "USD",
           "price for the cost in the usage report", InRange(0.0, 1e6))});
  return t;
}

nlohmann::json UsageJson(const ChatUsage& u) {
  return {{"requests", u.requests},
          {"http_attempts", u.http_attempts},
          {"cache_hits", u.cache_hits},
          {"prompt_tokens", u.prompt_tokens},
          {"completion_tokens", u.completion_tokens},
          {"cost_usd", u.cost_usd}};
}

std::string Base64(const std::string& bytes) {
  static const char* kAlphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const uint32_t v = (static_cast<uint8_t>(bytes[i]) << 16) |
                       (static_cast<uint8_t>(bytes[i + 1]) << 8) |
                       static_cast<uint8_t>(bytes[i + 2]);
    for (int shift : {18, 12, 6, 0}) out += kAlphabet[(v >> shift) & 63];
  }
  if (i < bytes.size()) {
    const bool two = i + 1 < bytes.size();
    const uint32_t v = (static_cast<uint8_t>(bytes[i]) << 16) |
                       (two ? static_cast<uint8_t>(bytes[i + 1]) << 8 : 0);
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += two ? kAlphabet[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

std::string RequestKey(const nlohmann::json& body) {
  const std::string text = DumpJson(body);
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int length = 0;
  EVP_Digest(text.data(), text.size(), digest, &length, EVP_sha256(), nullptr);
  static const char* kHex = "0123456789abcdef";
  std::string hex;
  for (unsigned int i = 0; i < length; ++i) {
    hex += kHex[digest[i] >> 4];
    hex += kHex[digest[i] & 15];
  }
  return hex;
}

nlohmann::json ChatRequestJson(const ChatRequest& request, const std::string& model,
                               bool json_mode) {
  nlohmann::json messages = nlohmann::json::array();
  for (const auto& m : request.messages) messages.push_back(MessageJson(m));
  nlohmann::json body = {{"model", model},
                         {"messages", messages},
                         {"temperature", request.temperature},
                         {"max_tokens", request.max_tokens}};
  if (request.want_json && json_mode) body["response_format"] = {{"type", "json_object"}};
  return body;
}

ChatReply ParseChatReply(const std::string& body, const std::string& source) {
  const nlohmann::json j = TryParseJson(body).value_or(nullptr);
  if (!j.is_object())
    ThrowBadInput(source, "LLM response is not JSON", body.substr(0, 200),
                  "expected an OpenAI chat-completions response");
  if (!j.contains("choices") || !j["choices"].is_array() || j["choices"].empty() ||
      !j["choices"][0].is_object() || !j["choices"][0].contains("message") ||
      !j["choices"][0]["message"].is_object() || !j["choices"][0]["message"].contains("content") ||
      !j["choices"][0]["message"]["content"].is_string())
    ThrowBadInput(source, "LLM response has no choices[0].message.content string",
                  body.substr(0, 200), "expected an OpenAI chat-completions response");
  ChatReply reply;
  reply.content = j["choices"][0]["message"]["content"].get<std::string>();
  if (j.contains("usage")) {
    reply.prompt_tokens = UsageField(j["usage"], "prompt_tokens");
    reply.completion_tokens = UsageField(j["usage"], "completion_tokens");
  }
  return reply;
}

std::string ChatCompletionsUrl(std::string base) {
  while (!base.empty() && base.back() == '/') base.pop_back();
  const std::string endpoint = "/chat/completions";
  if (EndsWith(base, endpoint)) return base;
  if (EndsWith(base, "/v1")) return base + endpoint;
  return base + "/v1" + endpoint;
}

OpenAiChatClient::OpenAiChatClient(LlmOptions options)
    : options_(std::move(options)), transport_([&] {
        LlmOptions::Table().Validate(options_, "llm options");
        TransportOptions t;
        t.connect_timeout_s = options_.connect_timeout_s;
        t.total_timeout_s = options_.timeout_s;
        t.ca_bundle = options_.ca_bundle;
        t.max_retries = options_.max_retries;
        t.backoff_s = options_.backoff_s;
        t.backoff_max_s = options_.backoff_max_s;
        t.jitter_seed = static_cast<uint64_t>(options_.retry_seed);
        t.max_requests = options_.max_requests;
        return t;
      }()) {
  if (options_.offline && options_.cache_dir.empty())
    ThrowConfig("llm.offline", "offline mode needs a response cache", "true",
                "give --llm-cache DIR (llm.cache_dir) holding the replies of an earlier run");
  if (!options_.ca_bundle.empty() && !std::filesystem::is_regular_file(options_.ca_bundle))
    ThrowConfig("llm.ca_bundle", "CA bundle file not found", options_.ca_bundle,
                "a PEM file of trusted certificates");
  url_ = ChatCompletionsUrl(
      options_.url.empty() ? EnvOr("FUNGRAPH_LLM_URL", "http://127.0.0.1:8000") : options_.url);
  if (url_.rfind("http://", 0) != 0 && url_.rfind("https://", 0) != 0)
    ThrowConfig("llm.url", "not an http:// or https:// URL", url_,
                "e.g. https://api.openai.com/v1 or http://127.0.0.1:8000");
  model_ = options_.model.empty() ? EnvOr("FUNGRAPH_LLM_MODEL", "gpt-4o") : options_.model;
  if (!options_.api_key_env.empty()) api_key_ = EnvOr(options_.api_key_env.c_str(), "");
}

std::filesystem::path OpenAiChatClient::CachePath(const std::string& key) const {
  return std::filesystem::path(options_.cache_dir) / (key + ".json");
}

ChatReply OpenAiChatClient::Complete(const ChatRequest& request) {
  const nlohmann::json body = ChatRequestJson(request, model_, options_.json_mode);
  const std::string key = options_.cache_dir.empty() ? "" : RequestKey(body);
  if (!key.empty() && std::filesystem::exists(CachePath(key))) {
    const nlohmann::json entry = io::ReadJsonFile(CachePath(key));
    if (!entry.is_object() || entry.value("format", "") != kCacheFormat ||
        !entry.contains("response") || !entry["response"].is_string())
      ThrowBadInput(CachePath(key), "not a fungraph LLM cache entry", BriefJson(entry),
                    "delete the file to ask the server again");
    ChatReply reply = ParseChatReply(entry["response"].get<std::string>(), CachePath(key).string());
    reply.from_cache = true;
    ++usage_.cache_hits;
    return reply;
  }
  if (options_.offline)
    throw Error(ErrorKind::kMissingInput, CachePath(key).string(),
                "offline (--llm-offline) and the response cache has no reply for this request",
                "model " + model_,
                "run once without --llm-offline against a server to fill --llm-cache " +
                    options_.cache_dir);
  std::vector<std::string> headers = {"Content-Type: application/json", "Accept: application/json"};
  if (!api_key_.empty()) headers.push_back("Authorization: Bearer " + api_key_);
  const int attempts_before = transport_.attempts();
  const HttpResponse response = transport_.Post(url_, headers, DumpJson(body));
  usage_.http_attempts += transport_.attempts() - attempts_before;
  if (response.status < 200 || response.status > 299)
    ThrowBadInput(url_, "LLM server answered HTTP " + std::to_string(response.status),
                  response.body.substr(0, 300),
                  "check llm.model and the API key variable " + options_.api_key_env);
  ChatReply reply = ParseChatReply(response.body, url_);
  ++usage_.requests;
  usage_.prompt_tokens += reply.prompt_tokens;
  usage_.completion_tokens += reply.completion_tokens;
  usage_.cost_usd =
      (static_cast<double>(usage_.prompt_tokens) * options_.usd_per_million_prompt_tokens +
       static_cast<double>(usage_.completion_tokens) * options_.usd_per_million_completion_tokens) /
      1e6;
  if (!key.empty()) {
    // The body as the server sent it: a rerun parses the same bytes. Headers (the key) stay out.
    std::filesystem::create_directories(options_.cache_dir);
    io::WriteJsonAtomically(
        CachePath(key),
        {{"format", kCacheFormat}, {"version", 1}, {"request", body}, {"response", response.body}});
  }
  return reply;
}

ChatUsage OpenAiChatClient::usage() const { return usage_; }

std::unique_ptr<ChatClient> MakeChatClient(const LlmOptions& options) {
  return std::make_unique<OpenAiChatClient>(options);
}

}  // namespace fungraph::llm
