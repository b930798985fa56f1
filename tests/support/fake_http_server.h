#pragma once
// A tiny HTTP server on 127.0.0.1 for testing the LLM client without a network (any test module).
// It answers the given canned replies in order, one connection each, records the raw requests, and
// stops by itself after its lifetime (or when destroyed), so a broken test cannot hang.

#include <atomic>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace fungraph::testing {

class FakeHttpServer {
 public:
  struct Reply {
    std::string raw;     // bytes sent back verbatim
    double delay_s = 0;  // wait before answering (timeout tests)
  };
  explicit FakeHttpServer(std::vector<Reply> replies, double lifetime_s = 10);
  ~FakeHttpServer();
  FakeHttpServer(const FakeHttpServer&) = delete;
  FakeHttpServer& operator=(const FakeHttpServer&) = delete;

  int port() const { return port_; }
  std::string url() const { return "http://127.0.0.1:" + std::to_string(port_); }
  std::vector<std::string> requests() const;

  // "HTTP/1.1 <status> X\r\nContent-Type: application/json\r\nContent-Length: n\r\n\r\n<body>"
  static std::string JsonReply(int status, const std::string& body);
  // The same body in two chunks.
  static std::string ChunkedReply(int status, const std::string& body);
  // A chat-completions body whose message content is `content`, with a usage block when the
  // token counts are given.
  static std::string ChatBody(const std::string& content, int prompt_tokens = -1,
                              int completion_tokens = -1);
  // JsonReply with extra header lines ("Retry-After: 1").
  static std::string JsonReplyWithHeaders(int status, const std::string& headers,
                                          const std::string& body);

 private:
  void Serve(double lifetime_s);

  int listen_fd_ = -1;
  int port_ = 0;
  std::vector<Reply> replies_;
  std::atomic<bool> stop_{false};
  mutable std::mutex mutex_;
  std::vector<std::string> requests_;
  std::thread thread_;
};

// A loopback port nobody listens on (bound, noted and closed): for "unreachable server" tests.
int UnusedLoopbackPort();

}  // namespace fungraph::testing
