#include "fungraph/llm/http_transport.h"

#include <curl/curl.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <memory>
#include <mutex>
#include <thread>

#include "fungraph/core/error.h"
#include "fungraph/core/logging.h"
#include "fungraph/core/random.h"

namespace fungraph::llm {
namespace {

void InitCurlOnce() {
  static std::once_flag once;
  std::call_once(once, [] { curl_global_init(CURL_GLOBAL_DEFAULT); });
}

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

std::string Trim(const std::string& s) {
  const size_t b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t\r\n") - b + 1);
}

size_t AppendBody(char* data, size_t size, size_t n, void* user) {
  static_cast<std::string*>(user)->append(data, size * n);
  return size * n;
}

// A new status line (after a redirect or "100 Continue") starts a new header set.
size_t AppendHeader(char* data, size_t size, size_t n, void* user) {
  auto* headers = static_cast<std::map<std::string, std::string>*>(user);
  const std::string line(data, size * n);
  if (line.rfind("HTTP/", 0) == 0) {
    headers->clear();
  } else if (const size_t colon = line.find(':'); colon != std::string::npos) {
    (*headers)[Lower(Trim(line.substr(0, colon)))] = Trim(line.substr(colon + 1));
  }
  return size * n;
}

// Failures after the connection was made, where the server may do better on a second try.
bool IsRetryableCurlError(CURLcode code) {
  return code == CURLE_GOT_NOTHING || code == CURLE_RECV_ERROR || code == CURLE_SEND_ERROR ||
         code == CURLE_PARTIAL_FILE;
}

struct CurlHandle {
  CURL* curl = curl_easy_init();
  curl_slist* headers = nullptr;
  ~CurlHandle() {
    curl_slist_free_all(headers);
    curl_easy_cleanup(curl);
  }
};

long Milliseconds(double s) { return static_cast<long>(std::ceil(s * 1000.0)); }

}  // namespace

std::optional<double> ParseRetryAfter(const std::string& value) {
  const std::string v = Trim(value);
  if (v.empty()) return std::nullopt;
  if (std::all_of(v.begin(), v.end(), [](unsigned char c) { return std::isdigit(c); }))
    return v.size() > 9 ? 1e9 : std::stod(v);
  const time_t when = curl_getdate(v.c_str(), nullptr);  // an HTTP-date
  if (when < 0) return std::nullopt;
  return std::max(0.0, std::difftime(when, std::time(nullptr)));
}

double RetryDelaySeconds(const TransportOptions& options, int retry,
                         std::optional<double> retry_after_s) {
  Rng rng(options.jitter_seed, static_cast<uint64_t>(retry));
  double delay = options.backoff_s * std::ldexp(1.0, std::min(retry, 30)) * rng.Uniform(0.5, 1.0);
  if (retry_after_s) delay = std::max(delay, *retry_after_s);
  return std::min(delay, options.backoff_max_s);
}

bool IsRetryableStatus(int status) { return status == 429 || (status >= 500 && status <= 599); }

struct HttpTransport::Attempt {
  CURLcode code = CURLE_OK;
  std::string curl_error;
  HttpResponse response;
};

HttpTransport::HttpTransport(TransportOptions options)
    : options_(std::move(options)),
      sleep_([](double s) { std::this_thread::sleep_for(std::chrono::duration<double>(s)); }) {
  InitCurlOnce();
}

void HttpTransport::SpendBudget(const std::string& url) {
  if (options_.max_requests > 0 && attempts_ >= options_.max_requests)
    ThrowConfig("llm.max_requests", "LLM request budget spent before a request to " + url,
                std::to_string(options_.max_requests),
                "raise llm.max_requests (0 = no limit) or answer from a cache (--llm-cache)");
  ++attempts_;
}

HttpTransport::Attempt HttpTransport::SendOnce(const std::string& url,
                                               const std::vector<std::string>& headers,
                                               const std::string& body) {
  CurlHandle h;
  if (!h.curl) throw Error(ErrorKind::kMissingInput, url, "cannot initialise libcurl");
  Attempt a;
  char error_buffer[CURL_ERROR_SIZE] = {0};
  for (const auto& header : headers) h.headers = curl_slist_append(h.headers, header.c_str());
  // libcurl would otherwise wait for "100 Continue" before sending a large (image) body.
  h.headers = curl_slist_append(h.headers, "Expect:");
  curl_easy_setopt(h.curl, CURLOPT_URL, url.c_str());
  curl_easy_setopt(h.curl, CURLOPT_PROTOCOLS_STR, "http,https");
  curl_easy_setopt(h.curl, CURLOPT_NOSIGNAL, 1L);  // threads: no SIGALRM for DNS timeouts
  curl_easy_setopt(h.curl, CURLOPT_HTTPHEADER, h.headers);
  curl_easy_setopt(h.curl, CURLOPT_POST, 1L);
  curl_easy_setopt(h.curl, CURLOPT_POSTFIELDS, body.data());
  curl_easy_setopt(h.curl, CURLOPT_POSTFIELDSIZE_LARGE, static_cast<curl_off_t>(body.size()));
  curl_easy_setopt(h.curl, CURLOPT_CONNECTTIMEOUT_MS, Milliseconds(options_.connect_timeout_s));
  curl_easy_setopt(h.curl, CURLOPT_TIMEOUT_MS, Milliseconds(options_.total_timeout_s));
  curl_easy_setopt(h.curl, CURLOPT_ACCEPT_ENCODING, "");  // whatever libcurl can decode
  if (!options_.ca_bundle.empty())
    curl_easy_setopt(h.curl, CURLOPT_CAINFO, options_.ca_bundle.c_str());
  curl_easy_setopt(h.curl, CURLOPT_ERRORBUFFER, error_buffer);
  curl_easy_setopt(h.curl, CURLOPT_WRITEFUNCTION, AppendBody);
  curl_easy_setopt(h.curl, CURLOPT_WRITEDATA, &a.response.body);
  curl_easy_setopt(h.curl, CURLOPT_HEADERFUNCTION, AppendHeader);
  curl_easy_setopt(h.curl, CURLOPT_HEADERDATA, &a.response.headers);
  a.code = curl_easy_perform(h.curl);
  a.curl_error = error_buffer[0] ? error_buffer : curl_easy_strerror(a.code);
  long status = 0;
  curl_easy_getinfo(h.curl, CURLINFO_RESPONSE_CODE, &status);
  a.response.status = static_cast<int>(status);
  return a;
}

HttpResponse HttpTransport::Post(const std::string& url, const std::vector<std::string>& headers,
                                 const std::string& body) {
  if (url.rfind("http://", 0) != 0 && url.rfind("https://", 0) != 0)
    ThrowConfig("llm.url", "not an http:// or https:// URL", url,
                "e.g. https://api.openai.com/v1 or http://127.0.0.1:8000");
  for (int retry = 0;; ++retry) {
    SpendBudget(url);
    const Attempt a = SendOnce(url, headers, body);
    const bool last = retry >= options_.max_retries;
    std::optional<double> retry_after;
    if (a.code == CURLE_OK) {
      if (!IsRetryableStatus(a.response.status) || last) return a.response;
      if (const auto it = a.response.headers.find("retry-after"); it != a.response.headers.end())
        retry_after = ParseRetryAfter(it->second);
      LogWarn("LLM server ", url, " answered HTTP ", a.response.status, "; retrying");
    } else if (a.code == CURLE_OPERATION_TIMEDOUT) {
      throw Error(ErrorKind::kMissingInput, url,
                  "no complete response within the time limit: " + a.curl_error,
                  std::to_string(options_.total_timeout_s) + " s",
                  "raise llm.timeout_s, or check that the server is up");
    } else if (!IsRetryableCurlError(a.code) || last) {
      throw Error(ErrorKind::kMissingInput, url,
                  "cannot connect to the LLM server: " + a.curl_error, {},
                  "is the server running at this address (llm.url), and for https is its "
                  "certificate trusted (llm.ca_bundle)?");
    } else {
      LogWarn("LLM request to ", url, " failed (", a.curl_error, "); retrying");
    }
    ++retries_;
    sleep_(RetryDelaySeconds(options_, retry, retry_after));
  }
}

}  // namespace fungraph::llm
