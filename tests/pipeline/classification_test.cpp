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

}  // namespace
}  // namespace jr
