#include "registration/refine.h"

#include <gtest/gtest.h>

#include "registration/synthetic.h"

namespace jr {
namespace {

// Central differences of a residual with respect to the documented perturbation.
template <int N, typename F>
Eigen::Matrix<double, N, 6> NumericJacobian(const Rigid3& T, F&& residual) {
  Eigen::Matrix<double, N, 6> J;
  const double h = 1e-6;
  for (int k = 0; k < 6; ++k) {
    Eigen::Matrix<double, 6, 1> d = Eigen::Matrix<double, 6, 1>::Zero();
    d(k) = h;
    const Eigen::Matrix<double, N, 1> rp = residual(Perturb(T, d));
    d(k) = -h;
    const Eigen::Matrix<double, N, 1> rm = residual(Perturb(T, d));
    J.col(k) = (rp - rm) / (2 * h);
  }
  return J;
}

struct RefineTest : ::testing::Test {
  Rng rng{7};
  Intrinsics K;
  RefineOptions opts;
};

TEST_F(RefineTest, GradientChecks) {
  for (int trial = 0; trial < 20; ++trial) {
    const Rigid3 truth = test::RandomPose(rng);
    Correspondences c;
    c.camera = K;
    test::AddPoints(rng, K, truth, 2, 0, 0.5, {}, &c);
    test::AddPlanes(rng, truth, 1, 0, {}, &c);
    // Evaluate away from the optimum so that the residuals are not zero.
    const Rigid3 T = truth * test::RandomPose(rng, 5.0, 0.05);
    for (const auto& p : c.points) {
      if (p.has_depth) {
        Eigen::Vector3d r;
        Eigen::Matrix<double, 3, 6> J;
        ASSERT_TRUE(PointResidual3D(p, T, opts, &r, &J));
        const auto Jn = NumericJacobian<3>(T, [&](const Rigid3& X) {
          Eigen::Vector3d rr;
          PointResidual3D(p, X, opts, &rr, nullptr);
          return rr;
        });
        EXPECT_LT((J - Jn).norm(), 1e-5 * std::max(1.0, J.norm())) << J << "\n" << Jn;
      } else {
        Eigen::Vector2d r;
        Eigen::Matrix<double, 2, 6> J;
        ASSERT_TRUE(PointResidual2D(p, K, T, opts, &r, &J));
        const auto Jn = NumericJacobian<2>(T, [&](const Rigid3& X) {
          Eigen::Vector2d rr;
          PointResidual2D(p, K, X, opts, &rr, nullptr);
          return rr;
        });
        EXPECT_LT((J - Jn).norm(), 1e-5 * std::max(1.0, J.norm())) << J << "\n" << Jn;
      }
    }
    Eigen::Vector4d r;
    Eigen::Matrix<double, 4, 6> J;
    ASSERT_TRUE(PlaneResidual(c.planes[0], T, opts, &r, &J));
    const auto Jn = NumericJacobian<4>(T, [&](const Rigid3& X) {
      Eigen::Vector4d rr;
      PlaneResidual(c.planes[0], X, opts, &rr, nullptr);
      return rr;
    });
    EXPECT_LT((J - Jn).norm(), 1e-5 * std::max(1.0, J.norm())) << J << "\n" << Jn;
  }
}

TEST_F(RefineTest, ConvergesFromPerturbedPose) {
  const Rigid3 truth = test::RandomPose(rng);
  Correspondences c;
  c.camera = K;
  test::AddPoints(rng, K, truth, 60, 0, 0.3, {}, &c);
  test::AddPlanes(rng, truth, 3, 0, {}, &c);
  const Rigid3 start = truth * test::RandomPose(rng, 3.0, 0.05);
  const RefineResult r = RefinePose(c, {}, {}, start, opts);
  ASSERT_TRUE(r.success);
  EXPECT_LT(r.final_cost, 1e-12);
  EXPECT_LT(test::TranslationError(r.map_from_camera, truth), 1e-8);
  EXPECT_LT(test::RotationErrorDeg(r.map_from_camera, truth), 1e-6);
}

TEST_F(RefineTest, SinglePlaneIsNotEnough) {
  const Rigid3 truth = test::RandomPose(rng);
  Correspondences c;
  test::AddPlanes(rng, truth, 1, 0, {}, &c);
  EXPECT_FALSE(RefinePose(c, {}, {}, truth, opts).success);
}

}  // namespace
}  // namespace jr
