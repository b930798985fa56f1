#include "fungraph/query/http_client.h"

#include <fcntl.h>
#include <netdb.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/types.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <memory>

#include "fungraph/core/error.h"

namespace fungraph::query {
namespace {

using Clock = std::chrono::steady_clock;

std::string Lower(std::string s) {
  for (auto& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::string Trim(const std::string& s) {
  size_t b = 0, e = s.size();
  while (b < e && std::isspace(static_cast<unsigned char>(s[b]))) ++b;
  while (e > b && std::isspace(static_cast<unsigned char>(s[e - 1]))) --e;
  return s.substr(b, e - b);
}

// Closes the socket on every exit path.
class Socket {
 public:
  explicit Socket(int fd) : fd_(fd) {}
  ~Socket() {
    if (fd_ >= 0) ::close(fd_);
  }
  Socket(const Socket&) = delete;
  Socket& operator=(const Socket&) = delete;
  int fd() const { return fd_; }

 private:
  int fd_;
};

int RemainingMs(Clock::time_point deadline) {
  const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
  return static_cast<int>(std::max<int64_t>(0, left.count()));
}

[[noreturn]] void Unreachable(const std::string& url, const std::string& what) {
  throw Error(ErrorKind::kMissingInput, url, "HTTP request failed: " + what, {},
              "is the LLM server running at this address (options query.llm_url)?");
}

// True once `buffer` holds a complete response (so we need not wait for the server to close).
bool ResponseComplete(const std::string& buffer) {
  const size_t header_end = buffer.find("\r\n\r\n");
  if (header_end == std::string::npos) return false;
  const std::string head = Lower(buffer.substr(0, header_end));
  const size_t body_start = header_end + 4;
  const size_t cl = head.find("\r\ncontent-length:");
  if (cl != std::string::npos) {
    const size_t value_start = cl + std::strlen("\r\ncontent-length:");
    const size_t value_end = head.find("\r\n", value_start);
    const std::string value = Trim(head.substr(value_start, value_end - value_start));
    char* end = nullptr;
    const unsigned long long n = std::strtoull(value.c_str(), &end, 10);
    if (end == value.c_str()) return false;
    return buffer.size() - body_start >= n;
  }
  if (head.find("transfer-encoding: chunked") != std::string::npos ||
      head.find("transfer-encoding:chunked") != std::string::npos)
    return buffer.size() >= body_start + 5 &&
           buffer.compare(buffer.size() - 5, 5, "0\r\n\r\n") == 0;
  return false;  // read until the server closes
}

}  // namespace

HttpUrl ParseHttpUrl(const std::string& url) {
  const std::string prefix = "http://";
  if (Lower(url.substr(0, prefix.size())) != prefix)
    ThrowConfig("query.llm_url", "only plain http:// URLs are supported", url,
                "run the model server locally or put an http proxy in front of an https endpoint");
  std::string rest = url.substr(prefix.size());
  HttpUrl out;
  const size_t slash = rest.find('/');
  std::string authority = slash == std::string::npos ? rest : rest.substr(0, slash);
  out.path = slash == std::string::npos ? "/" : rest.substr(slash);
  const size_t colon = authority.rfind(':');
  if (colon != std::string::npos && authority.find(']') == std::string::npos) {
    const std::string port = authority.substr(colon + 1);
    authority = authority.substr(0, colon);
    char* end = nullptr;
    const long p = std::strtol(port.c_str(), &end, 10);
    if (port.empty() || *end != '\0' || p <= 0 || p > 65535)
      ThrowConfig("query.llm_url", "bad port in URL", url, "expected http://host:port/path");
    out.port = static_cast<int>(p);
  }
  if (authority.size() > 2 && authority.front() == '[' && authority.back() == ']')
    authority = authority.substr(1, authority.size() - 2);
  if (authority.empty()) ThrowConfig("query.llm_url", "URL has no host", url);
  out.host = authority;
  return out;
}

HttpResponse ParseHttpResponse(const std::string& raw, const std::string& source) {
  const size_t header_end = raw.find("\r\n\r\n");
  if (raw.rfind("HTTP/", 0) != 0 || header_end == std::string::npos)
    ThrowBadInput(source, "not an HTTP response", raw.substr(0, 80),
                  "expected 'HTTP/1.x <status>' and headers ending with an empty line");
  HttpResponse r;
  const size_t line_end = raw.find("\r\n");
  const std::string status_line = raw.substr(0, line_end);
  const size_t sp = status_line.find(' ');
  if (sp == std::string::npos) ThrowBadInput(source, "malformed HTTP status line", status_line);
  char* end = nullptr;
  const long status = std::strtol(status_line.c_str() + sp + 1, &end, 10);
  if (end == status_line.c_str() + sp + 1 || status < 100 || status > 999)
    ThrowBadInput(source, "malformed HTTP status line", status_line);
  r.status = static_cast<int>(status);
  size_t pos = line_end + 2;
  while (pos < header_end) {
    const size_t eol = raw.find("\r\n", pos);
    const std::string line = raw.substr(pos, eol - pos);
    const size_t colon = line.find(':');
    if (colon == std::string::npos) ThrowBadInput(source, "malformed HTTP header line", line);
    r.headers[Lower(Trim(line.substr(0, colon)))] = Trim(line.substr(colon + 1));
    pos = eol + 2;
  }
  const std::string body = raw.substr(header_end + 4);
  const auto te = r.headers.find("transfer-encoding");
  if (te != r.headers.end() && Lower(te->second).find("chunked") != std::string::npos) {
    size_t p = 0;
    while (true) {
      const size_t eol = body.find("\r\n", p);
      if (eol == std::string::npos) ThrowBadInput(source, "truncated chunked HTTP body");
      const std::string size_text = body.substr(p, eol - p);
      char* e = nullptr;
      const unsigned long n = std::strtoul(size_text.c_str(), &e, 16);
      if (e == size_text.c_str()) ThrowBadInput(source, "bad HTTP chunk size", size_text);
      if (n == 0) break;
      if (eol + 2 + n > body.size()) ThrowBadInput(source, "truncated chunked HTTP body");
      r.body += body.substr(eol + 2, n);
      p = eol + 2 + n + 2;
    }
  } else if (const auto cl = r.headers.find("content-length"); cl != r.headers.end()) {
    char* e = nullptr;
    const unsigned long long n = std::strtoull(cl->second.c_str(), &e, 10);
    if (e == cl->second.c_str()) ThrowBadInput(source, "bad Content-Length", cl->second);
    if (body.size() < n)
      ThrowBadInput(source, "HTTP body shorter than its Content-Length",
                    std::to_string(body.size()) + " < " + cl->second);
    r.body = body.substr(0, n);
  } else {
    r.body = body;
  }
  return r;
}

HttpResponse HttpSend(const HttpUrl& url, const HttpRequest& request, double timeout_s) {
  const std::string where = "http://" + url.host + ":" + std::to_string(url.port) + url.path;
  const auto deadline = Clock::now() + std::chrono::milliseconds(
                                           static_cast<int64_t>(std::max(0.0, timeout_s) * 1000));

  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  addrinfo* found = nullptr;
  const int gai = ::getaddrinfo(url.host.c_str(), std::to_string(url.port).c_str(), &hints, &found);
  if (gai != 0) Unreachable(where, std::string("cannot resolve host: ") + gai_strerror(gai));
  std::unique_ptr<addrinfo, decltype(&freeaddrinfo)> addresses(found, &freeaddrinfo);

  std::unique_ptr<Socket> sock;
  std::string last_error = "no address";
  for (addrinfo* a = found; a; a = a->ai_next) {
    auto s = std::make_unique<Socket>(::socket(a->ai_family, a->ai_socktype, a->ai_protocol));
    if (s->fd() < 0) {
      last_error = std::strerror(errno);
      continue;
    }
    ::fcntl(s->fd(), F_SETFL, ::fcntl(s->fd(), F_GETFL, 0) | O_NONBLOCK);
    int rc = ::connect(s->fd(), a->ai_addr, a->ai_addrlen);
    if (rc != 0 && errno == EINPROGRESS) {
      pollfd pfd{s->fd(), POLLOUT, 0};
      rc = ::poll(&pfd, 1, RemainingMs(deadline));
      if (rc == 0)
        Unreachable(where, "connect timed out after " + std::to_string(timeout_s) + " s");
      int err = 0;
      socklen_t len = sizeof(err);
      ::getsockopt(s->fd(), SOL_SOCKET, SO_ERROR, &err, &len);
      rc = err == 0 ? 0 : -1;
      errno = err;
    }
    if (rc == 0) {
      sock = std::move(s);
      break;
    }
    last_error = std::strerror(errno);
  }
  if (!sock) Unreachable(where, "cannot connect: " + last_error);

  std::string message = request.method + " " + url.path + " HTTP/1.1\r\n";
  message += "Host: " + url.host + ":" + std::to_string(url.port) + "\r\n";
  for (const auto& [k, v] : request.headers) message += k + ": " + v + "\r\n";
  message += "Content-Length: " + std::to_string(request.body.size()) + "\r\n";
  message += "Connection: close\r\n\r\n";
  message += request.body;

  size_t sent = 0;
  while (sent < message.size()) {
    pollfd pfd{sock->fd(), POLLOUT, 0};
    const int rc = ::poll(&pfd, 1, RemainingMs(deadline));
    if (rc == 0) Unreachable(where, "timed out sending the request");
    if (rc < 0 && errno != EINTR) Unreachable(where, std::strerror(errno));
    const ssize_t n =
        ::send(sock->fd(), message.data() + sent, message.size() - sent, MSG_NOSIGNAL);
    if (n < 0) {
      if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) continue;
      Unreachable(where, std::string("send failed: ") + std::strerror(errno));
    }
    sent += static_cast<size_t>(n);
  }

  std::string raw;
  char buffer[16384];
  while (!ResponseComplete(raw)) {
    pollfd pfd{sock->fd(), POLLIN, 0};
    const int rc = ::poll(&pfd, 1, RemainingMs(deadline));
    if (rc == 0)
      Unreachable(where, "no complete response within " + std::to_string(timeout_s) + " s");
    if (rc < 0) {
      if (errno == EINTR) continue;
      Unreachable(where, std::strerror(errno));
    }
    const ssize_t n = ::recv(sock->fd(), buffer, sizeof(buffer), 0);
    if (n < 0) {
      if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) continue;
      Unreachable(where, std::string("receive failed: ") + std::strerror(errno));
    }
    if (n == 0) break;  // server closed: the response ends here
    raw.append(buffer, static_cast<size_t>(n));
  }
  if (raw.empty()) Unreachable(where, "the server closed the connection without a response");
  return ParseHttpResponse(raw, where);
}

}  // namespace fungraph::query
