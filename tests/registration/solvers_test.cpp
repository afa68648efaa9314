#include "registration/solvers.h"

#include <gtest/gtest.h>

#include "registration/synthetic.h"

namespace jr {
namespace {

using test::RandomPose;
using test::RotationErrorDeg;
using test::TranslationError;

Plane3 ToPlane(const PlaneLandmark& l) { return {l.normal, l.d}; }
Plane3 ToPlane(const PlaneMeasurement& m) { return {m.normal, m.d}; }

struct SolverTest : ::testing::Test {
  Rng rng{42};
  DegeneracyOptions opts;
  Eigen::Vector3d RandomPointInCamera() {
    return {rng.Uniform(-1, 1), rng.Uniform(-1, 1), rng.Uniform(1, 4)};
  }
};

TEST_F(SolverTest, ThreePointsExact) {
  for (int trial = 0; trial < 50; ++trial) {
    const Rigid3 T = RandomPose(rng);
    Eigen::Vector3d pc[3], pm[3];
    for (int i = 0; i < 3; ++i) pm[i] = T * (pc[i] = RandomPointInCamera());
    const auto est = Solve3Points(pc, pm, opts);
    ASSERT_TRUE(est.has_value());
    EXPECT_LT(TranslationError(*est, T), 1e-9);
    EXPECT_LT(RotationErrorDeg(*est, T), 1e-7);
  }
}

TEST_F(SolverTest, ThreePointsRejectsCollinearAndCoincident) {
  const Rigid3 T = RandomPose(rng);
  const Eigen::Vector3d a = RandomPointInCamera(), dir(0.3, -0.2, 0.1);
  Eigen::Vector3d pc[3] = {a, a + dir, a + 2.5 * dir + Eigen::Vector3d(0, 0, 1e-4)}, pm[3];
  for (int i = 0; i < 3; ++i) pm[i] = T * pc[i];
  EXPECT_FALSE(Solve3Points(pc, pm, opts).has_value());
  Eigen::Vector3d qc[3] = {a, a, a + dir}, qm[3];
  for (int i = 0; i < 3; ++i) qm[i] = T * qc[i];
  EXPECT_FALSE(Solve3Points(qc, qm, opts).has_value());
}

TEST_F(SolverTest, TwoPointsOnePlaneExact) {
  for (int trial = 0; trial < 50; ++trial) {
    const Rigid3 T = RandomPose(rng);
    Eigen::Vector3d pc[2], pm[2];
    for (int i = 0; i < 2; ++i) pm[i] = T * (pc[i] = RandomPointInCamera());
    const PlaneMeasurement plane = test::RandomCameraPlane(rng);
    const auto est =
        Solve2Points1Plane(pc, pm, ToPlane(plane), ToPlane(test::PlaneToMap(plane, T)), opts);
    if (!est) {  // only when the random point difference happened to be parallel to the normal
      EXPECT_LT((pc[1] - pc[0]).normalized().cross(plane.normal).norm(), 0.2);
      continue;
    }
    EXPECT_LT(TranslationError(*est, T), 1e-9);
    EXPECT_LT(RotationErrorDeg(*est, T), 1e-7);
  }
}

TEST_F(SolverTest, TwoPointsOnePlaneRejectsDifferenceAlongNormal) {
  const Rigid3 T = RandomPose(rng);
  const PlaneMeasurement plane = test::RandomCameraPlane(rng);
  Eigen::Vector3d pc[2] = {RandomPointInCamera(), {}}, pm[2];
  pc[1] = pc[0] + 0.5 * plane.normal;  // rotation about the normal is free
  for (int i = 0; i < 2; ++i) pm[i] = T * pc[i];
  EXPECT_FALSE(
      Solve2Points1Plane(pc, pm, ToPlane(plane), ToPlane(test::PlaneToMap(plane, T)), opts));
}

TEST_F(SolverTest, OnePointTwoPlanesExact) {
  int solved = 0;
  for (int trial = 0; trial < 50; ++trial) {
    const Rigid3 T = RandomPose(rng);
    const Eigen::Vector3d pc = RandomPointInCamera(), pm = T * pc;
    const PlaneMeasurement a = test::RandomCameraPlane(rng), b = test::RandomCameraPlane(rng);
    const Plane3 lc[2] = {ToPlane(a), ToPlane(b)};
    const Plane3 lm[2] = {ToPlane(test::PlaneToMap(a, T)), ToPlane(test::PlaneToMap(b, T))};
    const auto est = Solve1Point2Planes(pc, pm, lc, lm, opts);
    if (!est) continue;
    ++solved;
    EXPECT_LT(TranslationError(*est, T), 1e-9);
    EXPECT_LT(RotationErrorDeg(*est, T), 1e-7);
  }
  EXPECT_GE(solved, 40);
}

TEST_F(SolverTest, OnePointTwoPlanesRejectsParallelPlanes) {
  const Rigid3 T = RandomPose(rng);
  const Eigen::Vector3d pc = RandomPointInCamera(), pm = T * pc;
  PlaneMeasurement a = test::RandomCameraPlane(rng), b = a;
  b.d += 0.7;  // parallel, offset
  const Plane3 lc[2] = {ToPlane(a), ToPlane(b)};
  const Plane3 lm[2] = {ToPlane(test::PlaneToMap(a, T)), ToPlane(test::PlaneToMap(b, T))};
  EXPECT_FALSE(Solve1Point2Planes(pc, pm, lc, lm, opts).has_value());
}

TEST_F(SolverTest, ThreePlanesExactAndDegenerate) {
  const Rigid3 T = RandomPose(rng);
  // Floor and two walls.
  PlaneMeasurement p[3];
  p[0].normal = Eigen::Vector3d(0, -1, -0.2).normalized();
  p[0].d = 1.2;
  p[1].normal = Eigen::Vector3d(1, 0, -0.5).normalized();
  p[1].d = 2.0;
  p[2].normal = Eigen::Vector3d(-0.4, 0.3, -1).normalized();
  p[2].d = 3.0;
  Plane3 lc[3], lm[3];
  for (int i = 0; i < 3; ++i) {
    lc[i] = ToPlane(p[i]);
    lm[i] = ToPlane(test::PlaneToMap(p[i], T));
  }
  const auto est = Solve3Planes(lc, lm, opts);
  ASSERT_TRUE(est.has_value());
  EXPECT_LT(TranslationError(*est, T), 1e-9);
  EXPECT_LT(RotationErrorDeg(*est, T), 1e-7);

  // Parallel pair.
  Plane3 pc2[3] = {lc[0], lc[1], {lc[0].normal, lc[0].d + 1.0}};
  Plane3 pm2[3] = {lm[0], lm[1], {lm[0].normal, lm[0].d + 1.0}};
  EXPECT_FALSE(Solve3Planes(pc2, pm2, opts).has_value());
  // Three walls around one axis: normals coplanar, translation along the axis is free.
  const Eigen::Vector3d axis = Eigen::Vector3d(0, 1, 0);
  Plane3 wc[3], wm[3];
  for (int i = 0; i < 3; ++i) {
    PlaneMeasurement w;
    w.normal = Eigen::AngleAxisd(2.0 * i, axis) * Eigen::Vector3d(0, 0, -1);
    w.d = 2.0;
    wc[i] = ToPlane(w);
    wm[i] = ToPlane(test::PlaneToMap(w, T));
  }
  EXPECT_FALSE(Solve3Planes(wc, wm, opts).has_value());
}

TEST_F(SolverTest, P3PContainsTruth) {
  const Intrinsics K;
  for (int trial = 0; trial < 30; ++trial) {
    const Rigid3 T = RandomPose(rng);
    Eigen::Vector3d b[3], pm[3];
    for (int i = 0; i < 3; ++i) {
      Eigen::Vector2d uv;
      double z;
      test::RandomVisiblePoint(rng, K, T, &uv, &z, &pm[i]);
      b[i] = K.Ray(uv.x(), uv.y()).normalized();
    }
    const auto sols = SolveP3P(b, pm, opts);
    ASSERT_FALSE(sols.empty());
    double best_t = 1e9, best_r = 1e9;
    for (const auto& s : sols) {
      if (TranslationError(s, T) < best_t) {
        best_t = TranslationError(s, T);
        best_r = RotationErrorDeg(s, T);
      }
    }
    EXPECT_LT(best_t, 1e-6);
    EXPECT_LT(best_r, 1e-4);  // OpenCV P3P is accurate to ~1e-7 rad
  }
}

TEST_F(SolverTest, P3PRejectsCollinearLandmarks) {
  const Rigid3 T = RandomPose(rng);
  const Eigen::Vector3d a = RandomPointInCamera(), dir(0.2, 0.1, 0.3);
  Eigen::Vector3d b[3], pm[3];
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector3d pc = a + i * dir;
    b[i] = pc.normalized();
    pm[i] = T * pc;
  }
  EXPECT_TRUE(SolveP3P(b, pm, opts).empty());
}

TEST(SolverOptions, CheckNamesField) {
  DegeneracyOptions o;
  o.min_plane_angle_deg = 95;
  try {
    o.Check();
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("min_plane_angle_deg"), std::string::npos);
  }
}

}  // namespace
}  // namespace jr
