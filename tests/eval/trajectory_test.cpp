#include "eval/trajectory.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"
#include "core/rng.h"
#include "io/tum.h"

namespace jr::eval {
namespace {

// A ground-truth trajectory that is not planar (so se3 alignment is unique).
std::vector<PosePair> Circle(int n) {
  std::vector<PosePair> pairs;
  for (int i = 0; i < n; ++i) {
    const double a = 2 * M_PI * i / n;
    PosePair p;
    p.frame = i;
    p.timestamp = i / 30.0;
    p.world_from_camera_gt =
        Rigid3(QuatFromRpyDeg(5 * std::sin(a), 30 * a, 0),
               Eigen::Vector3d(std::cos(a), std::sin(a), 0.3 * std::sin(2 * a)));
    p.world_from_camera_est = p.world_from_camera_gt;
    pairs.push_back(p);
  }
  return pairs;
}

TEST(Ate, RigidPerturbationGivesZeroUnderSe3AndOrigin) {
  auto pairs = Circle(50);
  const Rigid3 est_from_gt(QuatFromRpyDeg(10, -20, 35), Eigen::Vector3d(0.5, -1.0, 2.0));
  for (auto& p : pairs) p.world_from_camera_est = est_from_gt * p.world_from_camera_gt;
  for (AlignmentMode m : {AlignmentMode::kSe3, AlignmentMode::kOrigin, AlignmentMode::kSim3}) {
    const AteResult r = ComputeAte(pairs, m);
    ASSERT_TRUE(r.success) << AlignmentModeName(m);
    EXPECT_LT(r.stats.rmse, 1e-9) << AlignmentModeName(m);
    EXPECT_LT(r.stats.max, 1e-9) << AlignmentModeName(m);
  }
  const AteResult r = ComputeAte(pairs, AlignmentMode::kSe3);
  // The recorded transform is the inverse of the perturbation.
  const Rigid3 back = r.alignment.gt_from_est * est_from_gt;
  EXPECT_LT(back.translation.norm(), 1e-9);
  EXPECT_LT(RotationAngle(back), 1e-9);
  EXPECT_EQ(r.alignment.ToJson()["mode"], "se3");
  EXPECT_EQ(r.alignment.ToJson()["gt_from_run"].size(), 16u);
}

TEST(Ate, TranslationPerturbationGivesItsSizeUnderNone) {
  auto pairs = Circle(40);
  const Eigen::Vector3d t(0.3, -0.4, 1.2);  // |t| = 1.3
  for (auto& p : pairs) p.world_from_camera_est.translation += t;
  const AteResult r = ComputeAte(pairs, AlignmentMode::kNone);
  ASSERT_TRUE(r.success);
  EXPECT_NEAR(r.stats.rmse, 1.3, 1e-12);
  EXPECT_NEAR(r.stats.median, 1.3, 1e-12);
  EXPECT_NEAR(r.stats.max, 1.3, 1e-12);
  EXPECT_LT(ComputeAte(pairs, AlignmentMode::kSe3).stats.rmse, 1e-9);
}

TEST(Ate, NoiseOfKnownRmsGivesThatRms) {
  auto pairs = Circle(2000);
  Rng rng(42);
  double sum_sq = 0;
  for (auto& p : pairs) {
    const Eigen::Vector3d e(rng.Normal(0, 0.01), rng.Normal(0, 0.01), rng.Normal(0, 0.01));
    p.world_from_camera_est.translation += e;
    sum_sq += e.squaredNorm();
  }
  const double rms = std::sqrt(sum_sq / static_cast<double>(pairs.size()));
  EXPECT_NEAR(ComputeAte(pairs, AlignmentMode::kNone).stats.rmse, rms, 1e-12);
  // The alignment absorbs a little of the noise (6 of 6000 degrees of freedom).
  const double se3 = ComputeAte(pairs, AlignmentMode::kSe3).stats.rmse;
  EXPECT_LE(se3, rms + 1e-12);
  EXPECT_NEAR(se3, rms, 0.01 * rms);
}

TEST(Ate, Sim3RecoversScale) {
  auto pairs = Circle(30);
  for (auto& p : pairs)
    p.world_from_camera_est.translation = 0.5 * p.world_from_camera_gt.translation;
  const AteResult r = ComputeAte(pairs, AlignmentMode::kSim3);
  ASSERT_TRUE(r.success);
  EXPECT_NEAR(r.alignment.scale, 2.0, 1e-9);
  EXPECT_LT(r.stats.rmse, 1e-9);
  EXPECT_GT(ComputeAte(pairs, AlignmentMode::kSe3).stats.rmse, 0.1);
}

TEST(Ate, StraightLineTrajectoryIsStillDefined) {
  std::vector<PosePair> pairs;
  for (int i = 0; i < 10; ++i) {
    PosePair p;
    p.frame = i;
    p.world_from_camera_gt.translation = Eigen::Vector3d(0.1 * i, 0, 0);
    p.world_from_camera_est.translation =
        Eigen::Vector3d(0, 0.1 * i, 5);  // same line, moved and turned
    pairs.push_back(p);
  }
  const AteResult r = ComputeAte(pairs, AlignmentMode::kSe3);
  ASSERT_TRUE(r.success) << r.reason;
  EXPECT_LT(r.stats.rmse, 1e-9);
}

TEST(Ate, EmptyInputFailsWithReason) {
  const AteResult r = ComputeAte({}, AlignmentMode::kSe3);
  EXPECT_FALSE(r.success);
  EXPECT_FALSE(r.reason.empty());
}

// Cross-check against the definition of the TUM benchmark's evaluate_ate.py: associate within
// 0.02 s, rigid Horn alignment of the estimate onto the ground truth, RMSE of translational
// differences. The fixture is built so the numbers can be worked out by hand: six ground-truth
// positions at +-x, +-y, +-z (unit distance); the estimate is the ground truth plus an error that
// is the same on both points of each antipodal pair, e_x = (0, .3, .4), e_y = (.6, 0, -.8),
// e_z = -(e_x + e_y) = (-.6, -.3, .4), then moved by a rigid transform. The errors sum to zero and
// sum_i e_i gt_i^T = 0, so the optimal alignment undoes the rigid transform exactly and the
// residuals are |e| = 0.5, 0.5, 1.0, 1.0, sqrt(0.61), sqrt(0.61):
//   rmse   = sqrt((2*0.25 + 2*1 + 2*0.61) / 6) = sqrt(0.62)        = 0.787400787401
//   mean   = (3 + 2 sqrt(0.61)) / 6                                  = 0.760341655864
//   median = mean of the 3rd and 4th of the sorted residuals = sqrt(0.61) = 0.781024967591
//   max    = 1.0
// The estimate's timestamps are 5 ms late, and one extra estimate at t = 9 matches nothing.
TEST(Ate, MatchesTumEvaluateAteOnAHandComputedFixture) {
  const std::string gt_txt =
      "# timestamp tx ty tz qx qy qz qw\n"
      "1.000 1 0 0 0 0 0 1\n"
      "2.000 -1 0 0 0 0 0 1\n"
      "3.000 0 1 0 0 0 0 1\n"
      "4.000 0 -1 0 0 0 0 1\n"
      "5.000 0 0 1 0 0 0 1\n"
      "6.000 0 0 -1 0 0 0 1\n";
  // est = M * (gt + e) with M = rotation of 90 deg about z, then translation (10, 20, 30):
  // M(x, y, z) = (-y + 10, x + 20, z + 30).
  // gt+e: (1,.3,.4) (-1,.3,.4) (.6,1,-.8) (.6,-1,-.8) (-.6,-.3,1.4) (-.6,-.3,-.6)
  const std::string est_txt =
      "1.005 9.7 21 30.4 0 0 0.7071067811865476 0.7071067811865476\n"
      "2.005 9.7 19 30.4 0 0 0.7071067811865476 0.7071067811865476\n"
      "3.005 9 20.6 29.2 0 0 0.7071067811865476 0.7071067811865476\n"
      "4.005 11 20.6 29.2 0 0 0.7071067811865476 0.7071067811865476\n"
      "5.005 10.3 19.4 31.4 0 0 0.7071067811865476 0.7071067811865476\n"
      "6.005 10.3 19.4 29.4 0 0 0.7071067811865476 0.7071067811865476\n"
      "9.000 0 0 0 0 0 0 1\n";
  const auto gt = ParseTumTrajectory(gt_txt, "gt.txt");
  const auto est = ParseTumTrajectory(est_txt, "est.txt");
  const auto pairs = AssociateTrajectories(gt, est, 0.02);
  ASSERT_EQ(pairs.size(), 6u);
  const AteResult r = ComputeAte(pairs, AlignmentMode::kSe3);
  ASSERT_TRUE(r.success);
  EXPECT_NEAR(r.stats.rmse, 0.787400787401, 1e-9);
  EXPECT_NEAR(r.stats.mean, 0.760341655864, 1e-9);
  EXPECT_NEAR(r.stats.median, 0.781024967591, 1e-9);
  EXPECT_NEAR(r.stats.max, 1.0, 1e-9);
  // The alignment found is the inverse of M: a -90 deg rotation about z.
  EXPECT_NEAR(RotationAngle(r.alignment.gt_from_est) * 180 / M_PI, 90.0, 1e-7);
  EXPECT_NEAR((r.alignment.Apply(Eigen::Vector3d(10, 20, 30))).norm(), 0.0, 1e-9);
}

TEST(Rpe, ConstantVelocityDriftMatchesTheClosedForm) {
  // est_i = gt_i with the position drifting by i * d in the world: the relative-motion error over
  // any pair (i, i + k) is R_rel^T R_i^T k d, of norm k |d|, whatever the ground truth rotations.
  auto pairs = Circle(60);
  const Eigen::Vector3d d(0.003, -0.004, 0.0);  // |d| = 5 mm per frame
  for (auto& p : pairs) p.world_from_camera_est.translation += p.frame * d;
  const RpeResult r1 = ComputeRpe(pairs, 1);
  ASSERT_TRUE(r1.success);
  EXPECT_EQ(r1.trans_m.n, 59);
  EXPECT_NEAR(r1.trans_m.rmse, 0.005, 1e-12);
  EXPECT_NEAR(r1.rot_deg.rmse, 0.0, 1e-6);
  const RpeResult r10 = ComputeRpe(pairs, 10);
  ASSERT_TRUE(r10.success);
  EXPECT_EQ(r10.trans_m.n, 50);
  EXPECT_NEAR(r10.trans_m.rmse, 0.05, 1e-12);
}

TEST(Rpe, ConstantRotationDriftMatchesTheClosedForm) {
  std::vector<PosePair> pairs;
  for (int i = 0; i < 20; ++i) {
    PosePair p;
    p.frame = i;
    p.world_from_camera_est = Rigid3(QuatFromRpyDeg(0, 0, 0.5 * i), Eigen::Vector3d::Zero());
    pairs.push_back(p);
  }
  EXPECT_NEAR(ComputeRpe(pairs, 1).rot_deg.rmse, 0.5, 1e-9);
  EXPECT_NEAR(ComputeRpe(pairs, 4).rot_deg.rmse, 2.0, 1e-9);
}

TEST(Rpe, SkipsPairsWhoseFramesAreMissing) {
  auto pairs = Circle(10);
  pairs.erase(pairs.begin() + 5);  // frame 5 lost: pairs (4,5) and (5,6) disappear
  const RpeResult r = ComputeRpe(pairs, 1);
  EXPECT_EQ(r.trans_m.n, 7);
  EXPECT_FALSE(ComputeRpe(pairs, 20).success);
}

TEST(Alignment, ParsesModeNames) {
  EXPECT_EQ(ParseAlignmentMode("sim3"), AlignmentMode::kSim3);
  EXPECT_EQ(ParseAlignmentMode("origin"), AlignmentMode::kOrigin);
  EXPECT_THROW(ParseAlignmentMode("affine"), Error);
}

}  // namespace
}  // namespace jr::eval
