#include "io/tum.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "support/test_util.h"

namespace jr {
namespace {

TEST(TumList, ParsesRealFr1XyzListsWithHeaderLinesLackingHash) {
  const auto dir = test::SourceDir().parent_path() / "shared" / "data" / "tum_fr1_xyz_lists";
  if (!std::filesystem::exists(dir)) GTEST_SKIP() << "shared data not present at " << dir;
  const auto rgb = ReadTumList(dir / "rgb.txt");
  const auto depth = ReadTumList(dir / "depth.txt");
  EXPECT_EQ(rgb.size(), 798u);
  EXPECT_EQ(depth.size(), 798u);
  EXPECT_DOUBLE_EQ(rgb.front().timestamp, 1305031102.175304);
  EXPECT_EQ(rgb.front().path, "rgb/1305031102.175304.png");
  const auto gt = ReadTumTrajectory(dir / "groundtruth.txt");
  EXPECT_EQ(gt.size(), 3000u);
}

TEST(TumList, MalformedLineAfterDataNamesFileAndLine) {
  try {
    ParseTumList("# c\n1.0 rgb/a.png\nbad line here\n", "x.txt");
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("x.txt:3"), std::string::npos) << e.what();
  }
}

TEST(TumTrajectory, RejectsWrongFieldCountAndNonUnitQuaternion) {
  EXPECT_THROW(ParseTumTrajectory("1 0 0 0 0 0 0\n", "t.txt"), Error);
  EXPECT_THROW(ParseTumTrajectory("1 0 0 0 0 0 0 2\n", "t.txt"), Error);
  EXPECT_THROW(ParseTumTrajectory("1 0 0 nan 0 0 0 1\n", "t.txt"), Error);
  EXPECT_THROW(ParseTumTrajectory("2 0 0 0 0 0 0 1\n1 0 0 0 0 0 0 1\n", "t.txt"), Error);
}

TEST(TumTrajectory, RoundTripsThroughFormat) {
  std::vector<StampedPose> poses;
  for (int i = 0; i < 5; ++i) {
    poses.push_back(
        {i * 0.1, Rigid3(QuatFromRpyDeg(i * 10, -i * 5, i * 3), Eigen::Vector3d(i, -0.5 * i, 2))});
  }
  const auto back = ParseTumTrajectory(FormatTumTrajectory(poses, "test"), "mem");
  ASSERT_EQ(back.size(), poses.size());
  for (size_t i = 0; i < poses.size(); ++i) {
    EXPECT_NEAR(back[i].timestamp, poses[i].timestamp, 1e-9);
    EXPECT_LT((back[i].pose.translation - poses[i].pose.translation).norm(), 1e-8);
    EXPECT_LT(back[i].pose.rotation.angularDistance(poses[i].pose.rotation), 1e-8);
  }
}

TEST(Associate, OneToOneNearestWithinTolerance) {
  const std::vector<double> a = {0.0, 0.033, 0.066, 0.5};
  const std::vector<double> b = {0.001, 0.030, 0.035, 0.067};
  const auto pairs = AssociateTimestamps(a, b, 0.02);
  ASSERT_EQ(pairs.size(), 3u);
  EXPECT_EQ(pairs[0], std::make_pair(size_t{0}, size_t{0}));
  EXPECT_EQ(pairs[1], std::make_pair(size_t{1}, size_t{2}));  // 0.035 is 2 ms away, 0.030 is 3 ms
  EXPECT_EQ(pairs[2], std::make_pair(size_t{2}, size_t{3}));
}

TEST(Associate, RealFr1XyzListsPairEveryFrame) {
  const auto dir = test::SourceDir().parent_path() / "shared" / "data" / "tum_fr1_xyz_lists";
  if (!std::filesystem::exists(dir)) GTEST_SKIP() << "shared data not present";
  std::vector<double> a, b;
  for (const auto& e : ReadTumList(dir / "rgb.txt")) a.push_back(e.timestamp);
  for (const auto& e : ReadTumList(dir / "depth.txt")) b.push_back(e.timestamp);
  const auto pairs = AssociateTimestamps(a, b, 0.02);
  EXPECT_GT(pairs.size(), 790u);
  for (const auto& [i, j] : pairs) EXPECT_LE(std::abs(a[i] - b[j]), 0.02);
}

TEST(Interpolate, MidpointOfTwoPoses) {
  std::vector<StampedPose> traj = {
      {0.0, Rigid3(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 0, 0))},
      {1.0, Rigid3(QuatFromRpyDeg(0, 0, 90), Eigen::Vector3d(2, 0, 0))}};
  auto p = InterpolatePose(traj, 0.5, 2.0);
  ASSERT_TRUE(p.has_value());
  EXPECT_NEAR(p->translation.x(), 1.0, 1e-12);
  EXPECT_NEAR(RotationAngle(p->rotation) * 180 / M_PI, 45.0, 1e-9);
  EXPECT_FALSE(InterpolatePose(traj, 1.5, 2.0).has_value());
  EXPECT_FALSE(InterpolatePose(traj, 0.5, 0.5).has_value());  // gap too large
}

}  // namespace
}  // namespace jr
