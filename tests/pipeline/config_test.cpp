// The run config: defaults of every options struct, strict merging, errors that name the key.
#include "pipeline/config.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "io/json.h"
#include "support/test_util.h"

namespace jr {
namespace {

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(PipelineConfig, DefaultsRoundTrip) {
  const Json j = PipelineOptionsToJson(PipelineOptions{});
  for (const char* key : {"frontend", "registration", "mapping", "detection", "init", "ba"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_EQ(j["ba"]["mode"], "async");  // issue 6: async is the default, sync for batch scoring
  EXPECT_EQ(j["frontend"]["points"]["upsample"], true);
  EXPECT_EQ(j["registration"]["frame"]["matcher"]["method"], "approximate");
  const PipelineOptions back = PipelineOptionsFromJson(j, "test");
  EXPECT_EQ(PipelineOptionsToJson(back), j);
}

// `jointrecon batch` computes the default run command's defaults in-process instead of starting
// `run SEQ --print-config`; the two must be the same JSON, or run ids would differ between them.
TEST(PipelineConfig, InProcessDefaultsEqualPrintConfigOfTheRunCommand) {
  std::string out;
  const std::string cmd = (test::BinDir() / "jointrecon").string() +
                          " run /nonexistent-sequence --print-config 2>/dev/null";
  ASSERT_EQ(test::RunCommand(cmd, &out), 0) << out;
  EXPECT_EQ(ParseJsonText(out, "print-config"), ResolvePipelineConfig("", {}).json);
}

TEST(PipelineConfig, SetOverridesAndConfigFileMergeInOrder) {
  test::TempDir tmp;
  test::WriteFile(tmp / "c.json", R"({"ba": {"mode": "off"}, "detection": {"min_matched": 7}})");
  const ResolvedConfig rc = ResolvePipelineConfig(
      (tmp / "c.json").string(), {"detection.min_matched=9", "frontend.points.upsample=false"});
  EXPECT_EQ(rc.options.ba.mode, "off");
  EXPECT_EQ(rc.options.detection.min_matched, 9);
  EXPECT_FALSE(rc.options.frontend.points.upsample);
  EXPECT_EQ(rc.json["detection"]["min_matched"], 9);
}

// `jointrecon run --fast` and bench_pipeline's fast variant take the preset from one place; its
// assignments must resolve, and the user's own --set (applied after) must win over them.
TEST(PipelineConfig, FastPresetResolvesAndUserSetsWin) {
  const ResolvedConfig fast = ResolvePipelineConfig("", FastPresetSets());
  EXPECT_FALSE(fast.options.frontend.points.upsample);
  EXPECT_EQ(fast.options.ba.window_keyframes, 10);
  const ResolvedConfig def = ResolvePipelineConfig("", {});
  EXPECT_TRUE(def.options.frontend.points.upsample);
  EXPECT_EQ(def.options.ba.window_keyframes, 0);
  std::vector<std::string> sets = FastPresetSets();
  sets.push_back("ba.window_keyframes=0");
  EXPECT_EQ(ResolvePipelineConfig("", sets).options.ba.window_keyframes, 0);
}

// inspect and fescore take --set for the front end only.
TEST(PipelineConfig, FrontendOptionsFromSetsAcceptOnlyFrontendKeys) {
  const FrontendOptions o = ResolveFrontendOptions({"frontend.planes.debias_merge=false"});
  EXPECT_FALSE(o.planes.debias_merge);
  EXPECT_TRUE(ResolveFrontendOptions({}).planes.debias_merge);
  EXPECT_NE(ErrorOf([] { ResolveFrontendOptions({"ba.mode=off"}); }).find("ba.mode=off"),
            std::string::npos);
  EXPECT_NE(ErrorOf([] { ResolveFrontendOptions({"frontend.planes.nope=1"}); }).find("nope"),
            std::string::npos);
}

TEST(PipelineConfig, UnknownKeysWrongTypesAndBadValuesAreErrors) {
  EXPECT_NE(
      ErrorOf([] { ResolvePipelineConfig("", {"detection.no_such_key=1"}); }).find("no_such_key"),
      std::string::npos);
  EXPECT_NE(ErrorOf([] { ResolvePipelineConfig("", {"ba.mode=3"}); }), "");
  EXPECT_NE(ErrorOf([] { ResolvePipelineConfig("", {"ba.mode=sometimes"}); }).find("ba.mode"),
            std::string::npos);
  // Out-of-range values: the error names the field.
  const std::pair<std::string, std::string> bad[] = {
      {"detection.min_outlier_ratio=0", "min_outlier_ratio"},
      {"detection.min_outlier_ratio_large=1.5", "min_outlier_ratio_large"},
      {"registration.plane_hypothesis_min_lead=-1", "plane_hypothesis_min_lead"},
      {"frontend.planes.merge_normal_k_sigma=-1", "merge_normal_k_sigma"},
      {"registration.photometric_min_ncc=1.5", "photometric_min_ncc"},
      {"registration.photometric_min_inliers=2", "photometric_min_inliers"},
      {"registration.photometric.pixel_stride=0", "pixel_stride"},
      {"registration.photometric.min_pixels=1", "min_pixels"},
      {"registration.photometric.min_contrast=-1", "min_contrast"},
      {"registration.photometric.min_contrast=128", "min_contrast"}};
  for (const auto& [set, field] : bad) {
    EXPECT_NE(ErrorOf([&set] { ResolvePipelineConfig("", {set}); }).find(field), std::string::npos)
        << set;
  }
  EXPECT_NE(ErrorOf([] {
              ResolvePipelineConfig("", {"registration.frame.matcher.method=\"fast\""});
            }).find("method"),
            std::string::npos);
  EXPECT_NE(ErrorOf([] {
              ResolvePipelineConfig("/no/such/config.json", {});
            }).find("/no/such/config.json"),
            std::string::npos);
}

}  // namespace
}  // namespace jr
