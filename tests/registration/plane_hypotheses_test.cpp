// Plane-triplet pose hypotheses (relocalising a polyhedral object after a large rotation).
#include "registration/plane_hypotheses.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "registration/synthetic.h"

namespace jr {
namespace {

using test::RotationErrorDeg;
using test::TranslationError;

// A box of half extents (0.10, 0.075, 0.05) m centred at the origin of the map frame; its plane
// landmarks are the top and three sides (outward normals, n.x + d = 0).
std::vector<PlaneLandmark> BoxLandmarks() {
  std::vector<PlaneLandmark> l(4);
  const Eigen::Vector3d n[4] = {{0, 0, 1}, {1, 0, 0}, {0, 1, 0}, {-1, 0, 0}};
  const double h[4] = {0.05, 0.10, 0.075, 0.10};
  for (int i = 0; i < 4; ++i) {
    l[i].id = 10 + i;
    l[i].normal = n[i];
    l[i].d = -h[i];
  }
  return l;
}

// The map plane (n, d) with a point on it, seen from a camera at map_from_camera.
PlaneMeasurement Observe(const Eigen::Vector3d& n, double d, const Eigen::Vector3d& point_in_map,
                         const Rigid3& map_from_camera, int pixels) {
  PlaneMeasurement m;
  m.normal = map_from_camera.R().transpose() * n;
  m.d = d + n.dot(map_from_camera.translation);
  if (m.d < 0) {  // measurements face the camera
    m.normal = -m.normal;
    m.d = -m.d;
  }
  m.centroid = map_from_camera.Inverse() * point_in_map;
  m.pixel_count = pixels;
  return m;
}

struct PlaneHypothesesTest : ::testing::Test {
  // The camera above and in front of the +x/+y corner: it sees the top, +x and +y faces.
  Rigid3 truth = LookAt({0.8, 0.6, 0.7}, {0, 0, 0}, {0, 0, 1});
  std::vector<PlaneLandmark> landmarks = BoxLandmarks();
  std::vector<PlaneMeasurement> frame;
  std::vector<int> all;
  void SetUp() override {
    frame.push_back(Observe({0, 0, 1}, 0.05, {0.5, 0.5, -0.05}, truth, 90000));  // the table
    frame.push_back(Observe({0, 0, 1}, -0.05, {0, 0, 0.05}, truth, 3000));       // top
    frame.push_back(Observe({1, 0, 0}, -0.10, {0.10, 0, 0}, truth, 2000));       // +x side
    frame.push_back(Observe({0, 1, 0}, -0.075, {0, 0.075, 0}, truth, 1500));     // +y side
    frame.push_back(Observe({0, -1, 0}, 2.5, {0, 2.5, 1}, truth, 50000));        // a far wall
    for (int i = 0; i < static_cast<int>(frame.size()); ++i) all.push_back(i);
  }
  bool Contains(const std::vector<PlaneHypothesis>& hyps, const Rigid3& T) const {
    for (const PlaneHypothesis& h : hyps) {
      if (TranslationError(h.map_from_camera, T) < 1e-6 &&
          RotationErrorDeg(h.map_from_camera, T) < 1e-4) {
        return true;
      }
    }
    return false;
  }
};

TEST_F(PlaneHypothesesTest, TheTruePoseIsAmongTheHypothesesWithItsFaceAssociation) {
  const auto hyps = PlaneTripletHypotheses(frame, all, landmarks, Eigen::Vector3d::Zero(), {});
  ASSERT_FALSE(hyps.empty());
  EXPECT_TRUE(Contains(hyps, truth));
  for (const PlaneHypothesis& h : hyps) {
    if (TranslationError(h.map_from_camera, truth) > 1e-6) continue;
    for (int q = 0; q < 3; ++q) {  // frame planes 1, 2, 3 are landmarks 0, 1, 2
      EXPECT_EQ(h.landmarks[q], h.frame_planes[q] - 1);
    }
  }
  // Neither the table nor the far wall is one of the box's faces in any kept hypothesis: the
  // map centroid would not lie behind them within the distance bound.
  for (const PlaneHypothesis& h : hyps) {
    for (int q = 0; q < 3; ++q) {
      EXPECT_NE(h.frame_planes[q], 4);
    }
  }
  // Deterministic.
  const auto again = PlaneTripletHypotheses(frame, all, landmarks, Eigen::Vector3d::Zero(), {});
  ASSERT_EQ(again.size(), hyps.size());
  for (size_t i = 0; i < hyps.size(); ++i) {
    EXPECT_EQ(again[i].frame_planes, hyps[i].frame_planes);
    EXPECT_EQ(again[i].landmarks, hyps[i].landmarks);
  }
}

TEST_F(PlaneHypothesesTest, TheTruePoseSurvivesPlaneNoise) {
  // Normals off by about 1 degree and offsets by 3 mm, as the plane fits of small faces are.
  std::vector<PlaneMeasurement> noisy = frame;
  const Eigen::Vector3d tilt[5] = {
      {0.01, 0, 0}, {0, 0.015, 0}, {-0.01, 0.01, 0}, {0, 0, 0.015}, {0, 0, 0}};
  for (size_t i = 0; i < noisy.size(); ++i) {
    noisy[i].normal = (noisy[i].normal + tilt[i]).normalized();
    noisy[i].d += (i % 2 ? 0.003 : -0.003);
  }
  const auto hyps = PlaneTripletHypotheses(noisy, all, landmarks, Eigen::Vector3d::Zero(), {});
  bool near = false;
  for (const PlaneHypothesis& h : hyps) {
    near = near || (TranslationError(h.map_from_camera, truth) < 0.02 &&
                    RotationErrorDeg(h.map_from_camera, truth) < 2.0);
  }
  EXPECT_TRUE(near);
}

TEST_F(PlaneHypothesesTest, AMapCentroidInFrontOfTheFacesRejectsTheTrueAssociation) {
  // The same faces, but the map's points would lie between the faces and the camera.
  const Eigen::Vector3d in_front = truth * Eigen::Vector3d(0, 0, 0.4);
  const auto hyps = PlaneTripletHypotheses(frame, all, landmarks, in_front, {});
  EXPECT_FALSE(Contains(hyps, truth));
}

TEST_F(PlaneHypothesesTest, AnglesThatNoRigidMotionKeepsGiveNoHypothesis) {
  // Three frame planes 60 degrees apart cannot be the box's perpendicular faces.
  std::vector<PlaneMeasurement> wedge(3);
  for (int i = 0; i < 3; ++i) {
    const double a = i * 60.0 * M_PI / 180.0;
    wedge[i].normal = Eigen::Vector3d(std::sin(a) * 0.5, 0.3 * i - 0.3, -1).normalized();
    wedge[i].d = 1.0;
    wedge[i].centroid = Eigen::Vector3d(0, 0, 1);
    wedge[i].pixel_count = 1000;
  }
  PlaneHypothesisOptions o;
  o.max_centroid_distance_m = 10.0;  // only the angle test can reject
  EXPECT_TRUE(
      PlaneTripletHypotheses(wedge, {0, 1, 2}, landmarks, Eigen::Vector3d::Zero(), o).empty());
}

TEST_F(PlaneHypothesesTest, TooFewPlanesGiveNothingAndBadIndicesAreErrors) {
  EXPECT_TRUE(
      PlaneTripletHypotheses(frame, {1, 2}, landmarks, Eigen::Vector3d::Zero(), {}).empty());
  const std::vector<PlaneLandmark> two(landmarks.begin(), landmarks.begin() + 2);
  EXPECT_TRUE(PlaneTripletHypotheses(frame, all, two, Eigen::Vector3d::Zero(), {}).empty());
  EXPECT_THROW(PlaneTripletHypotheses(frame, {0, 1, 9}, landmarks, Eigen::Vector3d::Zero(), {}),
               Error);
  PlaneHypothesisOptions bad;
  bad.max_frame_planes = 2;
  EXPECT_THROW(PlaneTripletHypotheses(frame, all, landmarks, Eigen::Vector3d::Zero(), bad), Error);
}

TEST_F(PlaneHypothesesTest, APlanePairAndOnePointGiveTheTruePose) {
  // Only the top and the +x side in view: no triplet, but the pair (top, +x) with the landmarks
  // (0, 1) is a candidate, and with one point of the box it fixes the pose.
  const std::vector<int> two_faces = {0, 1, 2, 4};  // table, top, +x side, far wall
  EXPECT_TRUE(
      PlaneTripletHypotheses(frame, two_faces, landmarks, Eigen::Vector3d::Zero(), {}).empty());
  const std::vector<PlanePair> pairs = PlanePairCandidates(frame, two_faces, landmarks, {}, 1000);
  const PlanePair* right = nullptr;
  for (const PlanePair& p : pairs) {
    if (p.frame_planes == std::array<int, 2>{1, 2} && p.landmarks == std::array<int, 2>{0, 1}) {
      right = &p;
    }
    // The table and the top are parallel: their rotation about the normal is free, never a pair.
    EXPECT_FALSE((p.frame_planes[0] == 0 && p.frame_planes[1] == 1) ||
                 (p.frame_planes[0] == 1 && p.frame_planes[1] == 0));
    EXPECT_LE(p.angle_mismatch_deg, PlaneHypothesisOptions{}.max_angle_mismatch_deg);
  }
  ASSERT_NE(right, nullptr);
  EXPECT_NEAR(right->angle_mismatch_deg, 0.0, 1e-9);
  Plane3 pc[2], pm[2];
  for (int q = 0; q < 2; ++q) {
    const PlaneMeasurement& m = frame[static_cast<size_t>(right->frame_planes[q])];
    pc[q] = {m.normal, m.d};
    pm[q] = {landmarks[static_cast<size_t>(right->landmarks[q])].normal,
             landmarks[static_cast<size_t>(right->landmarks[q])].d};
  }
  const Eigen::Vector3d corner_in_map(0.10, -0.075, 0.05);  // on both faces' edge
  const std::optional<Rigid3> T =
      Solve1Point2Planes(truth.Inverse() * corner_in_map, corner_in_map, pc, pm, {});
  ASSERT_TRUE(T.has_value());
  EXPECT_LT(TranslationError(*T, truth), 1e-9);
  EXPECT_LT(RotationErrorDeg(*T, truth), 1e-6);
}

TEST_F(PlaneHypothesesTest, PlanePairsAreOrderedByTheirSmallerPlaneAndCapped) {
  const std::vector<PlanePair> pairs = PlanePairCandidates(frame, all, landmarks, {}, 1000);
  ASSERT_GT(pairs.size(), 4u);
  auto smaller = [&](const PlanePair& p) {
    return std::min(frame[static_cast<size_t>(p.frame_planes[0])].pixel_count,
                    frame[static_cast<size_t>(p.frame_planes[1])].pixel_count);
  };
  for (size_t i = 1; i < pairs.size(); ++i) {
    EXPECT_GE(smaller(pairs[i - 1]), smaller(pairs[i]));
    if (smaller(pairs[i - 1]) == smaller(pairs[i])) {
      EXPECT_LE(pairs[i - 1].angle_mismatch_deg, pairs[i].angle_mismatch_deg);
    }
  }
  const std::vector<PlanePair> capped = PlanePairCandidates(frame, all, landmarks, {}, 3);
  ASSERT_EQ(capped.size(), 3u);
  for (size_t i = 0; i < capped.size(); ++i) {  // the first of the full list, deterministic
    EXPECT_EQ(capped[i].frame_planes, pairs[i].frame_planes);
    EXPECT_EQ(capped[i].landmarks, pairs[i].landmarks);
  }
  EXPECT_TRUE(PlanePairCandidates(frame, {1}, landmarks, {}, 10).empty());
  const std::vector<PlaneLandmark> one(landmarks.begin(), landmarks.begin() + 1);
  EXPECT_TRUE(PlanePairCandidates(frame, all, one, {}, 10).empty());
  EXPECT_THROW(PlanePairCandidates(frame, all, landmarks, {}, 0), Error);
  EXPECT_THROW(PlanePairCandidates(frame, {0, 9}, landmarks, {}, 10), Error);
}

}  // namespace
}  // namespace jr
