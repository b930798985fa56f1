// The model path's transport and chat client against local servers on 127.0.0.1: an in-process
// HTTP server (support/fake_http_server.h) and, for https, tests/llm/https_server.py with a
// self-signed certificate made by `openssl req` at test time. Nothing reaches outside the machine.

#include "fungraph/llm/chat_client.h"

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <thread>

#include "fungraph/core/error.h"
#include "fungraph/core/logging.h"
#include "support/fake_http_server.h"
#include "support/test_support.h"

extern char** environ;

namespace fungraph::llm {
namespace {

using fungraph::testing::FakeHttpServer;
using fungraph::testing::ReadText;
using fungraph::testing::TempDir;
using fungraph::testing::WriteText;

// A proxy configured on the machine must not see the loopback servers.
const bool kNoProxy = [] { return ::setenv("NO_PROXY", "127.0.0.1,localhost", 1) == 0; }();

constexpr const char* kKeyEnv = "FUNGRAPH_TEST_LLM_KEY";
constexpr const char* kKey = "sk-secret-test-key-4242";

using fungraph::testing::CatchError;

LlmOptions OptionsFor(const std::string& url) {
  LlmOptions o;
  o.url = url;
  o.model = "test-model";
  o.api_key_env = kKeyEnv;
  o.timeout_s = 5;
  o.connect_timeout_s = 2;
  o.backoff_s = 0.01;
  o.backoff_max_s = 5;
  return o;
}

ChatRequest TextRequest(const std::string& text, bool want_json = false) {
  ChatRequest r;
  r.messages = {{"system", "You answer briefly.", {}}, {"user", text, {}}};
  r.want_json = want_json;
  return r;
}

std::string BodyOf(const std::string& raw_request) {
  return raw_request.substr(raw_request.find("\r\n\r\n") + 4);
}

TEST(Base64, KnownVectors) {
  EXPECT_EQ(Base64(""), "");
  EXPECT_EQ(Base64("f"), "Zg==");
  EXPECT_EQ(Base64("fo"), "Zm8=");
  EXPECT_EQ(Base64("foo"), "Zm9v");
  EXPECT_EQ(Base64("foobar"), "Zm9vYmFy");
  EXPECT_EQ(Base64(std::string("\xff\x00\x10", 3)), "/wAQ");
}

TEST(ChatCompletionsUrl, AcceptsRootV1AndEndpoint) {
  EXPECT_EQ(ChatCompletionsUrl("https://api.openai.com"),
            "https://api.openai.com/v1/chat/completions");
  EXPECT_EQ(ChatCompletionsUrl("http://h:1/v1/"), "http://h:1/v1/chat/completions");
  EXPECT_EQ(ChatCompletionsUrl("http://h:1/v1/chat/completions"), "http://h:1/v1/chat/completions");
}

TEST(Retry, RetryAfterParsesSecondsAndDates) {
  EXPECT_DOUBLE_EQ(*ParseRetryAfter("3"), 3.0);
  EXPECT_DOUBLE_EQ(*ParseRetryAfter(" 0 "), 0.0);
  EXPECT_FALSE(ParseRetryAfter("soon").has_value());
  EXPECT_FALSE(ParseRetryAfter("").has_value());
  const auto past = ParseRetryAfter("Wed, 21 Oct 2015 07:28:00 GMT");
  ASSERT_TRUE(past.has_value());
  EXPECT_DOUBLE_EQ(*past, 0.0);
}

TEST(Retry, DelaysDoubleWithSeededJitterHonourRetryAfterAndStopAtTheCap) {
  TransportOptions o;
  o.backoff_s = 1;
  o.backoff_max_s = 10;
  o.jitter_seed = 7;
  for (int r = 0; r < 3; ++r) {
    const double d = RetryDelaySeconds(o, r, std::nullopt);
    EXPECT_GE(d, 0.5 * (1 << r));
    EXPECT_LE(d, 1.0 * (1 << r));
    EXPECT_EQ(d, RetryDelaySeconds(o, r, std::nullopt));  // deterministic
  }
  TransportOptions other = o;
  other.jitter_seed = 8;
  EXPECT_NE(RetryDelaySeconds(o, 0, std::nullopt), RetryDelaySeconds(other, 0, std::nullopt));
  EXPECT_DOUBLE_EQ(RetryDelaySeconds(o, 0, 4.0), 4.0);             // Retry-After wins when longer
  EXPECT_DOUBLE_EQ(RetryDelaySeconds(o, 10, std::nullopt), 10.0);  // capped
  EXPECT_DOUBLE_EQ(RetryDelaySeconds(o, 0, 300.0), 10.0);
}

TEST(ChatClient, SendsTextImagesJsonModeAndTheKeyAndCountsUsage) {
  FakeHttpServer server({{FakeHttpServer::JsonReply(
      200, FakeHttpServer::ChatBody("{\"name\": \"oven knob\"}", 1200, 30))}});
  ::setenv(kKeyEnv, kKey, 1);
  LlmOptions o = OptionsFor(server.url());
  o.usd_per_million_prompt_tokens = 2.5;
  o.usd_per_million_completion_tokens = 10;
  OpenAiChatClient client(o);
  ChatRequest r = TextRequest("Name the element in the green box.", true);
  r.messages[1].images = {{"image/png", std::string("\x89PNG\r\n\x1a\n-fake", 13)},
                          {"image/jpeg", "\xff\xd8\xff-jpeg"}};
  const ChatReply reply = client.Complete(r);
  ::unsetenv(kKeyEnv);
  EXPECT_EQ(reply.content, "{\"name\": \"oven knob\"}");
  EXPECT_EQ(reply.prompt_tokens, 1200);
  EXPECT_FALSE(reply.from_cache);
  const ChatUsage u = client.usage();
  EXPECT_EQ(u.requests, 1);
  EXPECT_EQ(u.http_attempts, 1);
  EXPECT_EQ(u.prompt_tokens, 1200);
  EXPECT_EQ(u.completion_tokens, 30);
  EXPECT_DOUBLE_EQ(u.cost_usd, (1200 * 2.5 + 30 * 10) / 1e6);

  const auto requests = server.requests();
  ASSERT_EQ(requests.size(), 1u);
  EXPECT_EQ(requests[0].rfind("POST /v1/chat/completions HTTP/1.1\r\n", 0), 0u);
  EXPECT_NE(requests[0].find(std::string("Authorization: Bearer ") + kKey), std::string::npos);
  const auto body = nlohmann::json::parse(BodyOf(requests[0]));
  EXPECT_EQ(body["model"], "test-model");
  EXPECT_EQ(body["response_format"]["type"], "json_object");
  EXPECT_EQ(body["messages"][0]["content"], "You answer briefly.");
  const auto& parts = body["messages"][1]["content"];
  ASSERT_EQ(parts.size(), 3u);
  EXPECT_EQ(parts[0]["type"], "text");
  EXPECT_EQ(parts[1]["type"], "image_url");
  EXPECT_EQ(parts[1]["image_url"]["url"],
            "data:image/png;base64," + Base64(std::string("\x89PNG\r\n\x1a\n-fake", 13)));
  EXPECT_EQ(parts[2]["image_url"]["url"].get<std::string>().rfind("data:image/jpeg;base64,", 0),
            0u);
}

TEST(ChatClient, JsonModeOffSendsNoResponseFormat) {
  FakeHttpServer server({{FakeHttpServer::JsonReply(200, FakeHttpServer::ChatBody("{}"))}});
  LlmOptions o = OptionsFor(server.url());
  o.json_mode = false;
  OpenAiChatClient client(o);
  client.Complete(TextRequest("hi", true));
  const auto body = nlohmann::json::parse(BodyOf(server.requests().at(0)));
  EXPECT_FALSE(body.contains("response_format"));
}

TEST(Transport, RetriesOn429And503HonouringRetryAfterAndADroppedConnection) {
  FakeHttpServer server(
      {{FakeHttpServer::JsonReplyWithHeaders(429, "Retry-After: 2", "{\"error\": \"rate limit\"}")},
       {FakeHttpServer::JsonReply(503, "{\"error\": \"overloaded\"}")},
       {""},  // connection closed without a reply
       {FakeHttpServer::JsonReply(200, FakeHttpServer::ChatBody("done"))}});
  LlmOptions o = OptionsFor(server.url());
  o.max_retries = 3;
  OpenAiChatClient client(o);
  std::vector<double> delays;
  client.transport().set_sleeper([&](double s) { delays.push_back(s); });
  EXPECT_EQ(client.Complete(TextRequest("hi")).content, "done");
  EXPECT_EQ(server.requests().size(), 4u);
  ASSERT_EQ(delays.size(), 3u);
  EXPECT_DOUBLE_EQ(delays[0], 2.0);  // the server's Retry-After
  EXPECT_LE(delays[1], 0.02);        // backoff_s * 2 * jitter
  EXPECT_LE(delays[2], 0.04);
  EXPECT_EQ(client.usage().http_attempts, 4);
  EXPECT_EQ(client.usage().requests, 1);
}

TEST(Transport, GivesUpAfterMaxRetriesWithTheLastStatus) {
  FakeHttpServer server({{FakeHttpServer::JsonReply(500, "{\"error\": \"boom\"}")},
                         {FakeHttpServer::JsonReply(500, "{\"error\": \"boom again\"}")}});
  LlmOptions o = OptionsFor(server.url());
  o.max_retries = 1;
  OpenAiChatClient client(o);
  client.transport().set_sleeper([](double) {});
  const Error e = CatchError([&] { client.Complete(TextRequest("hi")); });
  const std::string m = e.what();
  EXPECT_NE(m.find("HTTP 500"), std::string::npos) << m;
  EXPECT_NE(m.find("boom again"), std::string::npos) << m;
  EXPECT_EQ(e.exit_code(), ExitCode::kBadInput);
  EXPECT_EQ(server.requests().size(), 2u);
}

TEST(Transport, NotRetriedOn4xxOtherThan429) {
  FakeHttpServer server({{FakeHttpServer::JsonReply(401, "{\"error\": \"invalid api key\"}")}});
  OpenAiChatClient client(OptionsFor(server.url()));
  const Error e = CatchError([&] { client.Complete(TextRequest("hi")); });
  EXPECT_NE(std::string(e.what()).find("HTTP 401"), std::string::npos);
  EXPECT_EQ(server.requests().size(), 1u);
}

TEST(Transport, SlowReplyPastTheTimeoutIsAnError) {
  FakeHttpServer server({{FakeHttpServer::JsonReply(200, FakeHttpServer::ChatBody("late")), 3.0}});
  LlmOptions o = OptionsFor(server.url());
  o.timeout_s = 0.3;
  OpenAiChatClient client(o);
  const auto start = std::chrono::steady_clock::now();
  const Error e = CatchError([&] { client.Complete(TextRequest("hi")); });
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 2.5);
  EXPECT_NE(std::string(e.what()).find("time limit"), std::string::npos) << e.what();
  EXPECT_NE(std::string(e.what()).find(server.url()), std::string::npos) << e.what();
  EXPECT_EQ(e.exit_code(), ExitCode::kMissingInput);
}

TEST(Transport, UnreachableServerNamesTheUrl) {
  const int port = fungraph::testing::UnusedLoopbackPort();
  OpenAiChatClient client(OptionsFor("http://127.0.0.1:" + std::to_string(port)));
  const Error e = CatchError([&] { client.Complete(TextRequest("hi")); });
  EXPECT_NE(std::string(e.what()).find("127.0.0.1:" + std::to_string(port)), std::string::npos);
  EXPECT_NE(std::string(e.what()).find("cannot connect"), std::string::npos) << e.what();
  EXPECT_EQ(e.exit_code(), ExitCode::kMissingInput);
}

TEST(Transport, RequestBudgetCountsRetriesAndStopsTheRun) {
  FakeHttpServer server({{FakeHttpServer::JsonReply(503, "{}")},
                         {FakeHttpServer::JsonReply(200, FakeHttpServer::ChatBody("one"))},
                         {FakeHttpServer::JsonReply(200, FakeHttpServer::ChatBody("two"))}});
  LlmOptions o = OptionsFor(server.url());
  o.max_requests = 2;
  OpenAiChatClient client(o);
  client.transport().set_sleeper([](double) {});
  EXPECT_EQ(client.Complete(TextRequest("a")).content, "one");  // 2 attempts
  const Error e = CatchError([&] { client.Complete(TextRequest("b")); });
  EXPECT_NE(std::string(e.what()).find("llm.max_requests"), std::string::npos) << e.what();
  EXPECT_EQ(e.exit_code(), ExitCode::kBadConfig);
  EXPECT_EQ(server.requests().size(), 2u);
}

TEST(Options, InvalidValuesAndBadUrlsAreConfigErrors) {
  LlmOptions o = OptionsFor("ftp://host/");
  EXPECT_EQ(CatchError([&] { OpenAiChatClient c(o); }).exit_code(), ExitCode::kBadConfig);
  o = OptionsFor("http://127.0.0.1:1");
  o.timeout_s = 0;
  EXPECT_EQ(CatchError([&] { OpenAiChatClient c(o); }).exit_code(), ExitCode::kBadConfig);
  o = OptionsFor("http://127.0.0.1:1");
  o.offline = true;  // without a cache
  const Error e = CatchError([&] { OpenAiChatClient c(o); });
  EXPECT_NE(std::string(e.what()).find("--llm-cache"), std::string::npos) << e.what();
  o = OptionsFor("http://127.0.0.1:1");
  o.ca_bundle = "/nonexistent/ca.pem";
  EXPECT_NE(
      std::string(CatchError([&] { OpenAiChatClient c(o); }).what()).find("/nonexistent/ca.pem"),
      std::string::npos);
}

TEST(Cache, RerunIsFreeByteIdenticalAndKeyless) {
  TempDir tmp;
  const auto cache = tmp / "cache";
  ChatRequest r = TextRequest("Name it.", true);
  r.messages[1].images = {{"image/png", "png-bytes"}};
  ::setenv(kKeyEnv, kKey, 1);
  std::string first;
  {
    FakeHttpServer server({{FakeHttpServer::JsonReply(
        200, FakeHttpServer::ChatBody("{\"F1\": \"freezer handle\"}\n", 10, 5))}});
    LlmOptions o = OptionsFor(server.url());
    o.cache_dir = cache.string();
    OpenAiChatClient client(o);
    ::testing::internal::CaptureStderr();
    const LogLevel level = GetLogLevel();
    SetLogLevel(LogLevel::kDebug);
    first = client.Complete(r).content;
    SetLogLevel(level);
    const std::string log = ::testing::internal::GetCapturedStderr();
    EXPECT_EQ(log.find(kKey), std::string::npos) << log;
    EXPECT_EQ(server.requests().size(), 1u);
  }
  // The server is gone: the second run answers from the cache, without a request.
  for (const bool offline : {false, true}) {
    LlmOptions o = OptionsFor("http://127.0.0.1:9");
    o.cache_dir = cache.string();
    o.offline = offline;
    OpenAiChatClient client(o);
    const ChatReply again = client.Complete(r);
    EXPECT_EQ(again.content, first);
    EXPECT_TRUE(again.from_cache);
    EXPECT_EQ(client.usage().cache_hits, 1);
    EXPECT_EQ(client.usage().http_attempts, 0);
  }
  ::unsetenv(kKeyEnv);
  size_t entries = 0;
  for (const auto& f : std::filesystem::directory_iterator(cache)) {
    ++entries;
    EXPECT_EQ(f.path().extension(), ".json");
    EXPECT_EQ(f.path().stem().string().size(), 64u);  // hex SHA-256
    EXPECT_EQ(ReadText(f.path()).find(kKey), std::string::npos);
  }
  EXPECT_EQ(entries, 1u);
}

TEST(Cache, KeyCoversModelMessagesImagesAndOptions) {
  const ChatRequest base = TextRequest("x", true);
  const auto key = RequestKey(ChatRequestJson(base, "m", true));
  EXPECT_EQ(key, RequestKey(ChatRequestJson(base, "m", true)));
  EXPECT_NE(key, RequestKey(ChatRequestJson(base, "other-model", true)));
  EXPECT_NE(key, RequestKey(ChatRequestJson(base, "m", false)));
  ChatRequest image = base;
  image.messages[1].images = {{"image/png", "a"}};
  ChatRequest other_image = base;
  other_image.messages[1].images = {{"image/png", "b"}};
  EXPECT_NE(RequestKey(ChatRequestJson(image, "m", true)),
            RequestKey(ChatRequestJson(other_image, "m", true)));
  ChatRequest warmer = base;
  warmer.temperature = 0.5;
  EXPECT_NE(key, RequestKey(ChatRequestJson(warmer, "m", true)));
}

TEST(Cache, OfflineMissIsAMissingInputErrorNamingTheCache) {
  TempDir tmp;
  LlmOptions o = OptionsFor("http://127.0.0.1:9");
  o.cache_dir = (tmp / "cache").string();
  o.offline = true;
  OpenAiChatClient client(o);
  const Error e = CatchError([&] { client.Complete(TextRequest("never asked")); });
  const std::string m = e.what();
  EXPECT_NE(m.find("offline"), std::string::npos) << m;
  EXPECT_NE(m.find((tmp / "cache").string()), std::string::npos) << m;
  EXPECT_EQ(e.exit_code(), ExitCode::kMissingInput);
}

TEST(Cache, CorruptEntryIsBadInputNamingTheFile) {
  TempDir tmp;
  LlmOptions o = OptionsFor("http://127.0.0.1:9");
  o.cache_dir = (tmp / "cache").string();
  o.model = "m";
  const ChatRequest r = TextRequest("x");
  std::filesystem::create_directories(o.cache_dir);
  const auto path = tmp / "cache" / (RequestKey(ChatRequestJson(r, "m", o.json_mode)) + ".json");
  WriteText(path, "{\"format\": \"something else\"}");
  OpenAiChatClient client(o);
  const Error e = CatchError([&] { client.Complete(r); });
  EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
  EXPECT_EQ(e.exit_code(), ExitCode::kBadInput);
}

// https with a self-signed certificate: trusted through llm.ca_bundle, refused without it.
class HttpsServer {
 public:
  HttpsServer(const std::filesystem::path& dir, const nlohmann::json& replies) : dir_(dir) {
    const std::string cmd =
        "openssl req -x509 -newkey rsa:2048 -nodes -days 1 -subj /CN=127.0.0.1 "
        "-addext subjectAltName=IP:127.0.0.1 -keyout '" +
        (dir / "key.pem").string() + "' -out '" + (dir / "cert.pem").string() + "' >/dev/null 2>&1";
    if (std::system(cmd.c_str()) != 0) return;
    WriteText(dir / "replies.json", replies.dump());
    const std::string python =
        std::filesystem::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
    const std::string script =
        (fungraph::testing::SourceDir() / "tests/llm/https_server.py").string();
    std::vector<std::string> args = {python,        script,
                                     "--cert",      (dir / "cert.pem").string(),
                                     "--key",       (dir / "key.pem").string(),
                                     "--replies",   (dir / "replies.json").string(),
                                     "--requests",  (dir / "requests.jsonl").string(),
                                     "--port-file", (dir / "port").string()};
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    if (posix_spawnp(&pid_, argv[0], nullptr, nullptr, argv.data(), environ) != 0) pid_ = -1;
    for (int i = 0; i < 200 && pid_ > 0 && !std::filesystem::exists(dir / "port"); ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    if (std::filesystem::exists(dir / "port")) port_ = std::stoi(ReadText(dir / "port"));
  }
  ~HttpsServer() {
    if (pid_ > 0) {
      ::kill(pid_, SIGTERM);
      ::waitpid(pid_, nullptr, 0);
    }
  }
  int port() const { return port_; }
  std::string url() const { return "https://127.0.0.1:" + std::to_string(port_); }
  std::filesystem::path cert() const { return dir_ / "cert.pem"; }

 private:
  std::filesystem::path dir_;
  pid_t pid_ = -1;
  int port_ = 0;
};

TEST(Https, TrustsASelfSignedServerThroughTheCaBundleOption) {
  TempDir tmp;
  HttpsServer server(
      tmp.path(),
      nlohmann::json::array({{{"status", 200}, {"body", FakeHttpServer::ChatBody("over tls")}},
                             {{"status", 200}, {"body", FakeHttpServer::ChatBody("x")}}}));
  if (server.port() == 0) GTEST_SKIP() << "skipped: needs openssl and python3 with ssl";
  {
    LlmOptions o = OptionsFor(server.url());
    o.max_retries = 0;
    OpenAiChatClient untrusted(o);  // the system store does not know the certificate
    const Error e = CatchError([&] { untrusted.Complete(TextRequest("hi")); });
    EXPECT_NE(std::string(e.what()).find("llm.ca_bundle"), std::string::npos) << e.what();
    EXPECT_EQ(e.exit_code(), ExitCode::kMissingInput);
  }
  LlmOptions o = OptionsFor(server.url());
  o.ca_bundle = server.cert().string();
  OpenAiChatClient client(o);
  EXPECT_EQ(client.Complete(TextRequest("hi")).content, "over tls");
  const std::string requests = ReadText(tmp / "requests.jsonl");
  EXPECT_NE(requests.find("/v1/chat/completions"), std::string::npos) << requests;
  EXPECT_NE(requests.find("test-model"), std::string::npos) << requests;
}

}  // namespace
}  // namespace fungraph::llm
