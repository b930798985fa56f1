// The one JSON parser and its limits (docs/conventions.md, "Input limits and fuzzing").
#include "fungraph/core/json_parse.h"

#include <gtest/gtest.h>

#include <string>

namespace fungraph {
namespace {

std::string Nested(int levels) { return std::string(levels, '[') + "1" + std::string(levels, ']'); }

ErrorKind KindOf(const std::string& text, const JsonParseOptions& options = {}) {
  try {
    ParseJsonText(text, "f.json", options);
  } catch (const Error& e) {
    return e.kind();
  }
  ADD_FAILURE() << "no error for " << text.substr(0, 40);
  return ErrorKind::kUsage;
}

std::string MessageOf(const std::string& text) {
  try {
    ParseJsonText(text, "f.json");
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(JsonParse, DepthBoundIsInclusive) {
  EXPECT_NO_THROW(ParseJsonText(Nested(kMaxJsonDepth), "f.json"));
  EXPECT_NE(MessageOf(Nested(kMaxJsonDepth + 1)).find("nested deeper than 256"), std::string::npos);
  EXPECT_NE(MessageOf(Nested(100000)).find("f.json: "), std::string::npos);
  EXPECT_FALSE(TryParseJson(Nested(kMaxJsonDepth + 1)));
}

TEST(JsonParse, BracketsInStringsAndCommentsDoNotCount) {
  const std::string deep_string = "{\"a\": \"" + std::string(1000, '[') + "\\\"\"}";
  EXPECT_NO_THROW(ParseJsonText(deep_string, "f.json"));
  const std::string comment = "/* " + std::string(1000, '{') + " */ {\"a\": 1} // [[[[\n";
  EXPECT_NO_THROW(ParseJsonText(comment, "f.json", {.ignore_comments = true}));
}

TEST(JsonParse, NumbersBeyondDoubleAreBadInputNamingTheNumber) {
  EXPECT_NE(MessageOf("{\"a\": [1, 1e999]}").find("(got '1e999')"), std::string::npos);
  EXPECT_NE(MessageOf("-1e999").find("-1e999"), std::string::npos);
  EXPECT_NE(MessageOf(std::string(400, '9')).find("out of the range of a double"),
            std::string::npos);
  EXPECT_EQ(ParseJsonText("1e-999", "f.json").get<double>(), 0.0);  // underflow is fine
  EXPECT_FALSE(TryParseJson("1e999"));
}

TEST(JsonParse, ErrorKindFollowsTheCaller) {
  EXPECT_EQ(KindOf("{"), ErrorKind::kBadInput);
  EXPECT_EQ(KindOf("{", {.kind = ErrorKind::kConfig}), ErrorKind::kConfig);
  EXPECT_EQ(KindOf("1e999", {.kind = ErrorKind::kConfig}), ErrorKind::kConfig);
  EXPECT_EQ(KindOf("\"\xff\""), ErrorKind::kBadInput);  // nlohmann checks UTF-8
}

TEST(JsonParse, BriefJsonIsTheDumpCutTo80) {
  const nlohmann::json small = {{"b", {1, 2, "x"}}, {"a", nullptr}};
  EXPECT_EQ(BriefJson(small), small.dump());
  nlohmann::json big = nlohmann::json::array();
  for (int i = 0; i < 100; ++i) big.push_back({{"k", i}});
  EXPECT_EQ(BriefJson(big), big.dump().substr(0, 80) + "...");
  EXPECT_EQ(BriefJson(std::string(500, 'z')), "\"" + std::string(79, 'z') + "...");
}

TEST(JsonParse, BriefJsonOfADeepValueDoesNotRecurseDeeply) {
  nlohmann::json deep = 1;
  for (int i = 0; i < 200000; ++i) deep = nlohmann::json::array({std::move(deep)});
  EXPECT_EQ(BriefJson(deep), std::string(80, '[') + "...");
  // Taken apart one level at a time, so the test does not rely on an iterative destructor.
  while (deep.is_array()) {
    nlohmann::json inner = std::move(deep[0]);
    deep = std::move(inner);
  }
}

TEST(JsonParse, WritersReplaceInvalidUtf8) {
  const nlohmann::json j = {{"label", "door\xff"}};
  EXPECT_THROW(j.dump(), nlohmann::json::type_error);
  EXPECT_EQ(DumpJson(j), "{\"label\":\"door\xef\xbf\xbd\"}");
  EXPECT_EQ(BriefJson(j), "{\"label\":\"door\xef\xbf\xbd\"}");
}

TEST(Utf8, WellFormedOnly) {
  EXPECT_TRUE(IsValidUtf8("plain ascii"));
  EXPECT_TRUE(IsValidUtf8("caf\xc3\xa9 \xe2\x82\xac \xf0\x9f\x98\x80"));
  EXPECT_FALSE(IsValidUtf8("\xff"));
  EXPECT_FALSE(IsValidUtf8("\xc3"));              // truncated
  EXPECT_FALSE(IsValidUtf8("\xc0\xaf"));          // overlong
  EXPECT_FALSE(IsValidUtf8("\xe0\x80\xaf"));      // overlong
  EXPECT_FALSE(IsValidUtf8("\xed\xa0\x80"));      // UTF-16 surrogate
  EXPECT_FALSE(IsValidUtf8("\xf4\x90\x80\x80"));  // above U+10FFFF
  try {
    RequireUtf8("open the door\xff", "--task", "task text");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kBadInput);
    EXPECT_EQ(e.value(), "open the door\\xff");
    EXPECT_NE(std::string(e.what()).find("--task: task text is not valid UTF-8"),
              std::string::npos);
  }
}

}  // namespace
}  // namespace fungraph
