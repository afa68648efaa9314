#include "frontend/depth_segments.h"

#include <gtest/gtest.h>

#include <limits>

#include "core/error.h"
#include "eval/annotate.h"
#include "frontend/planes.h"
#include "tests/frontend/synthetic_scene.h"

namespace jr {
namespace {

// A wall with a floating box and a sphere in front of it (no floor, so nothing touches).
test::SynthScene FloatingScene() {
  test::SynthScene s;
  s.planes = {{2, 3.5, 2}};
  s.boxes = {{Eigen::Vector3d(-0.9, -0.3, 2.0), Eigen::Vector3d(-0.3, 0.3, 2.5), 3}};
  s.spheres = {{Eigen::Vector3d(0.6, 0.0, 1.8), 0.3, 4}};
  s.world_from_camera = test::CameraRotation(0.0, 5.0);
  return s;
}

TEST(DepthSegments, BoxSphereAndWallAreSeparated) {
  const test::SynthScene scene = FloatingScene();
  const test::SynthFrame f = test::RenderSynth(scene, true, 9);
  const DepthSegmentResult r = ExtractDepthSegments(f.depth, cv::Mat(), DepthSegmentOptions());
  const int n = static_cast<int>(r.pixel_counts.size());
  ASSERT_GE(n, 3);
  cv::Mat mask16;
  f.instance.convertTo(mask16, CV_16U);
  const auto ann = eval::AnnotateLabels(r.labels, n, mask16);
  for (int id : {2, 3, 4}) {
    SCOPED_TRACE(testing::Message() << "instance " << id);
    // The instance's biggest segment is pure and covers nearly all of it.
    int best = -1;
    for (int k = 0; k < n; ++k) {
      if (ann[static_cast<size_t>(k)].gt_id == id &&
          (best < 0 ||
           ann[static_cast<size_t>(k)].pixel_count > ann[static_cast<size_t>(best)].pixel_count)) {
        best = k;
      }
    }
    ASSERT_GE(best, 0);
    EXPECT_GE(ann[static_cast<size_t>(best)].purity, 0.99);
    const int total = cv::countNonZero(f.instance == id);
    EXPECT_GE(ann[static_cast<size_t>(best)].pixel_count, 0.9 * total);
  }
  // Sorted by size, labels in range.
  for (int k = 1; k < n; ++k) EXPECT_GE(r.pixel_counts[k - 1], r.pixel_counts[k]);
  double mx = 0;
  cv::minMaxLoc(r.labels, nullptr, &mx);
  EXPECT_EQ(static_cast<int>(mx), n - 1);
}

TEST(DepthSegments, PlanePixelsAreExcludedAndSmallPiecesDropped) {
  const test::SynthScene scene = FloatingScene();
  const test::SynthFrame f = test::RenderSynth(scene, true, 9);
  const PlaneResult planes = ExtractPlanes(f.depth, scene.intrinsics, PlaneOptions());
  ASSERT_GE(planes.planes.size(), 2u);  // the wall and the box front at least
  DepthSegmentOptions o;
  const DepthSegmentResult r = ExtractDepthSegments(f.depth, planes.labels, o);
  EXPECT_EQ(cv::countNonZero((r.labels >= 0) & (planes.labels >= 0)), 0);
  for (int c : r.pixel_counts) EXPECT_GE(c, o.min_pixels);
  // The sphere is not planar at 1.8 m: what the plane facets leave of it is in pure depth
  // segments, so planes + depth segments together cover nearly all of it with pure regions.
  cv::Mat mask16;
  f.instance.convertTo(mask16, CV_16U);
  const int np = static_cast<int>(planes.planes.size());
  cv::Mat both = planes.labels.clone();  // planes 0..np-1, then depth segments
  for (int v = 0; v < both.rows; ++v) {
    for (int u = 0; u < both.cols; ++u) {
      if (r.labels.at<int>(v, u) >= 0) both.at<int>(v, u) = np + r.labels.at<int>(v, u);
    }
  }
  const int n = np + static_cast<int>(r.pixel_counts.size());
  const auto ann = eval::AnnotateLabels(both, n, mask16);
  EXPECT_GE(eval::PureCoverage(both, ann, mask16, 4, 0.9), 0.8);
  const auto ann_depth =
      eval::AnnotateLabels(r.labels, static_cast<int>(r.pixel_counts.size()), mask16);
  EXPECT_GT(eval::PureCoverage(r.labels, ann_depth, mask16, 4, 0.9), 0.0);
  o.min_pixels = 1000000;
  EXPECT_TRUE(ExtractDepthSegments(f.depth, planes.labels, o).pixel_counts.empty());
}

TEST(DepthSegments, ExcludedPixelsJoinNoSegmentAndCutIt) {
  // One wall; a 3 px wide vertical band of excluded pixels (a plane's noise band) cuts it in two.
  test::SynthScene scene;
  scene.planes = {{2, 2.0, 2}};
  const test::SynthFrame f = test::RenderSynth(scene, true, 5);
  std::vector<int> excluded;
  for (int v = 0; v < 480; ++v) {
    for (int u = 300; u < 303; ++u) excluded.push_back(v * 640 + u);
  }
  const DepthSegmentResult whole = ExtractDepthSegments(f.depth, cv::Mat(), DepthSegmentOptions());
  ASSERT_EQ(whole.pixel_counts.size(), 1u);
  const DepthSegmentResult cut =
      ExtractDepthSegments(f.depth, cv::Mat(), DepthSegmentOptions(), &excluded);
  ASSERT_EQ(cut.pixel_counts.size(), 2u);
  EXPECT_EQ(cut.pixel_counts[0] + cut.pixel_counts[1] + static_cast<int>(excluded.size()),
            whole.pixel_counts[0]);
  for (const int i : excluded) EXPECT_EQ(cut.labels.at<int>(i / 640, i % 640), -1);
  EXPECT_NE(cut.labels.at<int>(240, 100), cut.labels.at<int>(240, 500));
  const std::vector<int> outside = {640 * 480};
  EXPECT_THROW(ExtractDepthSegments(f.depth, cv::Mat(), DepthSegmentOptions(), &outside), Error);
}

TEST(DepthSegments, DegenerateAndBadInput) {
  DepthSegmentResult r = ExtractDepthSegments(cv::Mat(480, 640, CV_32F, cv::Scalar(0)), cv::Mat(),
                                              DepthSegmentOptions());
  EXPECT_TRUE(r.pixel_counts.empty());
  r = ExtractDepthSegments(
      cv::Mat(480, 640, CV_32F, cv::Scalar(std::numeric_limits<float>::quiet_NaN())), cv::Mat(),
      DepthSegmentOptions());
  EXPECT_TRUE(r.pixel_counts.empty());
  EXPECT_EQ(cv::countNonZero(r.labels >= 0), 0);
  r = ExtractDepthSegments(cv::Mat(), cv::Mat(), DepthSegmentOptions());
  EXPECT_TRUE(r.pixel_counts.empty());
  EXPECT_THROW(ExtractDepthSegments(cv::Mat(4, 4, CV_32F, cv::Scalar(1)),
                                    cv::Mat(5, 5, CV_32S, cv::Scalar(-1)), DepthSegmentOptions()),
               Error);
  DepthSegmentOptions bad;
  bad.min_pixels = 0;
  EXPECT_THROW(bad.Check(), Error);
  bad = DepthSegmentOptions();
  bad.discontinuity.k_sigma = -1;
  EXPECT_THROW(bad.Check(), Error);
}

}  // namespace
}  // namespace jr
