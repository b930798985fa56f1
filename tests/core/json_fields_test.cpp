// Typed JSON field access: a wrong type is a clear kBadInput error, never nlohmann's type_error.
#include "fungraph/core/json_fields.h"

#include <gtest/gtest.h>

#include <functional>
#include <string>

#include "fungraph/core/error.h"

namespace fungraph {
namespace {

using nlohmann::json;

// The message of the Error `f` throws; fails when it throws nothing or something else.
std::string BadInputMessage(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kBadInput) << e.what();
    return e.what();
  }
  ADD_FAILURE() << "no error";
  return "";
}

TEST(JsonFields, RequireReturnsTypedValues) {
  const json j = json::parse(R"({"s": "x", "n": 2.5, "i": 7, "a": [1]})");
  EXPECT_EQ(RequireJsonString(j, "s", "f.json", "top"), "x");
  EXPECT_DOUBLE_EQ(RequireJsonNumber(j, "n", "f.json", "top"), 2.5);
  EXPECT_DOUBLE_EQ(RequireJsonNumber(j, "i", "f.json", "top"), 7.0);
  EXPECT_EQ(RequireJsonInt(j, "i", "f.json", "top", 0, 10), 7);
  EXPECT_EQ(RequireJsonArray(j, "a", "f.json", "top").size(), 1u);
}

TEST(JsonFields, WrongTypeNamesFilePlaceAndValue) {
  const json j = json::parse(R"({"s": 3, "t": "x", "i": 1.5, "big": 18446744073709551615})");
  const std::string m =
      BadInputMessage([&] { RequireJsonString(j, "s", "a.json", "answer 'd1'"); });
  EXPECT_NE(m.find("a.json"), std::string::npos) << m;
  EXPECT_NE(m.find("answer 'd1': 's' must be a string"), std::string::npos) << m;
  EXPECT_NE(m.find('3'), std::string::npos) << m;
  BadInputMessage([&] { RequireJsonInt(j, "i", "a.json", "top"); });
  BadInputMessage([&] { RequireJsonInt(j, "big", "a.json", "top"); });
  BadInputMessage([&] { RequireJsonNumber(j, "t", "a.json", "top"); });
  BadInputMessage([&] { RequireJsonArray(j, "s", "a.json", "top"); });
  const std::string missing = BadInputMessage([&] { RequireJsonField(j, "x", "a.json", "top"); });
  EXPECT_NE(missing.find("'x' is missing"), std::string::npos) << missing;
  BadInputMessage([&] { RequireJsonField(json::array(), "x", "a.json", "top"); });
}

TEST(JsonFields, IntegerRangeIsChecked) {
  const json j = json::parse(R"({"i": -4})");
  const std::string m = BadInputMessage([&] { RequireJsonInt(j, "i", "a.json", "top", 0, 9); });
  EXPECT_NE(m.find("out of range"), std::string::npos) << m;
  EXPECT_NE(m.find("-4"), std::string::npos) << m;
}

TEST(JsonFields, OptionalFallsBackOnlyWhenAbsent) {
  const json j = json::parse(R"({"s": "x", "b": true, "n": 1, "o": {}, "bad": [2]})");
  EXPECT_EQ(OptionalJsonString(j, "s", "d", "f", "top"), "x");
  EXPECT_EQ(OptionalJsonString(j, "absent", "d", "f", "top"), "d");
  EXPECT_TRUE(OptionalJsonBool(j, "b", false, "f", "top"));
  EXPECT_FALSE(OptionalJsonBool(j, "absent", false, "f", "top"));
  EXPECT_DOUBLE_EQ(OptionalJsonNumber(j, "absent", 0.25, "f", "top"), 0.25);
  EXPECT_EQ(OptionalJsonInt(j, "n", 9, "f", "top"), 1);
  EXPECT_TRUE(OptionalJsonArray(j, "absent", "f", "top").empty());
  EXPECT_TRUE(OptionalJsonObject(j, "o", "f", "top").empty());
  EXPECT_EQ(OptionalJsonString(json::array(), "s", "d", "f", "top"), "d");
  BadInputMessage([&] { OptionalJsonString(j, "bad", "d", "f", "top"); });
  BadInputMessage([&] { OptionalJsonBool(j, "n", false, "f", "top"); });
  BadInputMessage([&] { OptionalJsonNumber(j, "s", 0, "f", "top"); });
  BadInputMessage([&] { OptionalJsonArray(j, "s", "f", "top"); });
  BadInputMessage([&] { OptionalJsonObject(j, "bad", "f", "top"); });
}

TEST(JsonFields, HeaderCheck) {
  CheckJsonHeader(json::parse(R"({"format": "fmt", "version": 2})"), "fmt", 2, "f.json");
  const std::string wrong_format = BadInputMessage(
      [] { CheckJsonHeader(json::parse(R"({"format": 5, "version": 2})"), "fmt", 2, "f.json"); });
  EXPECT_NE(wrong_format.find("not a fmt file"), std::string::npos) << wrong_format;
  const std::string wrong_version = BadInputMessage(
      [] { CheckJsonHeader(json::parse(R"({"format": "fmt", "version": "2"})"), "fmt", 2, "f"); });
  EXPECT_NE(wrong_version.find("unsupported fmt version"), std::string::npos) << wrong_version;
  BadInputMessage([] { CheckJsonHeader(json::parse("[]"), "fmt", 2, "f"); });
  BadInputMessage([] { CheckJsonHeader(json::parse(R"({"format": "fmt"})"), "fmt", 2, "f"); });
  EXPECT_EQ(JsonFormatOf(json::parse(R"({"format": 1})")), "");
  EXPECT_EQ(JsonFormatOf(json::parse(R"({"format": "x"})")), "x");
}

}  // namespace
}  // namespace fungraph
