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

}  // namespace
}  // namespace jr
