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
}  // namespace gist
