// The model path through the executables against a local fake server (no network): fungraph-build
// --namer vlm, its relations.use_vlm vote and fungraph-query --grounder llm fill a response cache;
// the reruns with the server gone and --llm-offline give byte-identical graphs and answers.

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "support/fake_http_server.h"
#include "support/test_support.h"

namespace fungraph {
namespace {

namespace fs = std::filesystem;
using testing::FakeHttpServer;

int RunTool(const std::string& command) {
  const int status = std::system(("NO_PROXY=127.0.0.1 " + command + " --log-level warn").c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::vector<FakeHttpServer::Reply> Replies(const std::string& content, size_t n) {
  return std::vector<FakeHttpServer::Reply>(
      n, {FakeHttpServer::JsonReply(200, FakeHttpServer::ChatBody(content, 900, 8))});
}

TEST(LlmPath, BuildAndQueryRerunFromTheCacheWithoutAServer) {
  testing::TempDir dir;
  const std::string bin = (testing::BinaryDir() / "bin").string();
  const fs::path scenes = dir / "scenes", cache = dir / "cache";
  ASSERT_EQ(RunTool(bin + "/fungraph-synth --out " + scenes.string() +
                    " --preset kitchen --seed 3 --frames 30 --videos 1 --size 320x240"),
            0);
  const std::string build = bin + "/fungraph-build --scene " + (scenes / "900001").string() +
                            " --detector oracle --namer vlm --llm-cache " + cache.string();
  size_t named = 0;
  {
    // Group requests ("GPT-Context") read the numbers, single-element ones the name.
    FakeHttpServer server(
        Replies("{\"name\": \"test handle\", \"1\": \"test handle\", \"2\": \"test knob\"}", 200),
        60);
    ASSERT_EQ(RunTool(build + " --out " + (dir / "g1").string() + " --llm-url " + server.url()), 0);
    named = server.requests().size();
    ASSERT_GT(named, 0u);
    EXPECT_NE(server.requests()[0].find("data:image/jpeg;base64,"), std::string::npos);
  }
  const fs::path g1 = dir / "g1/900001", g2 = dir / "g2/900001";
  EXPECT_NE(testing::ReadText(g1 / "graph.json").find("test handle"), std::string::npos);
  const auto usage = nlohmann::json::parse(testing::ReadText(g1 / "llm_usage.json"));
  EXPECT_EQ(usage["requests"], named);
  EXPECT_EQ(usage["prompt_tokens"], 900 * named);
  // No server now: the cache answers everything, byte for byte.
  ASSERT_EQ(RunTool(build + " --out " + (dir / "g2").string() +
                    " --llm-offline --llm-url http://127.0.0.1:9"),
            0);
  EXPECT_EQ(testing::ReadText(g1 / "graph.json"), testing::ReadText(g2 / "graph.json"));
  EXPECT_EQ(nlohmann::json::parse(testing::ReadText(g2 / "llm_usage.json"))["cache_hits"], named);

  const std::string query = bin + "/fungraph-query --graph " + (g1 / "graph.json").string() +
                            " --task 'Open the fridge' --grounder llm --llm-cache " +
                            cache.string();
  {
    FakeHttpServer server(Replies("{\"node_ids\": [\"F1\"], \"confidence\": 0.7}", 1));
    ASSERT_EQ(
        RunTool(query + " --out " + (dir / "q1/a.json").string() + " --llm-url " + server.url()),
        0);
    EXPECT_EQ(server.requests().size(), 1u);
  }
  ASSERT_EQ(RunTool(query + " --out " + (dir / "q2/a.json").string() + " --llm-offline"), 0);
  EXPECT_EQ(testing::ReadText(dir / "q1/a.json"), testing::ReadText(dir / "q2/a.json"));
  EXPECT_TRUE(fs::exists(dir / "q2/a.llm_usage.json"));  // <stem>.llm_usage.json
  EXPECT_TRUE(fs::exists(dir / "q2/a.config_used.json"));
  // A task the cache has never seen, offline: exit 4.
  EXPECT_EQ(RunTool(bin + "/fungraph-query --graph " + (g1 / "graph.json").string() +
                    " --task 'Turn on the light' --grounder llm --llm-offline --llm-cache " +
                    cache.string() + " --out " + (dir / "q3/a.json").string() + " 2>/dev/null"),
            4);
  // The paper's relations by VLM vote: one request per frame showing two or more objects; the
  // votes replace the geometric relations, and the offline rerun is byte-identical.
  const std::string relations = bin + "/fungraph-build --scene " + (scenes / "900001").string() +
                                " --detector oracle --set relations.use_vlm=true --llm-cache " +
                                cache.string();
  size_t views = 0;
  {
    FakeHttpServer server(
        Replies("{\"relations\": [{\"subject\": 2, \"relation\": \"below\", \"object\": 1}]}", 200),
        60);
    ASSERT_EQ(RunTool(relations + " --out " + (dir / "r1").string() + " --llm-url " + server.url()),
              0);
    views = server.requests().size();
    ASSERT_GT(views, 0u);
    EXPECT_LE(views, 30u);
    EXPECT_NE(server.requests()[0].find("Numbered boxes mark objects"), std::string::npos);
  }
  const auto graph = nlohmann::json::parse(testing::ReadText(dir / "r1/900001/graph.json"));
  size_t spatial = 0;
  for (const auto& link : graph["links"]) {
    if (link["relation"] == "has_part") continue;
    ++spatial;
    EXPECT_EQ(link["relation"], "above") << link.dump();  // "2 below 1" is "1 above 2"
  }
  EXPECT_GT(spatial, 0u);
  ASSERT_EQ(RunTool(relations + " --out " + (dir / "r2").string() + " --llm-offline"), 0);
  EXPECT_EQ(testing::ReadText(dir / "r1/900001/graph.json"),
            testing::ReadText(dir / "r2/900001/graph.json"));
  EXPECT_EQ(
      nlohmann::json::parse(testing::ReadText(dir / "r2/900001/llm_usage.json"))["cache_hits"],
      views);
}

}  // namespace
}  // namespace fungraph
