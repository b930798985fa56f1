#include "support/fake_http_server.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <stdexcept>

namespace fungraph::testing {
namespace {

using Clock = std::chrono::steady_clock;

// True when `raw` holds the request headers and the Content-Length bytes of body.
bool RequestComplete(const std::string& raw) {
  const size_t end = raw.find("\r\n\r\n");
  if (end == std::string::npos) return false;
  size_t length = 0;
  const size_t cl = raw.find("Content-Length: ");
  if (cl != std::string::npos && cl < end)
    length = std::strtoul(raw.c_str() + cl + 16, nullptr, 10);
  return raw.size() >= end + 4 + length;
}

}  // namespace

FakeHttpServer::FakeHttpServer(std::vector<Reply> replies, double lifetime_s)
    : replies_(std::move(replies)) {
  listen_fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
  if (listen_fd_ < 0) throw std::runtime_error("fake server: socket() failed");
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  addr.sin_port = 0;  // any free port
  if (::bind(listen_fd_, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) != 0 ||
      ::listen(listen_fd_, 8) != 0)
    throw std::runtime_error("fake server: bind/listen failed");
  socklen_t len = sizeof(addr);
  ::getsockname(listen_fd_, reinterpret_cast<sockaddr*>(&addr), &len);
  port_ = ntohs(addr.sin_port);
  thread_ = std::thread([this, lifetime_s] { Serve(lifetime_s); });
}

FakeHttpServer::~FakeHttpServer() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
  if (listen_fd_ >= 0) ::close(listen_fd_);
}

std::vector<std::string> FakeHttpServer::requests() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return requests_;
}

void FakeHttpServer::Serve(double lifetime_s) {
  const auto deadline =
      Clock::now() + std::chrono::milliseconds(static_cast<int>(lifetime_s * 1000));
  size_t served = 0;
  while (!stop_ && served < replies_.size() && Clock::now() < deadline) {
    pollfd pfd{listen_fd_, POLLIN, 0};
    if (::poll(&pfd, 1, 20) <= 0) continue;
    const int fd = ::accept(listen_fd_, nullptr, nullptr);
    if (fd < 0) continue;
    std::string raw;
    char buffer[4096];
    while (!stop_ && !RequestComplete(raw) && Clock::now() < deadline) {
      pollfd cfd{fd, POLLIN, 0};
      if (::poll(&cfd, 1, 20) <= 0) continue;
      const ssize_t n = ::recv(fd, buffer, sizeof(buffer), 0);
      if (n <= 0) break;
      raw.append(buffer, static_cast<size_t>(n));
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      requests_.push_back(raw);
    }
    const Reply& reply = replies_[served++];
    const auto answer_at =
        Clock::now() + std::chrono::milliseconds(static_cast<int>(reply.delay_s * 1000));
    while (!stop_ && Clock::now() < answer_at && Clock::now() < deadline)
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    if (!stop_ && !reply.raw.empty())
      (void)::send(fd, reply.raw.data(), reply.raw.size(), MSG_NOSIGNAL);
    ::close(fd);
  }
}

int UnusedLoopbackPort() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) throw std::runtime_error("UnusedLoopbackPort: socket() failed");
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t len = sizeof(addr);
  const bool ok = ::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) == 0 &&
                  ::getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len) == 0;
  ::close(fd);
  if (!ok) throw std::runtime_error("UnusedLoopbackPort: bind() failed");
  return ntohs(addr.sin_port);
}

std::string FakeHttpServer::JsonReply(int status, const std::string& body) {
  return "HTTP/1.1 " + std::to_string(status) + " X\r\nContent-Type: application/json\r\n" +
         "Content-Length: " + std::to_string(body.size()) + "\r\n\r\n" + body;
}

std::string FakeHttpServer::ChunkedReply(int status, const std::string& body) {
  const size_t half = body.size() / 2;
  auto hex = [](size_t n) {
    char s[32];
    std::snprintf(s, sizeof(s), "%zx", n);
    return std::string(s);
  };
  return "HTTP/1.1 " + std::to_string(status) +
         " OK\r\nTransfer-Encoding: chunked\r\nContent-Type: application/json\r\n\r\n" + hex(half) +
         "\r\n" + body.substr(0, half) + "\r\n" + hex(body.size() - half) + "\r\n" +
         body.substr(half) + "\r\n0\r\n\r\n";
}

std::string FakeHttpServer::JsonReplyWithHeaders(int status, const std::string& headers,
                                                 const std::string& body) {
  return "HTTP/1.1 " + std::to_string(status) + " X\r\nContent-Type: application/json\r\n" +
         headers + "\r\nContent-Length: " + std::to_string(body.size()) + "\r\n\r\n" + body;
}

std::string FakeHttpServer::ChatBody(const std::string& content, int prompt_tokens,
                                     int completion_tokens) {
  nlohmann::json j = {{"id", "chatcmpl-1"},
                      {"object", "chat.completion"},
                      {"choices",
                       {{{"index", 0},
                         {"message", {{"role", "assistant"}, {"content", content}}},
                         {"finish_reason", "stop"}}}}};
  if (prompt_tokens >= 0)
    j["usage"] = {{"prompt_tokens", prompt_tokens},
                  {"completion_tokens", completion_tokens},
                  {"total_tokens", prompt_tokens + completion_tokens}};
  return j.dump();
}

}  // namespace fungraph::testing
