// The refit of where a detected object stood before it moved (pipeline/history.h), on hand-made
// landmarks: it finds the old place from many pairs, and its guard rejects a fit elsewhere (a
// repeated texture's twins near the old place) that the detection's own outliers disagree with.
#include "pipeline/history.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "core/rng.h"

namespace jr {
namespace {

constexpr int kLandmarks = 24;

struct Scene {
  Map object{1};
  std::vector<Eigen::Vector3d> p;  // object landmarks in the object map's frame
  std::vector<cv::Mat> desc;
  Rigid3 truth;  // static_from_objectmap: where the object stood
};

Scene MakeScene(uint64_t seed) {
  Scene s;
  Rng rng(seed);
  s.truth = Rigid3(Eigen::Quaterniond(Eigen::AngleAxisd(0.35, Eigen::Vector3d::UnitZ())),
                   Eigen::Vector3d(0.5, 0.2, 1.0));
  for (int i = 0; i < kLandmarks; ++i) {
    MapPoint mp;
    mp.id = i;
    mp.p_in_map = Eigen::Vector3d(rng.Uniform(-0.05, 0.05), rng.Uniform(-0.05, 0.05),
                                  rng.Uniform(-0.05, 0.05));
    mp.descriptor = cv::Mat(1, 128, CV_32F);
    for (int k = 0; k < 128; ++k) mp.descriptor.at<float>(0, k) = static_cast<float>(rng.Uniform());
    s.p.push_back(mp.p_in_map);
    s.desc.push_back(mp.descriptor);
    s.object.mutable_points()[i] = mp;
  }
  return s;
}

// A static landmark made from object landmark i's surface where `static_from_objectmap` put it,
// with 2 mm of position noise and a slightly different descriptor.
HistoryPoint At(const Scene& s, int i, const Rigid3& static_from_objectmap, Rng* rng) {
  HistoryPoint h;
  const Eigen::Vector3d noise(rng->Normal(0, 0.002), rng->Normal(0, 0.002), rng->Normal(0, 0.002));
  h.p_in_static = static_from_objectmap * s.p[static_cast<size_t>(i)] + noise;
  h.descriptor = s.desc[static_cast<size_t>(i)].clone();
  for (int k = 0; k < 128; ++k)
    h.descriptor.at<float>(0, k) += static_cast<float>(rng->Normal(0, 0.01));
  h.id = 100 + i;
  h.first_frame = 0;
  return h;
}

// The detection's evidence: 5 outliers on object landmarks 0-4 that share the true motion.
MotionEvidence Evidence(const Scene& s, Rng* rng) {
  MotionEvidence e;
  for (int i = 0; i < 5; ++i) {
    const Eigen::Vector3d q =
        s.p[static_cast<size_t>(i)] + Eigen::Vector3d(rng->Normal(0, 0.003), 0, 0);
    e.in_objectmap.push_back(q);
    e.in_static.push_back(s.truth * q + Eigen::Vector3d(0, rng->Normal(0, 0.003), 0));
  }
  return e;
}

// The detection's motion from 3 outliers: 1 cm and 2 deg off.
Rigid3 Prior(const Scene& s) {
  return Rigid3(Eigen::Quaterniond(Eigen::AngleAxisd(2.0 * M_PI / 180, Eigen::Vector3d::UnitX())),
                Eigen::Vector3d(0.01, 0, 0)) *
         s.truth;
}

double TranslationError(const Rigid3& a, const Rigid3& b) {
  return (a.translation - b.translation).norm();
}

TEST(HistoryRefit, FindsTheOldPlaceFromAllItsLandmarksAndAgreesWithTheDetection) {
  const Scene s = MakeScene(3);
  Rng rng(5);
  std::vector<HistoryPoint> history;
  for (int i = 0; i < kLandmarks; ++i) history.push_back(At(s, i, s.truth, &rng));
  const MotionEvidence e = Evidence(s, &rng);
  HistoryRefitOptions o;
  o.seed = 11;
  const HistoryRefit r = RefitBeforeMotion(history, s.object, e, Prior(s), o);
  ASSERT_TRUE(r.static_from_objectmap.has_value());
  EXPECT_FALSE(r.rejected);
  EXPECT_EQ(r.pairs, kLandmarks);
  EXPECT_GE(static_cast<int>(r.inliers.size()), kLandmarks - 2);
  EXPECT_EQ(r.evidence, 5);
  EXPECT_EQ(r.evidence_fitting, 5);
  // Far better than the detection's 1 cm / 2 deg (2 mm noise on 24 points within 5 cm of the
  // centre leaves about 0.5 deg).
  EXPECT_LT(TranslationError(*r.static_from_objectmap, s.truth), 0.003);
  EXPECT_LT(r.static_from_objectmap->rotation.angularDistance(s.truth.rotation), 1.0 * M_PI / 180);
  // The same inputs and seed give the same fit.
  const HistoryRefit again = RefitBeforeMotion(history, s.object, e, Prior(s), o);
  ASSERT_TRUE(again.static_from_objectmap.has_value());
  EXPECT_EQ(again.static_from_objectmap->Matrix(), r.static_from_objectmap->Matrix());
  EXPECT_EQ(again.inliers, r.inliers);
}

TEST(HistoryRefit, RejectsAFitToTwinsThatTheDetectionsOutliersDisagreeWith) {
  const Scene s = MakeScene(4);
  Rng rng(6);
  // Four landmarks at the old place, twenty at a repeated texture's twin 4 cm along x (within the
  // 5 cm the pipeline gathers history points from): the fit with the most pairs is the twin's.
  const Rigid3 twin = Rigid3(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0.04, 0, 0)) * s.truth;
  std::vector<HistoryPoint> history;
  for (int i = 0; i < 4; ++i) history.push_back(At(s, i, s.truth, &rng));
  for (int i = 4; i < kLandmarks; ++i) history.push_back(At(s, i, twin, &rng));
  const MotionEvidence e = Evidence(s, &rng);
  HistoryRefitOptions o;
  o.seed = 11;
  // Without the detection's evidence the refit goes to the twin: what the guard is for.
  const HistoryRefit unguarded =
      RefitBeforeMotion(history, s.object, MotionEvidence{}, Prior(s), o);
  ASSERT_TRUE(unguarded.static_from_objectmap.has_value());
  EXPECT_GT(TranslationError(*unguarded.static_from_objectmap, s.truth), 0.03);
  EXPECT_LT(TranslationError(*unguarded.static_from_objectmap, twin), 0.005);
  // With it, the fit is rejected: none of the five outliers is within 3 cm under it.
  const HistoryRefit r = RefitBeforeMotion(history, s.object, e, Prior(s), o);
  EXPECT_TRUE(r.rejected);
  EXPECT_FALSE(r.static_from_objectmap.has_value());
  EXPECT_EQ(r.evidence, 5);
  EXPECT_EQ(r.evidence_fitting, 0);
  EXPECT_GE(static_cast<int>(r.inliers.size()), o.min_inliers);
}

// The guard's boundary: a refit to the old place is kept while more than half of the detection's
// outliers fit it, rejected at half; with fewer than kMinGuardEvidence outliers it is not checked.
TEST(HistoryRefit, KeptWhileMoreThanHalfOfTheDetectionsOutliersFit) {
  const Scene s = MakeScene(8);
  Rng rng(9);
  std::vector<HistoryPoint> history;
  for (int i = 0; i < kLandmarks; ++i) history.push_back(At(s, i, s.truth, &rng));
  // Evidence on landmarks 0-3; the first `off` of them matched 6 cm away (beyond the 3 cm tol).
  const auto evidence = [&](int pairs, int off) {
    MotionEvidence e;
    for (int i = 0; i < pairs; ++i) {
      e.in_objectmap.push_back(s.p[static_cast<size_t>(i)]);
      e.in_static.push_back(s.truth * s.p[static_cast<size_t>(i)] +
                            Eigen::Vector3d(i < off ? 0.06 : 0.0, 0, 0));
    }
    return e;
  };
  HistoryRefitOptions o;
  o.seed = 2;
  HistoryRefit r = RefitBeforeMotion(history, s.object, evidence(4, 1), s.truth, o);
  EXPECT_EQ(r.evidence_fitting, 3);
  EXPECT_FALSE(r.rejected);
  EXPECT_TRUE(r.static_from_objectmap.has_value());
  r = RefitBeforeMotion(history, s.object, evidence(4, 2), s.truth, o);
  EXPECT_EQ(r.evidence_fitting, 2);
  EXPECT_TRUE(r.rejected);
  EXPECT_FALSE(r.static_from_objectmap.has_value());
  // Two outliers, neither fitting: too few to judge a refit that 20 pairs support.
  r = RefitBeforeMotion(history, s.object, evidence(kMinGuardEvidence - 1, 2), s.truth, o);
  EXPECT_EQ(r.evidence_fitting, 0);
  EXPECT_FALSE(r.rejected);
  EXPECT_TRUE(r.static_from_objectmap.has_value());
}

TEST(HistoryRefit, TooFewFittingPairsKeepTheDetectionsMotion) {
  const Scene s = MakeScene(5);
  Rng rng(7);
  std::vector<HistoryPoint> history;
  for (int i = 0; i < 5; ++i) history.push_back(At(s, i, s.truth, &rng));  // 5 < min_inliers 6
  const HistoryRefit r = RefitBeforeMotion(history, s.object, Evidence(s, &rng), Prior(s), {});
  EXPECT_FALSE(r.static_from_objectmap.has_value());
  EXPECT_FALSE(r.rejected);
  EXPECT_EQ(r.pairs, 5);
}

}  // namespace
}  // namespace jr
