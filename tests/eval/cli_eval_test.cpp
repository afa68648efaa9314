// `jointrecon eval` end to end: exit codes and files (skipped when the binary is not built).
#include <gtest/gtest.h>

#include "io/json.h"
#include "support/run_from_gt.h"
#include "support/test_util.h"

namespace jr {
namespace {
namespace fs = std::filesystem;

class CliEval : public ::testing::Test {
 protected:
  void SetUp() override {
    bin_ = test::BinDir() / "jointrecon";
    if (!fs::exists(bin_)) GTEST_SKIP() << "jointrecon not built at " << bin_;
    test::MakeTestSequence(tmp_ / "seq");
    test::WriteRunFromGroundTruth(tmp_ / "seq", tmp_ / "run");
  }
  int Run(const std::string& args, std::string* out) {
    return test::RunCommand(bin_.string() + " eval " + args, out);
  }
  fs::path bin_;
  test::TempDir tmp_;
};

TEST_F(CliEval, PerfectRunExitsZeroAndWritesMetrics) {
  std::string out;
  ASSERT_EQ(Run((tmp_ / "run").string() + " --gt " + (tmp_ / "seq").string(), &out), 0) << out;
  const Json m = LoadJsonFile(tmp_ / "run" / "metrics.json");
  EXPECT_LT(m["camera"]["ate_rmse_m"].get<double>(), 1e-6);
  EXPECT_EQ(m["classification"]["object_f1"].get<double>(), 1.0);
  EXPECT_EQ(m["objects"][0]["iou_mean"].get<double>(), 1.0);
  EXPECT_EQ(m["maps"][0]["contamination"].get<double>(), 0.0);
  EXPECT_TRUE(fs::exists(tmp_ / "run" / "metrics.camera.csv"));
  EXPECT_NE(out.find("ATE rmse"), std::string::npos) << out;
  ASSERT_EQ(Run((tmp_ / "run").string() + " --gt " + (tmp_ / "seq").string() +
                    " --alignment none --out " + (tmp_ / "x.json").string(),
                &out),
            0)
      << out;
  EXPECT_EQ(LoadJsonFile(tmp_ / "x.json")["camera"]["alignment"]["mode"], "none");
}

TEST_F(CliEval, UsageErrorsExitTwo) {
  std::string out;
  EXPECT_EQ(Run((tmp_ / "run").string(), &out), 2) << out;  // no --gt
  EXPECT_EQ(
      Run((tmp_ / "run").string() + " --gt " + (tmp_ / "seq").string() + " --alignment affine",
          &out),
      2)
      << out;
  EXPECT_EQ(Run("--bogus", &out), 2) << out;
}

TEST_F(CliEval, BadInputsExitOneWithAClearMessage) {
  std::string out;
  EXPECT_EQ(Run((tmp_ / "missing").string() + " --gt " + (tmp_ / "seq").string(), &out), 1);
  EXPECT_NE(out.find("does not exist"), std::string::npos) << out;
  // Checksum mismatch: a run made on another sequence.
  test::MakeTestSequence(tmp_ / "seq2",
                         {.frames = 12, .width = 160, .height = 120, .moves_from_frame = 5});
  EXPECT_EQ(Run((tmp_ / "run").string() + " --gt " + (tmp_ / "seq2").string(), &out), 1);
  EXPECT_NE(out.find("different sequence"), std::string::npos) << out;
  // Empty trajectory only: nothing to score.
  test::WriteFile(tmp_ / "empty" / "camera.txt", "");
  EXPECT_EQ(Run((tmp_ / "empty").string() + " --gt " + (tmp_ / "seq").string(), &out), 1);
  EXPECT_NE(out.find("nothing"), std::string::npos) << out;
  // Malformed labels.csv names the file and line.
  test::WriteFile(tmp_ / "bad" / "labels.csv",
                  "frame,timestamp,kind,u,v,depth_m,segment,map\n0,1,point3d,a,1,1,0,0\n");
  EXPECT_EQ(Run((tmp_ / "bad").string() + " --gt " + (tmp_ / "seq").string(), &out), 1);
  EXPECT_NE(out.find("labels.csv:2"), std::string::npos) << out;
}

}  // namespace
}  // namespace jr
