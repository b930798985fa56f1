#pragma once
// The model-path flags shared by fungraph-query and fungraph-build (docs/llm.md): each one
// overrides a key of the "llm" option group, so config files and --set reach the same settings.

#include <CLI/CLI.hpp>
#include <filesystem>
#include <string>

#include "app_common.h"
#include "fungraph/core/logging.h"
#include "fungraph/io/files.h"
#include "fungraph/llm/chat_client.h"

namespace fungraph::app {

struct LlmFlags {
  std::string url, model, cache, ca_bundle;
  bool offline = false;
  int max_requests = -1;  // -1 = not given
};

inline void AddLlmFlags(CLI::App& app, LlmFlags& f) {
  app.add_option("--llm-url", f.url,
                 "OpenAI-compatible server, http or https (llm.url; default $FUNGRAPH_LLM_URL or "
                 "http://127.0.0.1:8000)");
  app.add_option("--llm-model", f.model,
                 "model name (llm.model; default $FUNGRAPH_LLM_MODEL or gpt-4o)");
  app.add_option(
      "--llm-cache", f.cache,
      "response cache folder: replies are stored by request hash and reused (llm.cache_dir)");
  app.add_flag(
      "--llm-offline", f.offline,
      "answer only from --llm-cache; a request it lacks is an error, exit 4 (llm.offline)");
  app.add_option("--llm-ca-bundle", f.ca_bundle,
                 "PEM file of CAs trusted for https (llm.ca_bundle)");
  app.add_option("--llm-max-requests", f.max_requests,
                 "requests this run may send, retries included; 0 = no limit (llm.max_requests)")
      ->check(CountIn(0, 1000000000));
}

inline void ApplyLlmFlags(Config& config, const LlmFlags& f) {
  auto set = [&](const std::string& key, const std::string& value) {
    config.AddOverrides({"llm." + key + "=" + value});
  };
  if (!f.url.empty()) set("url", f.url);
  if (!f.model.empty()) set("model", f.model);
  if (!f.cache.empty()) set("cache_dir", f.cache);
  if (!f.ca_bundle.empty()) set("ca_bundle", f.ca_bundle);
  if (f.offline) set("offline", "true");
  if (f.max_requests >= 0) set("max_requests", std::to_string(f.max_requests));
}

// Logs the run's usage and writes it to `path` (llm_usage.json) beside the outputs.
inline void ReportLlmUsage(const llm::ChatClient& client, const std::filesystem::path& path) {
  const llm::ChatUsage u = client.usage();
  LogInfo("LLM usage: ", u.requests, " request(s) answered (", u.http_attempts, " HTTP attempts), ",
          u.cache_hits, " from the cache, ", u.prompt_tokens, " prompt + ", u.completion_tokens,
          " completion tokens, $", u.cost_usd);
  io::WriteJsonAtomically(path, llm::UsageJson(u));
}

}  // namespace fungraph::app
