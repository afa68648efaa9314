#include "registration/ransac.h"

#include <gtest/gtest.h>

#include <cstring>

#include "registration/synthetic.h"

namespace jr {
namespace {

using test::RotationErrorDeg;
using test::TranslationError;

struct RansacTest : ::testing::Test {
  Intrinsics K;
  Correspondences Make(Rng& rng, const Rigid3& T, int inl, int outl, double frac2d, int planes_in,
                       int planes_out, const test::NoiseModel& noise = {}) {
    Correspondences c;
    c.camera = K;
    test::AddPoints(rng, K, T, inl, outl, frac2d, noise, &c);
    test::AddPlanes(rng, T, planes_in, planes_out, noise, &c);
    return c;
  }
};

TEST_F(RansacTest, NoiseFreeMixedRecoversPoseExactly) {
  Rng rng(1);
  for (int trial = 0; trial < 20; ++trial) {
    const Rigid3 T = test::RandomPose(rng);
    const Correspondences c = Make(rng, T, 100, 50, 0.2, 4, 1);
    const RansacResult r = EstimatePoseRansac(c, {}, trial);
    ASSERT_TRUE(r.success) << r.reason;
    EXPECT_LT(TranslationError(r.map_from_camera, T), 1e-6);
    EXPECT_LT(RotationErrorDeg(r.map_from_camera, T), 1e-6 * 180 / M_PI);
    EXPECT_GE(r.num_inliers, 104);
    EXPECT_NE(r.solver, SolverKind::kNone);
  }
}

TEST_F(RansacTest, KinectNoiseWithinFiveMillimetresAndThirdOfDegree) {
  Rng rng(2);
  test::NoiseModel noise;
  noise.kinect_depth = true;
  noise.pixel_sigma = 0.5;
  noise.normal_sigma = 0.003;
  noise.offset_sigma = 0.003;
  double worst_t = 0, worst_r = 0;
  for (int trial = 0; trial < 20; ++trial) {
    const Rigid3 T = test::RandomPose(rng);
    const Correspondences c = Make(rng, T, 300, 100, 0.2, 4, 0, noise);
    const RansacResult r = EstimatePoseRansac(c, {}, trial);
    ASSERT_TRUE(r.success) << r.reason;
    worst_t = std::max(worst_t, TranslationError(r.map_from_camera, T));
    worst_r = std::max(worst_r, RotationErrorDeg(r.map_from_camera, T));
  }
  EXPECT_LT(worst_t, 0.005);
  EXPECT_LT(worst_r, 0.3);
  RecordProperty("worst_translation_m", std::to_string(worst_t));
  RecordProperty("worst_rotation_deg", std::to_string(worst_r));
}

TEST_F(RansacTest, FiftyPercentOutliersSucceedsInAtLeast99Of100Trials) {
  Rng rng(3);
  int ok = 0;
  for (int trial = 0; trial < 100; ++trial) {
    const Rigid3 T = test::RandomPose(rng);
    test::NoiseModel noise;
    noise.kinect_depth = true;
    const Correspondences c = Make(rng, T, 100, 100, 0.0, 0, 0, noise);
    const RansacResult r = EstimatePoseRansac(c, {}, 1000 + trial);
    ok += r.success && TranslationError(r.map_from_camera, T) < 0.01 &&
          RotationErrorDeg(r.map_from_camera, T) < 1.0;
  }
  EXPECT_GE(ok, 99);
}

TEST_F(RansacTest, EightyPercentOutliersWithAdaptiveCount) {
  // Inlier ratio 0.2 is below the paper's 0.4 acceptance, so lower it; theory: 1 - (1 - 0.2^3)^N
  // >= 0.99 needs N >= 574 iterations, which the adaptive count must reach on its own.
  Rng rng(4);
  RansacOptions o;
  o.min_inlier_ratio = 0.15;
  int ok = 0, min_iters = 1 << 30;
  for (int trial = 0; trial < 100; ++trial) {
    const Rigid3 T = test::RandomPose(rng);
    const Correspondences c = Make(rng, T, 60, 240, 0.0, 0, 0);
    const RansacResult r = EstimatePoseRansac(c, o, 5000 + trial);
    ok += r.success && TranslationError(r.map_from_camera, T) < 1e-6;
    if (r.success) min_iters = std::min(min_iters, r.iterations);
  }
  EXPECT_GE(ok, 97);  // 99 expected by theory
  EXPECT_GE(min_iters, 500);
}

TEST_F(RansacTest, PlanesOnly) {
  Rng rng(5);
  RansacOptions o;
  o.min_matches = 5;
  o.min_inliers = 4;
  for (int trial = 0; trial < 10; ++trial) {
    const Rigid3 T = test::RandomPose(rng);
    const Correspondences c = Make(rng, T, 0, 0, 0.0, 6, 2);
    const RansacResult r = EstimatePoseRansac(c, o, trial);
    ASSERT_TRUE(r.success) << r.reason;
    EXPECT_EQ(r.solver, SolverKind::k3Planes);
    EXPECT_LT(TranslationError(r.map_from_camera, T), 1e-6);
    EXPECT_LT(RotationErrorDeg(r.map_from_camera, T), 1e-5);
  }
}

TEST_F(RansacTest, TwoDOnlyUsesP3P) {
  Rng rng(6);
  for (int trial = 0; trial < 10; ++trial) {
    const Rigid3 T = test::RandomPose(rng);
    const Correspondences c = Make(rng, T, 120, 60, 1.0, 0, 0);
    const RansacResult r = EstimatePoseRansac(c, {}, trial);
    ASSERT_TRUE(r.success) << r.reason;
    EXPECT_EQ(r.solver, SolverKind::kP3P);
    EXPECT_LT(TranslationError(r.map_from_camera, T), 1e-6);
    EXPECT_LT(RotationErrorDeg(r.map_from_camera, T), 1e-5);
  }
  // With pixel noise.
  test::NoiseModel noise;
  noise.pixel_sigma = 0.7;
  const Rigid3 T = test::RandomPose(rng);
  const Correspondences c = Make(rng, T, 300, 100, 1.0, 0, 0, noise);
  const RansacResult r = EstimatePoseRansac(c, {}, 9);
  ASSERT_TRUE(r.success) << r.reason;
  EXPECT_LT(TranslationError(r.map_from_camera, T), 0.01);
  EXPECT_LT(RotationErrorDeg(r.map_from_camera, T), 0.3);
}

TEST_F(RansacTest, FewMatchesFailWithoutRansac) {
  Rng rng(7);
  const Rigid3 T = test::RandomPose(rng);
  const Correspondences c = Make(rng, T, 9, 0, 0.0, 0, 0);
  const RansacResult r = EstimatePoseRansac(c, {}, 1);
  EXPECT_FALSE(r.success);
  EXPECT_EQ(r.iterations, 0);
  EXPECT_NE(r.reason.find("too few matches"), std::string::npos);
}

TEST_F(RansacTest, LowInlierRatioFails) {
  Rng rng(8);
  const Rigid3 T = test::RandomPose(rng);
  const Correspondences c = Make(rng, T, 30, 70, 0.0, 0, 0);
  const RansacResult r = EstimatePoseRansac(c, {}, 1);  // ratio 0.3 < 0.4
  EXPECT_FALSE(r.success);
  EXPECT_NE(r.reason.find("inlier ratio"), std::string::npos);
  EXPECT_NEAR(r.inlier_ratio, 0.3, 0.05);
}

TEST_F(RansacTest, DeterministicBitForBit) {
  Rng rng(9);
  const Rigid3 T = test::RandomPose(rng);
  test::NoiseModel noise;
  noise.kinect_depth = true;
  const Correspondences c = Make(rng, T, 200, 200, 0.3, 3, 2, noise);
  const RansacResult a = EstimatePoseRansac(c, {}, 77), b = EstimatePoseRansac(c, {}, 77);
  ASSERT_TRUE(a.success);
  EXPECT_EQ(0, std::memcmp(a.map_from_camera.rotation.coeffs().data(),
                           b.map_from_camera.rotation.coeffs().data(), 4 * sizeof(double)));
  EXPECT_EQ(0, std::memcmp(a.map_from_camera.translation.data(),
                           b.map_from_camera.translation.data(), 3 * sizeof(double)));
  EXPECT_EQ(a.point_inliers, b.point_inliers);
  EXPECT_EQ(a.plane_inliers, b.plane_inliers);
  EXPECT_EQ(a.iterations, b.iterations);
}

// The inlier cost is each inlier's squared error over its squared threshold, summed: zero at the
// true pose of noise-free data, and for a pose shifted by `delta` (too little to lose an inlier)
// the sum of delta^2 / threshold^2 over the 3D points.
TEST_F(RansacTest, InlierCostIsTheSummedNormalisedSquaredError) {
  Rng rng(10);
  const Rigid3 T = test::RandomPose(rng);
  const Correspondences c = Make(rng, T, 80, 0, 0.0, 0, 0);
  const RansacOptions o;
  std::vector<char> pi, li;
  double at_truth = -1.0;
  ASSERT_EQ(ClassifyInliers(c, T, o, &pi, &li, &at_truth), 80);
  EXPECT_NEAR(at_truth, 0.0, 1e-12);
  for (double delta : {0.001, 0.002}) {
    Rigid3 shifted = T;
    shifted.translation += delta * Eigen::Vector3d(0.6, 0.0, 0.8);
    double expected = 0.0;
    for (const PointCorrespondence& p : c.points) {
      ASSERT_TRUE(p.has_depth);
      const double thr = std::max(o.min_sigma_m, o.sigma_z_multiplier * p.sigma_z);
      expected += delta * delta / (thr * thr);
    }
    double cost = -1.0;
    ASSERT_EQ(ClassifyInliers(c, shifted, o, &pi, &li, &cost), 80) << delta;
    EXPECT_NEAR(cost, expected, 1e-9 * expected) << delta;
    EXPECT_GT(cost, 0.0);
  }
  const RansacResult r = EstimatePoseRansac(c, o, 3);
  ASSERT_TRUE(r.success) << r.reason;
  EXPECT_NEAR(r.inlier_cost, 0.0, 1e-9);
}

TEST(RansacOptionsTest, CheckNamesField) {
  RansacOptions o;
  o.min_inlier_ratio = 1.5;
  EXPECT_THROW(o.Check(), Error);
  o = {};
  o.max_iterations = 1;
  try {
    o.Check();
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("max_iterations"), std::string::npos);
  }
}

}  // namespace
}  // namespace jr
