// jointrecon-peers on a short static rendered sequence: every peer must localise every frame and
// recover the camera motion (frame 0 = world) within a stated bound, and its run folder must be
// scorable by `jointrecon eval`. The sequence is rendered by `jointrecon render` (its own process:
// the peers never share a process with the OSMesa renderer).
#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "io/json.h"
#include "io/tum.h"
#include "support/test_util.h"

namespace jr {
namespace {

namespace fs = std::filesystem;

constexpr int kFrames = 12;

class Peers : public ::testing::TestWithParam<std::string> {
 protected:
  static void SetUpTestSuite() {
    tmp_ = new test::TempDir();
    std::string log;
    const std::string cmd = (test::BinDir() / "jointrecon").string() + " render " +
                            (test::SourceDir() / "scenes/static_only.json").string() + " --out " +
                            (tmp_->path() / "seq").string() + " --frames " +
                            std::to_string(kFrames) + " --force --quiet 2>&1";
    render_rc_ = test::RunCommand(cmd, &log);
    render_log_ = log;
  }
  static void TearDownTestSuite() {
    delete tmp_;
    tmp_ = nullptr;
  }
  static test::TempDir* tmp_;
  static int render_rc_;
  static std::string render_log_;
};
test::TempDir* Peers::tmp_ = nullptr;
int Peers::render_rc_ = -1;
std::string Peers::render_log_;

TEST_P(Peers, RecoverCameraMotionOfStaticSequence) {
  ASSERT_EQ(render_rc_, 0) << render_log_;
  const fs::path seq = tmp_->path() / "seq", run = tmp_->path() / GetParam();
  std::string log;
  ASSERT_EQ(test::RunCommand((test::BinDir() / "jointrecon-peers").string() + " " + seq.string() +
                                 " --out " + run.string() + " --method " + GetParam() +
                                 " --force --quiet 2>&1",
                             &log),
            0)
      << log;

  // Every frame localised: a static, slowly moving camera is the case these methods are made for.
  const std::vector<StampedPose> est = ReadTumTrajectory(run / "camera.txt");
  ASSERT_EQ(static_cast<int>(est.size()), kFrames) << test::ReadFile(run / "frames.csv");

  // Ground truth relative to frame 0 (the peers' world), matched by timestamp.
  std::map<long long, Rigid3> gt;
  for (const StampedPose& p : ReadTumTrajectory(seq / "groundtruth.txt")) {
    gt[std::llround(p.timestamp * 1e6)] = p.pose;
  }
  ASSERT_TRUE(gt.count(std::llround(est.front().timestamp * 1e6)));
  const Rigid3 gt0_inv = gt.at(std::llround(est.front().timestamp * 1e6)).Inverse();
  double path_m = 0.0, max_err_m = 0.0, max_rot_deg = 0.0;
  Rigid3 prev_gt = Rigid3::Identity();
  for (const StampedPose& p : est) {
    const auto it = gt.find(std::llround(p.timestamp * 1e6));
    ASSERT_NE(it, gt.end()) << "no ground truth at " << p.timestamp;
    const Rigid3 g = gt0_inv * it->second;
    path_m += (g.translation - prev_gt.translation).norm();
    prev_gt = g;
    const Rigid3 e = g.Inverse() * p.pose;
    max_err_m = std::max(max_err_m, (p.pose.translation - g.translation).norm());
    max_rot_deg = std::max(max_rot_deg, RotationAngle(e.rotation) * 180.0 / M_PI);
  }
  // The bound: a peer that gets the motion right drifts by at most 1 cm + 2 % of the path and
  // 0.5 deg over these frames (measured: 1.4-3.4 mm and 0.04-0.16 deg over a 0.44 m, 20-frame
  // path). A wrong direction convention, a scale error or a broken chain gives errors of the order
  // of the motion itself (the camera moves about 2 cm per frame).
  ASSERT_GT(path_m, 0.1) << "the test sequence must move the camera";
  const double bound_m = 0.01 + 0.02 * path_m;
  EXPECT_LT(max_err_m, bound_m) << GetParam() << ": path " << path_m << " m";
  EXPECT_LT(max_rot_deg, 0.5) << GetParam();
  std::cout << GetParam() << ": path " << path_m << " m, max position error " << max_err_m
            << " m (bound " << bound_m << "), max rotation error " << max_rot_deg << " deg\n";

  // The same run folder is scored by the same code as this method's runs.
  ASSERT_EQ(test::RunCommand((test::BinDir() / "jointrecon").string() + " eval " + run.string() +
                                 " --gt " + seq.string() + " --quiet 2>&1",
                             &log),
            0)
      << log;
  const Json m = LoadJsonFile(run / "metrics.json");
  EXPECT_DOUBLE_EQ(m["camera"]["coverage"].get<double>(), 1.0);
  EXPECT_LT(m["camera"]["ate_rmse_m"].get<double>(), bound_m);
  EXPECT_GT(m["runtime"]["fps"].get<double>(), 0.0);
}

INSTANTIATE_TEST_SUITE_P(AllPeers, Peers,
                         ::testing::Values("open3d-hybrid", "opencv-rgbd", "opencv-icp",
                                           "opencv-rgbdicp"),
                         [](const ::testing::TestParamInfo<std::string>& i) {
                           std::string s = i.param;
                           for (char& c : s) {
                             if (c == '-') c = '_';
                           }
                           return s;
                         });

}  // namespace
}  // namespace jr
