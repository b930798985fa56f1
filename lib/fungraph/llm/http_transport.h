#pragma once
// The one HTTP transport of the model path (docs/llm.md): libcurl POSTs with https (system CA
// store or a CA bundle file), proxies from the environment (http_proxy, https_proxy, no_proxy, as
// libcurl reads them), connect and total timeouts, retries with exponential backoff and seeded
// jitter on 429 / 5xx / a dropped connection (honouring Retry-After), and a per-run budget of
// requests. Headers are never logged: they carry the API key.

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace fungraph::llm {

struct TransportOptions {
  double connect_timeout_s = 10;  // TCP + TLS handshake
  double total_timeout_s = 120;   // one attempt, end to end
  std::string ca_bundle;          // PEM file of trusted CAs; "" = the system store
  int max_retries = 4;            // further attempts after a retryable failure
  double backoff_s = 1;           // first retry delay; doubles per retry
  double backoff_max_s = 60;      // cap of one delay (Retry-After included)
  uint64_t jitter_seed = 1;       // delays are jittered deterministically from this seed
  int max_requests = 0;           // attempts allowed per run (all requests together); 0 = no limit
};

struct HttpResponse {
  int status = 0;
  std::map<std::string, std::string> headers;  // names lowercased, last value wins
  std::string body;
};

// Seconds from a Retry-After value: delta-seconds ("3") or an HTTP-date; nullopt when neither.
std::optional<double> ParseRetryAfter(const std::string& value);

// The wait before retry number `retry` (0-based): backoff_s * 2^retry scaled by a jitter factor
// in [0.5, 1] drawn from (jitter_seed, retry), at least `retry_after_s` when the server gave one,
// at most backoff_max_s.
double RetryDelaySeconds(const TransportOptions& options, int retry,
                         std::optional<double> retry_after_s);

bool IsRetryableStatus(int status);  // 429, 5xx

class HttpTransport {
 public:
  explicit HttpTransport(TransportOptions options);

  // POSTs `body` to `url` (http:// or https://). Retries 429 / 5xx replies and dropped
  // connections; returns the last response, whatever its status. Throws a kMissingInput Error
  // naming the URL when the server cannot be reached or does not answer in time, and a kBadConfig
  // Error when the request budget is spent or the URL is not http(s).
  HttpResponse Post(const std::string& url, const std::vector<std::string>& headers,
                    const std::string& body);

  int attempts() const { return attempts_; }  // requests sent, retries included
  int retries() const { return retries_; }
  // Replaces the sleep between retries (tests record the delays instead of waiting).
  void set_sleeper(std::function<void(double)> sleeper) { sleep_ = std::move(sleeper); }

 private:
  struct Attempt;
  Attempt SendOnce(const std::string& url, const std::vector<std::string>& headers,
                   const std::string& body);
  void SpendBudget(const std::string& url);

  TransportOptions options_;
  int attempts_ = 0;
  int retries_ = 0;
  std::function<void(double)> sleep_;
};

}  // namespace fungraph::llm
