#pragma once
// A minimal blocking HTTP/1.1 client over POSIX sockets, enough for an OpenAI-compatible
// chat-completions endpoint on a local or proxied server (vLLM, llama.cpp server, Ollama,
// LiteLLM). Plain http only: TLS is out of scope (run an http proxy for https endpoints).
// Each request opens one connection ("Connection: close"); the whole exchange (connect, send,
// receive) must finish within the timeout.

#include <map>
#include <string>

namespace fungraph::query {

struct HttpUrl {
  std::string host;
  int port = 80;
  std::string path = "/";  // starts with '/'
};

// Parses "http://host[:port][/path]". Throws a kConfig Error naming the URL for any other scheme
// (https included), an empty host or a bad port.
HttpUrl ParseHttpUrl(const std::string& url);

struct HttpResponse {
  int status = 0;
  std::map<std::string, std::string> headers;  // names lowercased
  std::string body;                            // de-chunked
};

struct HttpRequest {
  std::string method = "POST";
  std::map<std::string, std::string> headers;  // Host, Content-Length and Connection are added
  std::string body;
};

// Sends `request` to `url` and reads the whole response. Throws a kMissingInput Error naming
// the URL when the server cannot be reached or does not answer within `timeout_s`, and a
// kBadInput Error when the response is not valid HTTP. Any status code is returned as is.
HttpResponse HttpSend(const HttpUrl& url, const HttpRequest& request, double timeout_s);

// Parses a complete raw HTTP response (status line, headers, body with Content-Length, chunked
// encoding or read-to-close). Throws kBadInput naming `source` on malformed input.
HttpResponse ParseHttpResponse(const std::string& raw, const std::string& source);

}  // namespace fungraph::query
