// Algorithm 1 generalised to several object maps, on hand-made registration results.
#include <gtest/gtest.h>

#include "pipeline/pipeline.h"

namespace jr {
namespace {

// Points 0,1 in segment 0 (a plane segment with plane 0), points 2,3 in segment 1, point 4 a
// 3D point outside every segment, point 5 a 2D point.
FrameFeatures Frame() {
  FrameFeatures f;
  f.points.resize(6);
  for (int i = 0; i < 5; ++i) f.points[static_cast<size_t>(i)].has_depth = true;
  f.points[0].segment = f.points[1].segment = 0;
  f.points[2].segment = f.points[3].segment = 1;
  f.planes.resize(1);
  f.planes[0].segment = 0;
  f.segments.resize(2);
  f.segments[0].kind = Segment::Kind::kPlane;
  f.segments[0].plane = 0;
  f.segments[0].points = {0, 1};
  f.segments[1].points = {2, 3};
  return f;
}

ObjectClaims Claims(MapId map, int inliers, std::vector<int> matched_segments,
                    std::vector<int> point_inliers, std::vector<int> plane_inliers = {}) {
  ObjectClaims c;
  c.map = map;
  c.success = true;
  c.num_inliers = inliers;
  c.matched_segments = std::move(matched_segments);
  c.point_inliers = std::move(point_inliers);
  c.plane_inliers = std::move(plane_inliers);
  return c;
}

TEST(Classification, MatchedSegmentThenInlierThenStatic) {
  const FrameFeatures f = Frame();
  // Map 1 matched segment 0 and has point 2 as inlier; map 2 has points 2 and 4 as inliers and
  // more inliers overall.
  const Classification c =
      ClassifyMeasurements(f, true, {Claims(1, 5, {0}, {2}), Claims(2, 9, {}, {2, 4})});
  EXPECT_EQ(c.point_map, (std::vector<int>{1, 1, 2, 0, 2, 0}));
  EXPECT_EQ(c.plane_map, (std::vector<int>{1}));
}

TEST(Classification, MatchedSegmentBeatsAnInlierOfABiggerMap) {
  const FrameFeatures f = Frame();
  const Classification c =
      ClassifyMeasurements(f, true, {Claims(1, 5, {0}, {}), Claims(2, 50, {}, {0, 1, 3}, {0})});
  EXPECT_EQ(c.point_map, (std::vector<int>{1, 1, 0, 2, 0, 0}));
  EXPECT_EQ(c.plane_map, (std::vector<int>{1}));
}

TEST(Classification, TwoMatchedSegmentClaimsMoreInliersWin) {
  const FrameFeatures f = Frame();
  const Classification c =
      ClassifyMeasurements(f, true, {Claims(1, 5, {1}, {}), Claims(2, 6, {1}, {})});
  EXPECT_EQ(c.point_map[2], 2);
  EXPECT_EQ(c.point_map[3], 2);
  // Order of the maps does not matter.
  const Classification d =
      ClassifyMeasurements(f, true, {Claims(2, 6, {1}, {}), Claims(1, 5, {1}, {})});
  EXPECT_EQ(c.point_map, d.point_map);
}

TEST(Classification, FailedRegistrationsClaimNothingAndLostStaticLeavesUnassigned) {
  const FrameFeatures f = Frame();
  ObjectClaims failed = Claims(1, 100, {0, 1}, {0, 1, 2, 3, 4, 5}, {0});
  failed.success = false;
  const Classification c = ClassifyMeasurements(f, true, {failed});
  EXPECT_EQ(c.point_map, (std::vector<int>(6, 0)));
  const Classification lost = ClassifyMeasurements(f, false, {Claims(1, 5, {}, {4})});
  EXPECT_EQ(lost.point_map, (std::vector<int>{-1, -1, -1, -1, 1, -1}));
  EXPECT_EQ(lost.plane_map, (std::vector<int>{-1}));
}

// One depth segment over an object (x < 0) and the static surface it touches (x > 0): points 0-2
// inliers of object map 1, 3-4 static inliers, 5 next to an object point, 6 next to the static
// inliers (8 mm) and 1.7 cm from an object point, 7 far from everything, 8 a 2D point. The
// object points lie at x = -0.021 and x = 0.005 (the contact).
FrameFeatures MixedFrame() {
  FrameFeatures f;
  const double x[] = {-0.05, -0.04, -0.03, 0.03, 0.04, -0.02, 0.022, -0.30, 0.0};
  f.points.resize(9);
  f.segments.resize(1);
  for (int i = 0; i < 9; ++i) {
    PointMeasurement& p = f.points[static_cast<size_t>(i)];
    p.has_depth = i < 8;
    p.p_in_camera = Eigen::Vector3d(x[i], 0.0, 1.0);
    p.segment = 0;
    f.segments[0].points.push_back(i);
  }
  return f;
}

const std::vector<Eigen::Vector3d> kMixedObjectPoints = {{-0.021, 0.0, 1.0}, {0.005, 0.0, 1.0}};

TEST(Classification, MixedSegmentSplitsByNearestObjectLandmarkAndStaticInlier) {
  const FrameFeatures f = MixedFrame();
  Classification c;
  c.point_map = {1, 1, 1, 0, 0, 0, 0, 0, 0};
  SplitMixedSegment(f, f.segments[0], 1, {3, 4}, {0, 1, 2}, kMixedObjectPoints, kMixedObjectPoints,
                    0.02, 3, &c);
  // 5 joins (object point 1 mm away); 6 stays static (static inlier 3, 8 mm, is nearer than the
  // object point, 17 mm); 7 is beyond the radius; inliers and the 2D point are untouched.
  EXPECT_EQ(c.point_map, (std::vector<int>{1, 1, 1, 0, 0, 1, 0, 0, 0}));
  // Without the static inliers, 6 has only the object point to go by and joins; 3 (25 mm) and 4
  // (35 mm) are beyond the radius.
  Classification d;
  d.point_map = {1, 1, 1, 0, 0, 0, 0, 0, 0};
  SplitMixedSegment(f, f.segments[0], 1, {}, {0, 1, 2}, kMixedObjectPoints, kMixedObjectPoints,
                    0.02, 3, &d);
  EXPECT_EQ(d.point_map, (std::vector<int>{1, 1, 1, 0, 0, 1, 1, 0, 0}));
}

TEST(Classification, MixedMatchedSegmentGivesTheStaticPartBack) {
  const FrameFeatures f = MixedFrame();
  // Segment-based registration matched the segment: Algorithm 1 gave all of it to map 1.
  Classification c;
  c.point_map = std::vector<int>(9, 1);
  SplitMixedSegment(f, f.segments[0], 1, {3, 4}, {0, 1, 2}, kMixedObjectPoints, kMixedObjectPoints,
                    0.02, 3, &c);
  // The static inliers (no object point within 2 cm) and 6, nearer to them than to the
  // object, go back to static; 7 is nearer to the object than to the static inliers and keeps
  // the matched segment's label, and so does the 2D point (nothing to judge it by).
  EXPECT_EQ(c.point_map, (std::vector<int>{1, 1, 1, 0, 0, 1, 0, 1, 1}));
  // An object point next to the static inliers (a standing object is an inlier of both):
  // they keep the matched segment's label, and with no clear static inlier left so does 6.
  Classification d;
  d.point_map = std::vector<int>(9, 1);
  std::vector<Eigen::Vector3d> standing = kMixedObjectPoints;
  standing.emplace_back(0.035, 0.0, 1.0);
  SplitMixedSegment(f, f.segments[0], 1, {3, 4}, {0, 1, 2}, standing, standing, 0.02, 3, &d);
  EXPECT_EQ(d.point_map, std::vector<int>(9, 1));
}

// A landmark a mistake put on the static surface (x = 0.018) does not pull in the static point
// next to it (6, 4 mm): joining needs an inlier of this frame nearby. It still makes static
// inlier 3 unclear (12 mm), so 3 keeps its label; 4 (22 mm) stays clear.
TEST(Classification, MixedSegmentJoinsByThisFramesInliersNotByOldLandmarks) {
  const FrameFeatures f = MixedFrame();
  std::vector<Eigen::Vector3d> landmarks = kMixedObjectPoints;
  landmarks.emplace_back(0.018, 0.0, 1.0);
  const std::vector<Eigen::Vector3d> inliers = {
      {-0.05, 0.0, 1.0}, {-0.04, 0.0, 1.0}, {-0.03, 0.0, 1.0}};
  Classification c;
  c.point_map = {1, 1, 1, 0, 0, 0, 0, 0, 0};
  SplitMixedSegment(f, f.segments[0], 1, {3, 4}, {0, 1, 2}, landmarks, inliers, 0.02, 3, &c);
  // 5 joins (inlier 2 at 10 mm); 6 is 52 mm from the nearest inlier.
  EXPECT_EQ(c.point_map, (std::vector<int>{1, 1, 1, 0, 0, 1, 0, 0, 0}));
  Classification d;
  d.point_map = std::vector<int>(9, 1);  // a matched segment
  SplitMixedSegment(f, f.segments[0], 1, {3, 4}, {0, 1, 2}, landmarks, inliers, 0.02, 3, &d);
  // 3 keeps the matched segment's label, clear 4 goes static, and so does 6 (18 mm from 4, 52 mm
  // from the nearest inlier); 5 (10 mm from an inlier) and 7 (250 mm from inlier 0, 340 mm from
  // 4) stay.
  EXPECT_EQ(d.point_map, (std::vector<int>{1, 1, 1, 1, 0, 1, 0, 1, 1}));
}

TEST(Classification, MixedSegmentNeedsEnoughInliersOfThatMap) {
  const FrameFeatures f = MixedFrame();
  Classification c;
  c.point_map = {1, 1, 2, 0, 0, 0, 0, 0, 0};  // point 2 belongs to map 2
  SplitMixedSegment(f, f.segments[0], 1, {3, 4}, {0, 1, 2}, kMixedObjectPoints, kMixedObjectPoints,
                    0.02, 3, &c);
  EXPECT_EQ(c.point_map, (std::vector<int>{1, 1, 2, 0, 0, 0, 0, 0, 0}));
  // Points claimed by map 1 but not its inliers (a matched segment) do not count either.
  SplitMixedSegment(f, f.segments[0], 1, {3, 4}, {0}, kMixedObjectPoints, kMixedObjectPoints, 0.02,
                    2, &c);
  EXPECT_EQ(c.point_map, (std::vector<int>{1, 1, 2, 0, 0, 0, 0, 0, 0}));
  SplitMixedSegment(f, f.segments[0], 1, {3, 4}, {0, 1, 2}, kMixedObjectPoints, kMixedObjectPoints,
                    0.02, 2, &c);
  EXPECT_EQ(c.point_map, (std::vector<int>{1, 1, 2, 0, 0, 1, 0, 0, 0}));
}

// ObjectPlaneLandmarks on a hand-made static map. Keyframe 0 (camera = static map frame) saw
// plane landmark 10 (a box's top, z = 1 in its camera: n = (0, 0, -1), d = 1) in a segment with
// point landmarks 1-5, and plane landmark 20 (a side face, x = 0.5 at (0.5, 0, 1.2): n = (-1, 0,
// 0), d = 0.5) in a segment with points 6-7. The frame: plane 0 the top (the box slid: same plane),
// plane 1 the side face after the box moved by (-0.3, 0, 0), plane 2 a static plane.
struct ObjectPlaneScene {
  Map map{0};
  FrameFeatures frame;
  std::vector<PlaneLandmark> local;                   // the registration view of `map`
  std::vector<MeasurementLandmark> inliers{{0, 10}};  // the top is a static inlier
  std::vector<int> plane_map{1, 1, 0};                // planes 0, 1 the object's, 2 static
  Rigid3 before{Eigen::Quaterniond::Identity(), Eigen::Vector3d(0.3, 0, 0)};
  ObjectPlaneEvidence evidence;
  PlaneMatchOptions inlier{5.0, 0.05};
  DetectionOptions options;

  ObjectPlaneScene() {
    Keyframe kf;
    kf.id = 0;
    kf.frame = 0;
    PlaneMeasurement top, side;
    top.normal = {0, 0, -1};
    top.d = 1.0;
    top.centroid = {0, 0, 1};
    side.normal = {-1, 0, 0};
    side.d = 0.5;
    side.centroid = {0.5, 0, 1.2};
    kf.planes = {top, side};
    kf.plane_landmark = {10, 20};
    KeyframeSegment a, b;
    a.id = 0;
    a.point_ids = {1, 2, 3, 4, 5};
    a.plane_ids = {10};
    b.id = 1;
    b.point_ids = {6, 7};
    b.plane_ids = {20};
    kf.segments = {a, b};
    map.mutable_keyframes().push_back(kf);
    for (LandmarkId id : {10, 20}) {
      MapPlane p;
      p.id = id;
      p.normal = id == 10 ? top.normal : side.normal;
      p.d = id == 10 ? top.d : side.d;
      map.mutable_planes()[id] = p;
      local.push_back({id, p.normal, p.d});
    }
    PlaneMeasurement now_side = side;  // moved by (-0.3, 0, 0): x = 0.2
    now_side.d = 0.2;
    now_side.centroid = {0.2, 0, 1.2};
    PlaneMeasurement wall;
    wall.normal = {0, 0, -1};
    wall.d = 3.0;
    wall.centroid = {0, 0, 3};
    frame.planes = {top, now_side, wall};
    evidence.member_planes = {0};
    evidence.group_planes = {0, 1};
    evidence.matched_points = {1, 2, 3};
    evidence.static_from_camera_before = &before;
  }
  std::vector<LandmarkId> Run() const {
    return ObjectPlaneLandmarks(frame, map, local, inliers, plane_map, evidence, inlier, options);
  }
};

TEST(ObjectPlaneLandmarks, TheTopLeftInItsPlaneAndTheFaceAtTheOldPlaceGo) {
  const ObjectPlaneScene s;
  EXPECT_EQ(s.Run(), (std::vector<LandmarkId>{10, 20}));
}

TEST(ObjectPlaneLandmarks, AStaticInlierNeedsTheObjectsPointsInItsKeyframeSegment) {
  ObjectPlaneScene s;
  s.evidence.matched_points = {1, 2, 6};  // 2 of segment a's points: below min_plane_evidence 3
  s.evidence.static_from_camera_before = nullptr;
  EXPECT_TRUE(s.Run().empty());
  s.options.min_plane_evidence = 2;
  EXPECT_EQ(s.Run(), (std::vector<LandmarkId>{10}));
}

TEST(ObjectPlaneLandmarks, OnlyAMemberSegmentsPlaneCountsAsStaticInlier) {
  ObjectPlaneScene s;
  s.evidence.member_planes = {};  // the top came with a grown segment: a static inlier there
  s.evidence.static_from_camera_before = nullptr;  // is no evidence of the object
  EXPECT_TRUE(s.Run().empty());
}

TEST(ObjectPlaneLandmarks, AFaceMatchedAtTheOldPlaceMustHaveBeenSeenThere) {
  ObjectPlaneScene s;
  s.evidence.member_planes = {};  // only the old-place route, only the side face
  s.evidence.group_planes = {1};
  EXPECT_EQ(s.Run(), (std::vector<LandmarkId>{20}));
  // The keyframe saw landmark 20 0.5 m away along the face (another part of a long plane).
  s.map.mutable_keyframes()[0].planes[1].centroid = {0.5, 0.5, 1.2};
  EXPECT_TRUE(s.Run().empty());
  s.options.plane_centroid_distance_m = 0.6;
  EXPECT_EQ(s.Run(), (std::vector<LandmarkId>{20}));
}

TEST(ObjectPlaneLandmarks, APlaneAStaticMeasurementIsAnInlierOfStays) {
  ObjectPlaneScene s;
  s.evidence.member_planes = {};
  s.inliers.push_back({2, 20});  // the static plane 2 is an inlier of landmark 20 as well
  EXPECT_TRUE(s.Run().empty());
  s.plane_map[2] = 1;  // not if plane 2 is the object's
  EXPECT_EQ(s.Run(), (std::vector<LandmarkId>{20}));
}

TEST(ObjectPlaneLandmarks, TheOldPlaceMatchUsesTheInlierThresholds) {
  ObjectPlaneScene s;
  s.evidence.member_planes = {};
  s.before.translation = {0.38, 0, 0};  // the face lands 8 cm off its old plane (> 5 cm)
  EXPECT_TRUE(s.Run().empty());
  s.evidence.static_from_camera_before = &s.before;
  s.inlier.max_offset_m = 0.1;
  EXPECT_EQ(s.Run(), (std::vector<LandmarkId>{20}));
}

}  // namespace
}  // namespace jr
