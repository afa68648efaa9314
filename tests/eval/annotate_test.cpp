#include "eval/annotate.h"

#include <gtest/gtest.h>

#include "core/error.h"

namespace jr::eval {
namespace {

cv::Mat SquareMask() {
  cv::Mat m(40, 60, CV_16UC1, cv::Scalar(0));
  m(cv::Rect(20, 10, 20, 20)).setTo(cv::Scalar(3));  // x 20..39, y 10..29
  return m;
}

TEST(Annotate, MaskIdAtUsesThePixelCentreConvention) {
  const cv::Mat m = SquareMask();
  EXPECT_EQ(MaskIdAt(m, 20.0, 10.0), 3);
  EXPECT_EQ(MaskIdAt(m, 19.4, 10.0), 0);  // rounds to pixel 19
  EXPECT_EQ(MaskIdAt(m, 19.6, 10.0), 3);  // rounds to pixel 20
  EXPECT_EQ(MaskIdAt(m, -0.6, 0.0), -1);  // outside
  EXPECT_EQ(MaskIdAt(m, 59.4, 39.4), 0);
  EXPECT_EQ(MaskIdAt(m, 59.6, 0.0), -1);
}

TEST(Annotate, BoundaryWithinTwoPixels) {
  const cv::Mat m = SquareMask();
  EXPECT_TRUE(NearMaskBoundary(m, 21, 20, 2));   // pixel 19, outside, is 2 px away
  EXPECT_FALSE(NearMaskBoundary(m, 22, 20, 2));  // 3 px from the nearest outside pixel
  EXPECT_TRUE(NearMaskBoundary(m, 18, 20, 2));   // pixel 20, inside, is 2 px away
  EXPECT_FALSE(NearMaskBoundary(m, 17, 20, 2));
  EXPECT_FALSE(NearMaskBoundary(m, 30, 20, 2));
  EXPECT_FALSE(NearMaskBoundary(m, 18, 8, 2));  // diagonal: (20,10) is sqrt(8) > 2 away
  EXPECT_FALSE(NearMaskBoundary(m, 0, 0, 2));   // image border is not a boundary
}

TEST(Annotate, PointsPlanesAndSegments) {
  const cv::Mat m = SquareMask();
  FrameFeatures f;
  for (const auto& uv : {Eigen::Vector2d(30, 20), Eigen::Vector2d(5, 5), Eigen::Vector2d(21, 20)}) {
    PointMeasurement p;
    p.uv = uv;
    f.points.push_back(p);
  }
  Segment s;
  s.points = {0, 2};
  f.segments.push_back(s);
  Segment s2;
  s2.points = {1};
  f.segments.push_back(s2);
  // Segment labels: segment 0 is the square plus 10 static pixels on its left; segment 1 absent.
  f.segment_labels = cv::Mat(40, 60, CV_32SC1, cv::Scalar(-1));
  f.segment_labels(cv::Rect(20, 10, 20, 20)).setTo(cv::Scalar(0));
  f.segment_labels(cv::Rect(10, 10, 1, 10)).setTo(cv::Scalar(0));
  PlaneMeasurement pl;
  pl.segment = 1;
  f.planes.push_back(pl);
  const FrameAnnotation a = AnnotateFrame(f, m);
  EXPECT_EQ(a.point_gt_id, (std::vector<int>{3, 0, 3}));
  EXPECT_EQ(a.point_near_boundary, (std::vector<uint8_t>{0, 0, 1}));
  ASSERT_EQ(a.segments.size(), 2u);
  EXPECT_EQ(a.segments[0].gt_id, 3);
  EXPECT_EQ(a.segments[0].pixel_count, 410);
  EXPECT_DOUBLE_EQ(a.segments[0].purity, 400.0 / 410.0);
  EXPECT_EQ(a.segments[1].gt_id, -1);  // no pixel in the label image
  ASSERT_EQ(a.planes.size(), 1u);      // no plane_labels: from its segment's points
  EXPECT_EQ(a.planes[0].gt_id, 0);
  EXPECT_DOUBLE_EQ(a.planes[0].purity, 1.0);
}

TEST(Annotate, RejectsWrongMaskType) {
  FrameFeatures f;
  EXPECT_THROW(AnnotateFrame(f, cv::Mat(4, 4, CV_8UC1, cv::Scalar(0))), Error);
  f.segment_labels = cv::Mat(3, 3, CV_32SC1, cv::Scalar(0));
  EXPECT_THROW(AnnotateFrame(f, cv::Mat(4, 4, CV_16UC1, cv::Scalar(0))), Error);
}

TEST(Annotate, LabelsAndPureCoverage) {
  const cv::Mat m = SquareMask();  // instance 3: 400 px
  cv::Mat labels(40, 60, CV_32SC1, cv::Scalar(-1));
  labels(cv::Rect(20, 10, 10, 20)).setTo(cv::Scalar(0));  // left half of the square: pure
  labels(cv::Rect(30, 10, 10, 20)).setTo(cv::Scalar(1));  // right half + 300 static pixels
  labels(cv::Rect(40, 10, 15, 20)).setTo(cv::Scalar(1));
  const std::vector<RegionAnnotation> r = AnnotateLabels(labels, 3, m);
  ASSERT_EQ(r.size(), 3u);
  EXPECT_EQ(r[0].gt_id, 3);
  EXPECT_DOUBLE_EQ(r[0].purity, 1.0);
  EXPECT_EQ(r[1].gt_id, 0);  // 300 static vs 200 of the square
  EXPECT_DOUBLE_EQ(r[1].purity, 0.6);
  EXPECT_EQ(r[2].pixel_count, 0);
  EXPECT_DOUBLE_EQ(PureCoverage(labels, r, m, 3, 0.9), 0.5);
  EXPECT_DOUBLE_EQ(PureCoverage(labels, r, m, 0, 0.5), 300.0 / (60 * 40 - 400));
  EXPECT_DOUBLE_EQ(PureCoverage(labels, r, m, 7, 0.9), 0.0);  // absent instance
  EXPECT_DOUBLE_EQ(PureCoverage(cv::Mat(), r, m, 3, 0.9), 0.0);
  EXPECT_THROW(AnnotateLabels(cv::Mat(3, 3, CV_32SC1), 1, m), Error);
  EXPECT_THROW(PureCoverage(labels, r, cv::Mat(40, 60, CV_8UC1), 3, 0.9), Error);
}

}  // namespace
}  // namespace jr::eval
