#include "frontend/points.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>

#include "core/error.h"
#include "tests/frontend/synthetic_scene.h"

namespace jr {
namespace {

bool AwayFromEdges(const cv::Mat& face, int u, int v, int r) {
  if (u < r || v < r || u >= face.cols - r || v >= face.rows - r) return false;
  const int f0 = face.at<int>(v, u);
  for (int y = v - r; y <= v + r; ++y) {
    for (int x = u - r; x <= u + r; ++x) {
      if (face.at<int>(y, x) != f0) return false;
    }
  }
  return f0 != 0;
}

// Fraction of 3D points away from depth edges whose depth is within 3 sigma_Z of the exact
// surface depth at the keypoint's continuous pixel position.
void CheckLifting(bool upsample) {
  const test::SynthScene scene = test::RoomScene(true);
  const test::SynthFrame f = test::RenderSynth(scene, true, 21);
  PointOptions o;
  o.upsample = upsample;
  const PointResult r = ExtractPoints(f.bgr, SanitizeDepth(f.depth, 0.3, 6.0), scene.intrinsics, o);
  ASSERT_GT(r.points.size(), 200u);
  ASSERT_EQ(r.descriptors.rows, static_cast<int>(r.points.size()));
  ASSERT_EQ(r.descriptors.cols, 128);
  int checked = 0, good = 0, three_d = 0;
  for (const PointMeasurement& p : r.points) {
    EXPECT_TRUE(scene.intrinsics.InImage(p.uv.x(), p.uv.y()));
    if (!p.has_depth) continue;
    ++three_d;
    EXPECT_NEAR(p.sigma_z, DepthSigma(p.p_in_camera.z()), 1e-12);
    const Eigen::Vector2d reproj = scene.intrinsics.Project(p.p_in_camera);
    EXPECT_NEAR((reproj - p.uv).norm(), 0.0, 1e-6);
    const int u = static_cast<int>(std::lround(p.uv.x())),
              v = static_cast<int>(std::lround(p.uv.y()));
    if (!AwayFromEdges(f.face, u, v, 4)) continue;
    const test::Hit h =
        test::CastRay(scene, scene.world_from_camera * scene.intrinsics.Ray(p.uv.x(), p.uv.y()));
    ++checked;
    good += std::fabs(p.p_in_camera.z() - h.t) <= 3.0 * DepthSigma(h.t);
  }
  EXPECT_GT(three_d, static_cast<int>(0.8 * r.points.size()));
  ASSERT_GT(checked, 100);
  EXPECT_GE(static_cast<double>(good) / checked, 0.99) << good << " of " << checked;
}

TEST(Points, LiftingWithin3SigmaAwayFromEdges) { CheckLifting(true); }
TEST(Points, FastPresetLiftsInFullResolutionCoordinates) { CheckLifting(false); }

TEST(Points, FastPresetFindsFewerKeypoints) {
  const test::SynthFrame f = test::RenderSynth(test::RoomScene(), false, 1);
  PointOptions o;
  o.max_features = 100000;
  const size_t full = ExtractPoints(f.bgr, cv::Mat(), Intrinsics(), o).points.size();
  o.upsample = false;
  const size_t fast = ExtractPoints(f.bgr, cv::Mat(), Intrinsics(), o).points.size();
  EXPECT_GT(fast, 0u);
  EXPECT_LT(fast, full);
}

TEST(Points, MaxFeaturesAndRootSift) {
  const test::SynthFrame f = test::RenderSynth(test::RoomScene(), false, 1);
  PointOptions o;
  o.max_features = 50;
  o.root_sift = true;
  const PointResult r = ExtractPoints(f.bgr, f.depth, Intrinsics(), o);
  ASSERT_LE(r.points.size(), 50u);
  ASSERT_GT(r.points.size(), 10u);
  for (int i = 0; i < r.descriptors.rows; ++i) {
    EXPECT_NEAR(cv::norm(r.descriptors.row(i), cv::NORM_L2), 1.0, 1e-4);
    double mn = 0;
    cv::minMaxLoc(r.descriptors.row(i), &mn);
    EXPECT_GE(mn, 0.0);
  }
}

// PointOptions::describe_kept_surplus: when many more detections than the budget are expected,
// SIFT detects, the grid selects and only the kept keypoints are described; the result is the
// same as describing every keypoint with the detection, for the default preset and the fast one.
TEST(Points, DescribingOnlyTheKeptKeypointsGivesTheSameResult) {
  const test::SynthFrame f = test::RenderSynth(test::RoomScene(true), true, 42);
  for (const bool upsample : {true, false}) {
    SCOPED_TRACE(upsample ? "default" : "fast");
    PointOptions o;
    o.upsample = upsample;
    o.max_features = 300;
    o.describe_kept_surplus = 0;
    const PointResult one = ExtractPoints(f.bgr, f.depth, Intrinsics(), o, -1);
    EXPECT_FALSE(one.described_kept_only) << "nothing expected: one pass";
    ASSERT_GT(one.detected, 2 * o.max_features) << "the frame must need a selection";
    const PointResult two = ExtractPoints(f.bgr, f.depth, Intrinsics(), o, one.detected);
    EXPECT_TRUE(two.described_kept_only);
    EXPECT_EQ(two.detected, one.detected);
    ASSERT_EQ(two.points.size(), one.points.size());
    ASSERT_EQ(two.descriptors.rows, one.descriptors.rows);
    for (size_t i = 0; i < one.points.size(); ++i) {
      EXPECT_EQ(two.points[i].uv, one.points[i].uv) << i;
      EXPECT_EQ(two.points[i].has_depth, one.points[i].has_depth) << i;
      EXPECT_EQ(two.points[i].response, one.points[i].response) << i;
    }
    EXPECT_EQ(cv::norm(two.descriptors, one.descriptors, cv::NORM_INF), 0.0)
        << "bit-identical descriptors";
    // At or below the threshold, and with the option off, the single pass runs.
    EXPECT_FALSE(
        ExtractPoints(f.bgr, f.depth, Intrinsics(), o, o.max_features).described_kept_only);
    o.describe_kept_surplus = -1;
    EXPECT_FALSE(ExtractPoints(f.bgr, f.depth, Intrinsics(), o, one.detected).described_kept_only);
  }
  PointOptions bad;
  bad.describe_kept_surplus = -2;
  EXPECT_THROW(bad.Check(), Error);
}

// ORB (points.detector = "orb"): 256 floats of 0/1 per point, whose squared L2 distance is the
// Hamming distance of the packed bits; points lifted like SIFT's; bad combinations rejected.
TEST(Points, OrbDescriptorsAreUnpackedBitsAndLiftedLikeSift) {
  const test::SynthScene scene = test::RoomScene(true);
  const test::SynthFrame f = test::RenderSynth(scene, true, 21);
  PointOptions o;
  o.detector = "orb";
  o.max_features = 500;
  EXPECT_EQ(o.DescriptorName(), "orb");
  EXPECT_EQ(o.DescriptorDim(), 256);
  const PointResult r = ExtractPoints(f.bgr, SanitizeDepth(f.depth, 0.3, 6.0), scene.intrinsics, o);
  ASSERT_GT(r.points.size(), 100u);
  ASSERT_LE(r.points.size(), 500u);
  ASSERT_EQ(r.descriptors.rows, static_cast<int>(r.points.size()));
  ASSERT_EQ(r.descriptors.cols, 256);
  int ones = 0;
  for (int i = 0; i < r.descriptors.rows; ++i) {
    for (int j = 0; j < 256; ++j) {
      const float x = r.descriptors.at<float>(i, j);
      ASSERT_TRUE(x == 0.f || x == 1.f) << x;
      ones += x == 1.f;
    }
  }
  // rBRIEF bits are close to balanced; all-zero or all-one rows would mean a broken unpack.
  const double frac = static_cast<double>(ones) / (256.0 * r.descriptors.rows);
  EXPECT_GT(frac, 0.3);
  EXPECT_LT(frac, 0.7);
  int three_d = 0;
  for (const PointMeasurement& p : r.points) {
    EXPECT_TRUE(scene.intrinsics.InImage(p.uv.x(), p.uv.y()));
    if (!p.has_depth) continue;
    ++three_d;
    EXPECT_NEAR((scene.intrinsics.Project(p.p_in_camera) - p.uv).norm(), 0.0, 1e-6);
  }
  EXPECT_GT(three_d, static_cast<int>(0.8 * r.points.size()));
  // An empty image gives an empty result of the right width.
  EXPECT_EQ(ExtractPoints(cv::Mat(), cv::Mat(), Intrinsics(), o).descriptors.cols, 256);
  PointOptions bad;
  bad.detector = "surf";
  EXPECT_THROW(bad.Check(), Error);
  bad.detector = "orb";
  bad.root_sift = true;
  EXPECT_THROW(bad.Check(), Error);
}

TEST(Points, GridSelectionGivesAWeakCornerItsQuota) {
  // 900 strong keypoints on the left half, 100 weak ones in the bottom-right cell of a 4 x 2 grid.
  std::vector<cv::KeyPoint> k;
  for (int i = 0; i < 900; ++i)
    k.emplace_back(cv::Point2f(10.f + (i % 30) * 9.f, 10.f + (i / 30) * 15.f), 3.f, -1.f,
                   1.0f + i * 1e-3f);
  for (int i = 0; i < 100; ++i)
    k.emplace_back(cv::Point2f(500.f + (i % 10) * 10.f, 300.f + (i / 10) * 10.f), 3.f, -1.f,
                   0.01f + i * 1e-5f);
  const cv::Size image(640, 480);
  // Strongest first (1 x 1) keeps none of the weak ones.
  const std::vector<int> plain = SelectKeypointsOnGrid(k, image, 1, 1, 200);
  ASSERT_EQ(plain.size(), 200u);
  for (int i : plain) EXPECT_LT(i, 900);
  // 4 x 2: quota 25 per cell; the weak cell gets its 25 strongest; the strong cells fill the rest.
  const std::vector<int> grid = SelectKeypointsOnGrid(k, image, 4, 2, 200);
  ASSERT_EQ(grid.size(), 200u);
  int weak = 0;
  for (int i : grid) weak += i >= 900;
  EXPECT_EQ(weak, 25);
  for (int i = 975; i < 1000; ++i)
    EXPECT_NE(std::find(grid.begin(), grid.end(), i), grid.end()) << i;
  // Strongest first in the output, no duplicates.
  for (size_t i = 1; i < grid.size(); ++i) EXPECT_GE(k[grid[i - 1]].response, k[grid[i]].response);
  EXPECT_EQ(std::set<int>(grid.begin(), grid.end()).size(), grid.size());
  // Fewer keypoints than the budget: all kept.
  EXPECT_EQ(SelectKeypointsOnGrid(k, image, 4, 2, 5000).size(), k.size());
}

TEST(Points, RobustDepthWindow) {
  PointOptions o;  // 5x5 window, 3 supporting pixels
  cv::Mat d(20, 20, CV_32F, cv::Scalar(3.0f));
  EXPECT_FLOAT_EQ(RobustDepth(d, 10, 10, o), 3.0f);
  // Centre without depth next to a foreground corner: the nearest surface wins.
  d.at<float>(10, 10) = 0.f;
  d.at<float>(9, 9) = d.at<float>(9, 10) = d.at<float>(10, 9) = 1.0f;
  EXPECT_FLOAT_EQ(RobustDepth(d, 10, 10, o), 1.0f);
  // Too little support for the nearest surface: no depth rather than a guess.
  d.at<float>(9, 10) = 3.0f;
  EXPECT_FLOAT_EQ(RobustDepth(d, 10, 10, o), 0.0f);
  // A valid centre decides the surface even when a nearer one is in the window.
  d.at<float>(10, 10) = 3.0f;
  EXPECT_FLOAT_EQ(RobustDepth(d, 10, 10, o), 3.0f);
  // NaN and all-invalid windows.
  cv::Mat nan(20, 20, CV_32F, cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
  EXPECT_FLOAT_EQ(RobustDepth(nan, 10, 10, o), 0.0f);
  EXPECT_FLOAT_EQ(RobustDepth(cv::Mat(20, 20, CV_32F, cv::Scalar(0)), 10, 10, o), 0.0f);
  // Outside the image and at the border.
  EXPECT_FLOAT_EQ(RobustDepth(d, -3, 10, o), 0.0f);
  EXPECT_FLOAT_EQ(RobustDepth(d, 0, 0, o), 3.0f);
}

TEST(Points, DegenerateImages) {
  const Intrinsics k;
  PointResult r = ExtractPoints(cv::Mat(480, 640, CV_8UC3, cv::Scalar(0, 0, 0)),
                                cv::Mat(480, 640, CV_32F, cv::Scalar(2.0f)), k, PointOptions());
  EXPECT_TRUE(r.points.empty());
  EXPECT_EQ(r.descriptors.cols, 128);
  r = ExtractPoints(cv::Mat(), cv::Mat(), k, PointOptions());
  EXPECT_TRUE(r.points.empty());
  // No valid depth: every point is 2D.
  const test::SynthFrame f = test::RenderSynth(test::RoomScene(), false, 1);
  r = ExtractPoints(f.bgr, cv::Mat(480, 640, CV_32F, cv::Scalar(0)), k, PointOptions());
  ASSERT_FALSE(r.points.empty());
  for (const auto& p : r.points) {
    EXPECT_FALSE(p.has_depth);
    EXPECT_EQ(p.sigma_z, 0.0);
  }
  EXPECT_THROW(ExtractPoints(cv::Mat(480, 640, CV_16UC1), cv::Mat(), k, PointOptions()), Error);
  EXPECT_THROW(ExtractPoints(f.bgr, cv::Mat(10, 10, CV_32F), k, PointOptions()), Error);
  PointOptions bad;
  bad.max_features = 0;
  EXPECT_THROW(bad.Check(), Error);
}

}  // namespace
}  // namespace jr
