#include <gtest/gtest.h>

#include "core/error.h"
#include "io/json.h"

namespace jr {
namespace {

Json Defaults() {
  return Json::parse(R"({"registration": {"inlier_ratio": 0.4, "min_matches": 10, "mode": "ransac"},
                         "ba": {"enabled": true, "list": [1, 2]}})");
}

TEST(Config, MergeStrictAcceptsKnownKeysAndIntegersForFloats) {
  Json j = Defaults();
  MergeStrict(j, Json::parse(R"({"registration": {"inlier_ratio": 1, "mode": "x"}})"), "c.json");
  EXPECT_DOUBLE_EQ(j["registration"]["inlier_ratio"].get<double>(), 1.0);
  EXPECT_EQ(j["registration"]["mode"], "x");
  EXPECT_EQ(j["registration"]["min_matches"], 10);
}

TEST(Config, UnknownKeysAndWrongTypesAreErrorsNamingThePath) {
  Json j = Defaults();
  try {
    MergeStrict(j, Json::parse(R"({"registration": {"inlier_rato": 0.3}})"), "c.json");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("registration.inlier_rato"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(MergeStrict(j, Json::parse(R"({"registration": {"min_matches": 2.5}})"), "c"),
               Error);
  EXPECT_THROW(MergeStrict(j, Json::parse(R"({"ba": {"enabled": "yes"}})"), "c"), Error);
  EXPECT_THROW(MergeStrict(j, Json::parse(R"({"ba": 3})"), "c"), Error);
}

TEST(Config, SetOverridesParseJsonValuesOrPlainStrings) {
  Json j = Defaults();
  ApplySetOverride(j, "registration.inlier_ratio=0.55");
  ApplySetOverride(j, "registration.mode=prosac");
  ApplySetOverride(j, "ba.enabled=false");
  ApplySetOverride(j, "ba.list=[3,4,5]");
  EXPECT_DOUBLE_EQ(j["registration"]["inlier_ratio"].get<double>(), 0.55);
  EXPECT_EQ(j["registration"]["mode"], "prosac");
  EXPECT_FALSE(j["ba"]["enabled"].get<bool>());
  EXPECT_EQ(j["ba"]["list"].size(), 3u);
  EXPECT_THROW(ApplySetOverride(j, "registration.nope=1"), Error);
  EXPECT_THROW(ApplySetOverride(j, "registration.min_matches=many"), Error);
  EXPECT_THROW(ApplySetOverride(j, "novalue"), Error);
  EXPECT_THROW(ApplySetOverride(j, "=3"), Error);
  EXPECT_THROW(ApplySetOverride(j, "a..b=3"), Error);
}

// A number literal beyond double range parses as JSON syntax but nlohmann throws out_of_range
// (406) rather than parse_error; fuzz_config found it escaping as a non-jr exception
// (tests/fuzz/regressions/config/set_number_overflow_406).
TEST(Config, NumbersBeyondDoubleRangeAreErrorsNamingTheSource) {
  Json j = Defaults();
  try {
    ApplySetOverride(j, "registration.inlier_ratio=1e999");
    FAIL() << "an overflowing --set value was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("registration.inlier_ratio=1e999"), std::string::npos)
        << e.what();
  }
  try {
    ParseJsonText(R"({"registration": {"inlier_ratio": -1e400}})", "cfg.json");
    FAIL() << "an overflowing number in a file was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("cfg.json"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace jr
