#include "gist/common/json_reader.h"

#include <gtest/gtest.h>

#include "gist/common/json_override.h"

namespace gist {
namespace {

struct Opts {
  double width_m = 1.0;
  int levels = 5;
  std::string name = "x";
  bool flag = false;
};

Result<Opts> Parse(const nlohmann::json& j) {
  Opts o;
  JsonReader r(j, "store");
  r.Optional("width_m", o.width_m);
  r.Optional("levels", o.levels);
  r.Optional("name", o.name);
  r.Optional("flag", o.flag);
  r.CheckRange("width_m", o.width_m, 0.5, 10);
  GIST_RETURN_IF_ERROR(r.Finish());
  return o;
}

TEST(JsonReader, KeepsDefaultsForAbsentKeys) {
  auto o = Parse(nlohmann::json::object());
  ASSERT_TRUE(o.has_value());
  EXPECT_EQ(o->width_m, 1.0);
  EXPECT_EQ(o->levels, 5);
}

TEST(JsonReader, RejectsUnknownKeyNamingIt) {
  auto o = Parse({{"widht_m", 2.0}});
  ASSERT_FALSE(o.has_value());
  EXPECT_EQ(o.error().message, "store.widht_m: unknown key");
}

TEST(JsonReader, RejectsWrongTypeNamingField) {
  auto o = Parse({{"levels", 2.5}});
  ASSERT_FALSE(o.has_value());
  EXPECT_EQ(o.error().message, "store.levels: must be an integer");
  auto s = Parse({{"name", 3}});
  ASSERT_FALSE(s.has_value());
  EXPECT_EQ(s.error().message, "store.name: must be a string");
}

TEST(JsonReader, RangeErrorNamesFieldAndValue) {
  auto o = Parse({{"width_m", -1.0}});
  ASSERT_FALSE(o.has_value());
  EXPECT_EQ(o.error().message, "store.width_m = -1: must be in [0.5, 10]");
}

TEST(JsonReader, RequiredKeyMissing) {
  nlohmann::json j = nlohmann::json::object();
  JsonReader r(j, "");
  int v = 0;
  r.Required("format_version", v);
  auto s = r.Finish();
  ASSERT_FALSE(s.has_value());
  EXPECT_EQ(s.error().message, "format_version: required key is missing");
}

TEST(JsonReader, NonObjectIsAnError) {
  nlohmann::json j = nlohmann::json::array();
  JsonReader r(j, "spec");
  EXPECT_FALSE(r.Finish().has_value());
}

TEST(ParseJson, MalformedTextNamesSourceAndLine) {
  auto j = ParseJson("{\"a\": 1,\n \"b\": }", "spec.json");
  ASSERT_FALSE(j.has_value());
  EXPECT_EQ(j.error().code, ErrorCode::kParse);
  EXPECT_NE(j.error().message.find("spec.json: malformed JSON"),
            std::string::npos);
  EXPECT_NE(j.error().message.find("line 2"), std::string::npos);
}

TEST(ReadJsonFile, MissingFileIsNotFound) {
  auto j = ReadJsonFile("/nonexistent/x.json");
  ASSERT_FALSE(j.has_value());
  EXPECT_EQ(j.error().code, ErrorCode::kNotFound);
  EXPECT_NE(j.error().message.find("/nonexistent/x.json"), std::string::npos);
}

TEST(ApplyOverride, SetsNestedValuesWithJsonTypes) {
  nlohmann::json c = {{"store", {{"area_m2", 300}}}};
  ASSERT_TRUE(ApplyOverride(c, "store.area_m2=410.5").has_value());
  ASSERT_TRUE(ApplyOverride(c, "aisles.cross_aisle=false").has_value());
  ASSERT_TRUE(ApplyOverride(c, "name=my-store").has_value());
  EXPECT_EQ(c["store"]["area_m2"], 410.5);
  EXPECT_EQ(c["aisles"]["cross_aisle"], false);
  EXPECT_EQ(c["name"], "my-store");
}

TEST(ApplyOverride, RejectsMissingEqualsAndEmptyParts) {
  nlohmann::json c = nlohmann::json::object();
  EXPECT_FALSE(ApplyOverride(c, "store.area_m2").has_value());
  EXPECT_FALSE(ApplyOverride(c, "store..x=1").has_value());
  c["name"] = "x";
  EXPECT_FALSE(ApplyOverride(c, "name.sub=1").has_value());
}

}  // namespace
TEST(JsonReader, IntegersOutOfTheFieldsRangeAreErrorsNotWrapped) {
  // 2^32 + 3 would become 3 in an int.
  auto o = Parse({{"levels", 4294967299ull}});
  ASSERT_FALSE(o.has_value());
  EXPECT_EQ(o.error().message,
            "store.levels: = 4294967299: too large for an integer here (at "
            "most 2147483647)");
  o = Parse({{"levels", -4294967299ll}});
  ASSERT_FALSE(o.has_value());
  EXPECT_NE(o.error().message.find("out of range"), std::string::npos);
  uint32_t count = 7;
  const nlohmann::json negative = {{"count", -1}};
  JsonReader r(negative, "x");
  r.Optional("count", count);
  EXPECT_EQ(r.Finish().error().message, "x.count: = -1: must not be negative");
  EXPECT_EQ(count, 7u);
}

TEST(ParseJson, ARepeatedKeyIsAnErrorNamingItsPath) {
  auto j = ParseJson(R"({"a": {"b": 1, "c": [{"d": 1, "d": 2}]}})", "f.json");
  ASSERT_FALSE(j.has_value());
  EXPECT_EQ(j.error().message,
            "f.json: the key \"a.c[].d\" appears twice in one object (one "
            "value would be lost)");
  j = ParseJson(R"({"a": 1, "a": 1})", "g.json");
  ASSERT_FALSE(j.has_value());
  EXPECT_NE(j.error().message.find("\"a\" appears twice"), std::string::npos);
  // The same key in different objects is fine.
  EXPECT_TRUE(ParseJson(R"({"a": {"x": 1}, "b": {"x": 2}, "c": [{"x": 1},
                         {"x": 2}]})",
                        "h.json")
                  .has_value());
}

TEST(ParseJson, NumbersBeyondDoubleAreMalformed) {
  auto j = ParseJson(R"({"a": 1e400})", "f.json");
  ASSERT_FALSE(j.has_value());
  EXPECT_NE(j.error().message.find("f.json: malformed JSON"),
            std::string::npos);
}

}  // namespace gist
