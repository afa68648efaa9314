#include "registration/registration.h"

#include <gtest/gtest.h>

#include <cstring>

#include "registration/synthetic.h"

namespace jr {
namespace {

using test::RotationErrorDeg;
using test::TranslationError;

PointMeasurement Observe(const Intrinsics& K, const Eigen::Vector3d& p_in_camera, Rng& rng,
                         bool depth) {
  PointMeasurement m;
  const double z = p_in_camera.z() + rng.Normal(0.0, DepthSigma(p_in_camera.z()));
  m.uv = K.Project(p_in_camera);
  m.has_depth = depth;
  if (depth) {
    m.p_in_camera = K.Backproject(m.uv.x(), m.uv.y(), z);
    m.sigma_z = DepthSigma(z);
  }
  return m;
}

std::vector<float> RandomVlad(Rng& rng, int dim = 64) {
  std::vector<float> v(dim);
  double n = 0;
  for (auto& x : v) {
    x = static_cast<float>(rng.Normal());
    n += x * x;
  }
  for (auto& x : v) x /= static_cast<float>(std::sqrt(n));
  return v;
}

std::vector<float> NoisyVlad(Rng& rng, const std::vector<float>& v, double sigma) {
  std::vector<float> out = v;
  double n = 0;
  for (auto& x : out) {
    x += static_cast<float>(rng.Normal(0.0, sigma));
    n += x * x;
  }
  for (auto& x : out) x /= static_cast<float>(std::sqrt(n));
  return out;
}

// Static map seen by a frame: 400 landmarks, the frame sees 300 of them plus 150 measurements
// without a landmark, and three planes.
TEST(RegisterFrame, StaticSceneWithPlanesAndUnmatchedMeasurements) {
  Rng rng(11);
  const Intrinsics K;
  const Rigid3 map_from_camera = test::RandomPose(rng, 30.0, 0.5);
  LandmarkSet map;
  FrameFeatures frame;
  map.descriptors = test::RandomDescriptors(rng, 400);
  std::vector<int> rows;
  for (int i = 0; i < 400; ++i) {
    Eigen::Vector2d uv;
    double z;
    PointLandmark l;
    test::RandomVisiblePoint(rng, K, map_from_camera, &uv, &z, &l.p_in_map);
    l.id = 5000 + i;
    map.points.push_back(l);
    if (i < 300) {
      frame.points.push_back(Observe(K, K.Backproject(uv.x(), uv.y(), z), rng, i % 5 != 0));
      rows.push_back(i);
    }
  }
  cv::Mat d = test::PerturbDescriptors(rng, map.descriptors.rowRange(0, 300), 5.0);
  cv::vconcat(d, test::RandomDescriptors(rng, 150), frame.descriptors);
  for (int i = 0; i < 150; ++i) {
    Eigen::Vector2d uv;
    double z;
    Eigen::Vector3d p;
    test::RandomVisiblePoint(rng, K, map_from_camera, &uv, &z, &p);
    frame.points.push_back(Observe(K, K.Backproject(uv.x(), uv.y(), z), rng, true));
  }
  const Eigen::Vector3d normals[3] = {{0, -1, -0.2}, {1, 0, -0.5}, {-0.4, 0.3, -1}};
  for (int i = 0; i < 3; ++i) {
    PlaneMeasurement p;
    p.normal = normals[i].normalized();
    p.d = 1.0 + i;
    frame.planes.push_back(p);
    PlaneLandmark l = test::PlaneToMap(p, map_from_camera);
    l.id = 77 + i;
    map.planes.push_back(l);
  }
  map.Check();
  FrameRegistrationOptions o;
  const RegistrationResult r = RegisterFrame(frame, K, map, o, 3);
  ASSERT_TRUE(r.success) << r.reason;
  EXPECT_LT(TranslationError(r.map_from_camera, map_from_camera), 0.005);
  EXPECT_LT(RotationErrorDeg(r.map_from_camera, map_from_camera), 0.3);
  EXPECT_EQ(r.plane_inliers.size(), 3u);
  for (const auto& pl : r.plane_inliers) EXPECT_EQ(pl.landmark, 77 + pl.measurement);
  int wrong = 0;
  for (const auto& m : r.point_inliers)
    wrong += m.measurement >= 300 || m.landmark != 5000 + m.measurement;
  EXPECT_EQ(wrong, 0);
  EXPECT_GE(r.point_inliers.size(), 280u);
  EXPECT_GT(r.timings.total_ms, 0.0);

  // Guided by a predicted pose (10 cm, 3 deg off) the same frame registers too.
  FrameRegistrationOptions g;
  g.guided_when_predicted = true;
  g.projection.radius_px = 40;
  const RegistrationResult rg =
      RegisterFrame(frame, K, map, g, 3, map_from_camera * test::RandomPose(rng, 3.0, 0.05));
  ASSERT_TRUE(rg.success) << rg.reason;
  EXPECT_LT(TranslationError(rg.map_from_camera, map_from_camera), 0.005);

  // Determinism, bit for bit.
  const RegistrationResult r2 = RegisterFrame(frame, K, map, o, 3);
  EXPECT_EQ(0, std::memcmp(r.map_from_camera.translation.data(),
                           r2.map_from_camera.translation.data(), 3 * sizeof(double)));
  EXPECT_EQ(0, std::memcmp(r.map_from_camera.rotation.coeffs().data(),
                           r2.map_from_camera.rotation.coeffs().data(), 4 * sizeof(double)));
  EXPECT_EQ(r.point_inliers.size(), r2.point_inliers.size());
}

TEST(RegisterFrame, BadInputThrows) {
  FrameFeatures frame;
  frame.points.resize(3);
  frame.descriptors = cv::Mat(2, 128, CV_32F, cv::Scalar(0));
  LandmarkSet map;
  EXPECT_THROW(RegisterFrame(frame, Intrinsics{}, map, {}, 1), Error);
  LandmarkSet bad;
  bad.points.resize(2);
  bad.descriptors = cv::Mat(1, 128, CV_32F);
  EXPECT_THROW(bad.Check(), Error);
}

// A small object (30 of 330 measurements, < 10%) rotated abruptly by 90 deg about the viewing
// axis. The static background repeats the object's texture (each background descriptor is a
// noisier copy of an object descriptor), so matching the whole frame against the object map
// gives mostly wrong matches: frame-based registration fails the 0.4 inlier ratio; guided by
// the old pose it finds nothing. Segment-based registration retrieves the object segment by
// VLAD, registers it, and the prediction-based refinement also finds the object's 2D points,
// which lie outside every segment.
TEST(RegisterSegments, FindsSmallObjectAfterAbruptRotationWhereFrameBasedFails) {
  Rng rng(21);
  const Intrinsics K;
  // Object: two faces of a 20 cm box, 25 3D points (one frame segment) + 5 points without depth.
  std::vector<Eigen::Vector3d> obj;
  for (int i = 0; i < 30; ++i) {
    if (i % 2 == 0)
      obj.emplace_back(rng.Uniform(-0.1, 0.1), rng.Uniform(-0.1, 0.1), -0.1);
    else
      obj.emplace_back(rng.Uniform(-0.1, 0.1), -0.1, rng.Uniform(-0.1, 0.1));
  }
  LandmarkSet object_map;
  object_map.descriptors = test::RandomDescriptors(rng, 30);
  for (int i = 0; i < 30; ++i) object_map.points.push_back({100 + i, obj[i]});
  MapSegment face;
  face.id = 7;
  for (int i = 0; i < 30; ++i) face.point_ids.push_back(100 + i);
  face.vlad = RandomVlad(rng);
  MapSegment other;
  other.id = 8;
  other.point_ids = {100, 101, 102};
  other.vlad = RandomVlad(rng);
  object_map.segments = {face, other};
  object_map.Check();

  // camera_from_object before and after a 90 deg turn about the optical axis through the object.
  const Eigen::Vector3d centre(0.3, 0.1, 1.5);
  const Rigid3 camera_from_object_old(QuatFromRpyDeg(-30, 20, 0), centre);
  const Rigid3 spin(Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ())),
                    Eigen::Vector3d::Zero());
  const Rigid3 camera_from_object = Rigid3(Eigen::Quaterniond::Identity(), centre) * spin *
                                    Rigid3(Eigen::Quaterniond::Identity(), -centre) *
                                    camera_from_object_old;
  const Rigid3 object_from_camera = camera_from_object.Inverse();

  FrameFeatures frame;
  std::vector<cv::Mat> rows;
  Segment object_segment;
  object_segment.vlad = NoisyVlad(rng, face.vlad, 0.02);
  for (int i = 0; i < 30; ++i) {
    const bool depth = i < 25;
    if (depth) object_segment.points.push_back(static_cast<int>(frame.points.size()));
    frame.points.push_back(Observe(K, camera_from_object * obj[i], rng, depth));
    rows.push_back(test::PerturbDescriptors(rng, object_map.descriptors.row(i), 3.0));
  }
  frame.segments.push_back(object_segment);
  // Static background: 300 points in 6 depth segments, descriptors copy the object's texture.
  for (int s = 0; s < 6; ++s) {
    Segment seg;
    seg.vlad = RandomVlad(rng);
    for (int i = 0; i < 50; ++i) {
      Eigen::Vector2d uv;
      double z;
      Eigen::Vector3d p;
      test::RandomVisiblePoint(rng, K, Rigid3(), &uv, &z, &p);
      seg.points.push_back(static_cast<int>(frame.points.size()));
      frame.points.push_back(Observe(K, p, rng, true));
      rows.push_back(
          test::PerturbDescriptors(rng, object_map.descriptors.row(rng.UniformInt(30)), 7.0));
    }
    frame.segments.push_back(seg);
  }
  cv::vconcat(rows, frame.descriptors);
  for (size_t s = 0; s < frame.segments.size(); ++s)
    for (int p : frame.segments[s].points) frame.points[p].segment = static_cast<int>(s);
  ASSERT_LE(30.0 / frame.points.size(), 0.1);

  const RegistrationResult whole = RegisterFrame(frame, K, object_map, {}, 5);
  EXPECT_FALSE(whole.success);
  EXPECT_GT(whole.num_matched, 250);  // the repeated texture matched
  FrameRegistrationOptions guided;
  guided.guided_when_predicted = true;
  const RegistrationResult tracked =
      RegisterFrame(frame, K, object_map, guided, 5, camera_from_object_old.Inverse());
  EXPECT_FALSE(tracked.success);

  const SegmentRegistrationResult seg = RegisterSegments(frame, K, object_map, {}, 5);
  ASSERT_TRUE(seg.registration.success) << seg.registration.reason;
  EXPECT_LT(TranslationError(seg.registration.map_from_camera, object_from_camera), 0.01);
  EXPECT_LT(RotationErrorDeg(seg.registration.map_from_camera, object_from_camera), 1.0);
  EXPECT_EQ(seg.matched_segments, std::vector<int>{0});
  ASSERT_GE(seg.chosen_attempt, 0);
  EXPECT_EQ(seg.attempts[seg.chosen_attempt].frame_segment, 0);
  EXPECT_EQ(seg.attempts[seg.chosen_attempt].map_segment, 7);
  int object_inliers = 0, outside_segment = 0, wrong = 0;
  for (const auto& m : seg.registration.point_inliers) {
    if (m.measurement < 30 && m.landmark == 100 + m.measurement)
      ++object_inliers;
    else
      ++wrong;
    outside_segment += frame.points[m.measurement].segment < 0;
  }
  EXPECT_GE(object_inliers, 27);
  EXPECT_LE(wrong, 1);
  EXPECT_GE(outside_segment, 4);  // the 2D object points, found by the prediction-based step
  // Deterministic.
  const SegmentRegistrationResult again = RegisterSegments(frame, K, object_map, {}, 5);
  EXPECT_EQ(0,
            std::memcmp(seg.registration.map_from_camera.translation.data(),
                        again.registration.map_from_camera.translation.data(), 3 * sizeof(double)));
}

// A turning object's face seen now spans two keyframes' segments, each holding five of its ten
// landmarks: one map segment alone gives fewer matches than segment_ransac.min_inliers (6), the
// union of the top_k retrieved map segments (union_of_top_k) gives all ten.
TEST(RegisterSegments, UnionOfTopKFindsAFaceSplitOverTwoMapSegments) {
  Rng rng(33);
  const Intrinsics K;
  std::vector<Eigen::Vector3d> obj;
  for (int i = 0; i < 10; ++i)
    obj.emplace_back(rng.Uniform(-0.1, 0.1), rng.Uniform(-0.1, 0.1), rng.Uniform(-0.1, 0.1));
  LandmarkSet object_map;
  object_map.descriptors = test::RandomDescriptors(rng, 10);
  for (int i = 0; i < 10; ++i) object_map.points.push_back({200 + i, obj[i]});
  const std::vector<float> face_vlad = RandomVlad(rng);
  MapSegment first, second;
  first.id = 3;
  second.id = 4;
  for (int i = 0; i < 10; ++i) (i < 5 ? first : second).point_ids.push_back(200 + i);
  first.vlad = NoisyVlad(rng, face_vlad, 0.02);
  second.vlad = NoisyVlad(rng, face_vlad, 0.02);
  object_map.segments = {first, second};
  object_map.Check();

  const Rigid3 camera_from_object(QuatFromRpyDeg(10, -25, 40), Eigen::Vector3d(0.1, -0.05, 1.2));
  FrameFeatures frame;
  std::vector<cv::Mat> rows;
  Segment face;
  face.vlad = NoisyVlad(rng, face_vlad, 0.02);
  for (int i = 0; i < 10; ++i) {
    face.points.push_back(static_cast<int>(frame.points.size()));
    frame.points.push_back(Observe(K, camera_from_object * obj[i], rng, true));
    frame.points.back().segment = 0;
    rows.push_back(test::PerturbDescriptors(rng, object_map.descriptors.row(i), 3.0));
  }
  frame.segments.push_back(face);
  cv::vconcat(rows, frame.descriptors);

  const SegmentRegistrationOptions per_segment;  // the default: the paper's registration
  ASSERT_FALSE(per_segment.union_of_top_k);
  const SegmentRegistrationResult alone = RegisterSegments(frame, K, object_map, per_segment, 9);
  ASSERT_EQ(alone.attempts.size(), 2u);
  for (const SegmentAttempt& a : alone.attempts) {
    EXPECT_FALSE(a.success);
    EXPECT_LE(a.num_matched, 5);
  }
  EXPECT_FALSE(alone.registration.success);

  SegmentRegistrationOptions with_union;
  with_union.union_of_top_k = true;
  const SegmentRegistrationResult seg = RegisterSegments(frame, K, object_map, with_union, 9);
  ASSERT_EQ(seg.attempts.size(), 3u);
  const SegmentAttempt& u = seg.attempts.back();
  EXPECT_EQ(u.map_segment, -1);
  EXPECT_TRUE(u.success) << u.reason;
  EXPECT_EQ(u.num_matched, 10);
  ASSERT_TRUE(seg.registration.success) << seg.registration.reason;
  EXPECT_EQ(seg.chosen_attempt, 2);
  EXPECT_EQ(seg.matched_segments, std::vector<int>{0});
  const Rigid3 object_from_camera = camera_from_object.Inverse();
  EXPECT_LT(TranslationError(seg.registration.map_from_camera, object_from_camera), 0.01);
  EXPECT_LT(RotationErrorDeg(seg.registration.map_from_camera, object_from_camera), 1.0);
  int right = 0;
  for (const auto& m : seg.registration.point_inliers) right += m.landmark == 200 + m.measurement;
  EXPECT_GE(right, 9);
}

}  // namespace
}  // namespace jr
