#include "frontend/frontend.h"

#include <gtest/gtest.h>

#include <limits>
#include <set>

#include "core/error.h"
#include "eval/annotate.h"
#include "frontend/procedural.h"
#include "tests/frontend/synthetic_scene.h"

namespace jr {
namespace {

const Vocabulary& Vocab() {
  static const Vocabulary v = [] {
    cv::Mat all;
    for (uint64_t s = 0; s < 2; ++s) {
      all.push_back(ExtractPoints(MakeProceduralImage(640, 480, 40 + s), cv::Mat(), Intrinsics(),
                                  PointOptions())
                        .descriptors);
    }
    KMeansOptions o;
    o.k = 8;
    o.max_iterations = 10;
    return TrainVocabulary(all, o, "sift", "frontend_test");
  }();
  return v;
}

void CheckInvariants(const FrameFeatures& f) {
  ASSERT_EQ(f.descriptors.rows, static_cast<int>(f.points.size()));
  std::set<int> seen;
  for (size_t s = 0; s < f.segments.size(); ++s) {
    const Segment& seg = f.segments[s];
    if (seg.kind == Segment::Kind::kPlane) {
      ASSERT_GE(seg.plane, 0);
      EXPECT_EQ(f.planes[static_cast<size_t>(seg.plane)].segment, static_cast<int>(s));
    }
    EXPECT_EQ(seg.pixel_count, cv::countNonZero(f.segment_labels == static_cast<int>(s)));
    for (int i : seg.points) {
      EXPECT_TRUE(seen.insert(i).second) << "point " << i << " in two segments";
      const PointMeasurement& p = f.points[static_cast<size_t>(i)];
      EXPECT_TRUE(p.has_depth);
      EXPECT_EQ(p.segment, static_cast<int>(s));
    }
    if (!seg.vlad.empty()) {
      double n2 = 0;
      for (float x : seg.vlad) n2 += x * x;
      EXPECT_NEAR(n2, 1.0, 1e-5);
    }
  }
  for (size_t i = 0; i < f.points.size(); ++i) {
    const PointMeasurement& p = f.points[i];
    if (!p.has_depth) {
      EXPECT_EQ(p.segment, -1);
    }
    if (p.segment >= 0) {
      EXPECT_TRUE(seen.count(static_cast<int>(i)));
    }
  }
  // Plane pixels carry their plane's segment.
  for (int v = 0; v < f.plane_labels.rows; v += 5) {
    for (int u = 0; u < f.plane_labels.cols; u += 5) {
      const int k = f.plane_labels.at<int>(v, u);
      if (k >= 0) {
        EXPECT_EQ(f.segment_labels.at<int>(v, u), f.planes[static_cast<size_t>(k)].segment);
      }
    }
  }
}

TEST(Frontend, RoomSegmentsPlanesAndPoints) {
  const test::SynthScene scene = test::RoomScene(true);
  const test::SynthFrame frame = test::RenderSynth(scene, true, 13);
  const FrontendResult r =
      ExtractFrameFeatures(frame.bgr, frame.depth, scene.intrinsics, FrontendOptions(), &Vocab());
  const FrameFeatures& f = r.features;
  CheckInvariants(f);
  EXPECT_GE(f.planes.size(), 4u);
  EXPECT_GT(r.num_points_3d, 100);
  EXPECT_GE(f.segments.size(), f.planes.size());
  int with_vlad = 0;
  for (const auto& s : f.segments) with_vlad += !s.vlad.empty();
  EXPECT_GE(with_vlad, 3);
  // Ground-truth annotation: the box (3) and the sphere (4), the would-be moving objects, are
  // covered >= 80% by segments of purity >= 0.9; every plane is >= 0.95 pure.
  cv::Mat mask16;
  frame.instance.convertTo(mask16, CV_16U);
  const eval::FrameAnnotation a = eval::AnnotateFrame(f, mask16);
  EXPECT_GE(eval::PureCoverage(f.segment_labels, a.segments, mask16, 3, 0.9), 0.8);
  EXPECT_GE(eval::PureCoverage(f.segment_labels, a.segments, mask16, 4, 0.9), 0.8);
  for (const auto& p : a.planes) EXPECT_GE(p.purity, 0.95);
  EXPECT_GT(r.timings.total_ms, 0.0);
  EXPECT_GT(r.timings.planes_ms, 0.0);
}

// Objects standing on a floor, seen from 1 m above at 1.5-2.5 m: a sphere (id 4, curved: a depth
// segment) resting on the floor and a low box (id 3, planar faces). Every object's pixels are
// covered by segments of purity >= 0.9 (the fescore criterion): the floor's pixels around the
// contact line stay out of the objects' segments.
TEST(Frontend, ObjectsStandingOnAPlaneGetTheirOwnSegments) {
  test::SynthScene scene;
  scene.world_from_camera = test::CameraRotation(30.0, 0.0);
  scene.planes = {{1, 1.0, 1}, {2, 4.0, 2}};
  scene.boxes = {{Eigen::Vector3d(-0.6, 0.85, 2.0), Eigen::Vector3d(-0.25, 1.0, 2.3), 3}};
  scene.spheres = {{Eigen::Vector3d(0.3, 0.82, 2.1), 0.18, 4}};
  for (uint64_t seed = 1; seed <= 3; ++seed) {
    const test::SynthFrame f = test::RenderSynth(scene, true, seed);
    cv::Mat mask16;
    f.instance.convertTo(mask16, CV_16U);
    const FrontendResult r =
        ExtractFrameFeatures(f.bgr, f.depth, scene.intrinsics, FrontendOptions());
    const eval::FrameAnnotation ann = eval::AnnotateFrame(r.features, mask16);
    for (int id : {3, 4}) {
      ASSERT_GT(cv::countNonZero(f.instance == id), 1500) << id;
      EXPECT_GE(eval::PureCoverage(r.features.segment_labels, ann.segments, mask16, id, 0.9), 0.8)
          << "seed " << seed << " object " << id;
    }
    // The floor stays one accurate plane around them.
    ASSERT_FALSE(r.features.planes.empty());
    EXPECT_GE(ann.planes[0].purity, 0.99);
  }
}

TEST(Frontend, ThreadsDoNotChangeResults) {
  const test::SynthScene scene = test::RoomScene(true);
  const test::SynthFrame frame = test::RenderSynth(scene, true, 13);
  FrontendOptions o;
  const FrontendResult a =
      ExtractFrameFeatures(frame.bgr, frame.depth, scene.intrinsics, o, &Vocab());
  o.num_threads = 2;
  const FrontendResult b =
      ExtractFrameFeatures(frame.bgr, frame.depth, scene.intrinsics, o, &Vocab());
  ASSERT_EQ(a.features.points.size(), b.features.points.size());
  for (size_t i = 0; i < a.features.points.size(); ++i) {
    EXPECT_EQ(a.features.points[i].uv, b.features.points[i].uv);
    EXPECT_EQ(a.features.points[i].p_in_camera, b.features.points[i].p_in_camera);
  }
  EXPECT_EQ(cv::norm(a.features.descriptors, b.features.descriptors, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::countNonZero(a.features.segment_labels != b.features.segment_labels), 0);
  ASSERT_EQ(a.features.segments.size(), b.features.segments.size());
  for (size_t s = 0; s < a.features.segments.size(); ++s) {
    EXPECT_EQ(a.features.segments[s].vlad, b.features.segments[s].vlad);
  }
}

TEST(Frontend, DegenerateFrames) {
  const Intrinsics k;
  const test::SynthScene scene = test::RoomScene();
  const test::SynthFrame frame = test::RenderSynth(scene, true, 2);
  // Black image, valid depth: planes but no points.
  FrontendResult r = ExtractFrameFeatures(cv::Mat(480, 640, CV_8UC3, cv::Scalar::all(0)),
                                          frame.depth, k, FrontendOptions(), &Vocab());
  EXPECT_TRUE(r.features.points.empty());
  EXPECT_FALSE(r.features.planes.empty());
  CheckInvariants(r.features);
  // All-invalid depth, and NaN / infinite depth: only 2D points, no planes or segments.
  for (float bad : {0.f, std::numeric_limits<float>::quiet_NaN(),
                    std::numeric_limits<float>::infinity(), -1.f, 100.f}) {
    r = ExtractFrameFeatures(frame.bgr, cv::Mat(480, 640, CV_32F, cv::Scalar(bad)), k,
                             FrontendOptions(), &Vocab());
    EXPECT_FALSE(r.features.points.empty());
    EXPECT_EQ(r.num_points_3d, 0);
    EXPECT_TRUE(r.features.planes.empty());
    EXPECT_TRUE(r.features.segments.empty());
    CheckInvariants(r.features);
  }
  // Both black and invalid, and fully empty input.
  r = ExtractFrameFeatures(cv::Mat(480, 640, CV_8UC3, cv::Scalar::all(0)),
                           cv::Mat(480, 640, CV_32F, cv::Scalar(0)), k, FrontendOptions(),
                           &Vocab());
  EXPECT_TRUE(r.features.points.empty() && r.features.planes.empty() &&
              r.features.segments.empty());
  r = ExtractFrameFeatures(cv::Mat(), cv::Mat(), k, FrontendOptions(), &Vocab());
  EXPECT_TRUE(r.features.points.empty() && r.features.segments.empty());
  // A single plane filling the view: one plane, one segment holding every 3D point.
  test::SynthScene wall;
  wall.planes = {{2, 2.5, 2}};
  const test::SynthFrame w = test::RenderSynth(wall, true, 4);
  r = ExtractFrameFeatures(w.bgr, w.depth, k, FrontendOptions(), &Vocab());
  ASSERT_EQ(r.features.planes.size(), 1u);
  ASSERT_EQ(r.features.segments.size(), 1u);
  EXPECT_GE(r.features.segments[0].points.size(), 0.95 * r.num_points_3d);
  CheckInvariants(r.features);
}

TEST(Frontend, BadInputAndOptions) {
  const Intrinsics k;
  const test::SynthFrame frame = test::RenderSynth(test::RoomScene(), false, 2);
  EXPECT_THROW(ExtractFrameFeatures(frame.bgr, cv::Mat(240, 320, CV_32F), k, FrontendOptions()),
               Error);
  EXPECT_THROW(ExtractFrameFeatures(frame.bgr, cv::Mat(480, 640, CV_16U), k, FrontendOptions()),
               Error);
  Intrinsics small = k;
  small.width = 320;
  EXPECT_THROW(ExtractFrameFeatures(frame.bgr, frame.depth, small, FrontendOptions()), Error);
  FrontendOptions o;
  o.max_depth_m = 0.1;
  EXPECT_THROW(o.Check(), Error);
  o = FrontendOptions();
  o.num_threads = 0;
  EXPECT_THROW(o.Check(), Error);
  o = FrontendOptions();
  o.planes.min_plane_pixels = 0;
  EXPECT_THROW(o.Check(), Error);
  // A vocabulary of another descriptor type is refused.
  o = FrontendOptions();
  o.points.root_sift = true;
  EXPECT_THROW(ExtractFrameFeatures(frame.bgr, frame.depth, k, o, &Vocab()), Error);
}

}  // namespace
}  // namespace jr
