// Map update, keyframe policy, landmark sets and bundle adjustment on hand-made frames.
#include "mapping/map.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <opencv2/core.hpp>

#include "core/error.h"
#include "core/rng.h"
#include "mapping/bundle_adjustment.h"

namespace jr {
namespace {

// A frame with n 3D points (descriptor row i = one-hot-ish pattern i), one 2D point, one plane;
// segment 0 holds the first half of the points and the plane, segment 1 the rest.
// The plane is z = 2 in the world frame, seen from world_from_camera.
FrameFeatures MakeFrame(const std::vector<Eigen::Vector3d>& p_in_camera, const Intrinsics& k,
                        const Rigid3& world_from_camera = Rigid3::Identity()) {
  FrameFeatures f;
  const int n = static_cast<int>(p_in_camera.size());
  f.descriptors = cv::Mat::zeros(n + 1, 128, CV_32F);
  f.segments.resize(2);
  for (int i = 0; i < n; ++i) {
    PointMeasurement m;
    m.has_depth = true;
    m.p_in_camera = p_in_camera[static_cast<size_t>(i)];
    m.uv = k.Project(m.p_in_camera);
    m.sigma_z = DepthSigma(m.p_in_camera.z());
    m.segment = i < n / 2 ? 0 : 1;
    f.segments[static_cast<size_t>(m.segment)].points.push_back(i);
    f.points.push_back(m);
    f.descriptors.at<float>(i, i % 128) = 1.f + static_cast<float>(i / 128);
  }
  PointMeasurement m2;
  m2.uv = {10, 10};
  f.points.push_back(m2);
  PlaneMeasurement pl;
  const Eigen::Vector3d n_world(0, 0, -1);
  pl.normal = world_from_camera.R().transpose() * n_world;
  pl.d = 2.0 + n_world.dot(world_from_camera.translation);
  pl.centroid = world_from_camera.Inverse() * Eigen::Vector3d(0, 0, 2);
  pl.segment = 0;
  f.planes.push_back(pl);
  f.segments[0].kind = Segment::Kind::kPlane;
  f.segments[0].plane = 0;
  f.segments[0].vlad = {1.f, 0.f};
  f.segments[1].vlad = {0.f, 1.f};
  return f;
}

std::vector<Eigen::Vector3d> RandomPoints(int n, uint64_t seed) {
  Rng rng(seed);
  std::vector<Eigen::Vector3d> p;
  for (int i = 0; i < n; ++i) {
    p.emplace_back(rng.Uniform(-0.5, 0.5), rng.Uniform(-0.4, 0.4), rng.Uniform(1.0, 2.5));
  }
  return p;
}

MapUpdateInput AllOf(const FrameFeatures& f, const Intrinsics& k, const Rigid3& pose, int frame) {
  MapUpdateInput in;
  in.frame = frame;
  in.timestamp = frame / 30.0;
  in.map_from_camera = pose;
  in.features = &f;
  in.camera = &k;
  for (int i = 0; i < static_cast<int>(f.points.size()); ++i) in.points.push_back(i);
  in.planes = {0};
  return in;
}

TEST(KeyframePolicy, ThresholdsOnTranslationAndRotation) {
  Map map(0);
  KeyframePolicyOptions o;  // 5 cm, 5 deg
  EXPECT_TRUE(NeedsKeyframe(map, Rigid3::Identity(), o)) << "an empty map always takes one";
  Keyframe kf;
  kf.id = 0;
  map.mutable_keyframes().push_back(kf);
  EXPECT_FALSE(NeedsKeyframe(map, Rigid3(Eigen::Quaterniond::Identity(), {0.03, 0, 0}), o));
  EXPECT_TRUE(NeedsKeyframe(map, Rigid3(Eigen::Quaterniond::Identity(), {0.06, 0, 0}), o));
  EXPECT_FALSE(NeedsKeyframe(map, Rigid3(QuatFromRpyDeg(0, 0, 4), Eigen::Vector3d::Zero()), o));
  EXPECT_TRUE(NeedsKeyframe(map, Rigid3(QuatFromRpyDeg(0, 6, 0), Eigen::Vector3d::Zero()), o));
  // Close to a second keyframe is enough to be refused.
  kf.id = 1;
  kf.map_from_camera = Rigid3(Eigen::Quaterniond::Identity(), {1, 0, 0});
  map.mutable_keyframes().push_back(kf);
  EXPECT_FALSE(NeedsKeyframe(map, Rigid3(Eigen::Quaterniond::Identity(), {0.98, 0, 0}), o));
}

TEST(UpdateMap, NewLandmarksThenObservations) {
  const Intrinsics k;
  const auto pts = RandomPoints(10, 1);
  const FrameFeatures f = MakeFrame(pts, k);
  Map map(0);
  MappingOptions mo;
  const Rigid3 pose(QuatFromRpyDeg(5, -3, 10), Eigen::Vector3d(0.2, -0.1, 0.3));
  MapUpdateInput in = AllOf(f, k, pose, 0);
  in.force_keyframe = true;
  const MapUpdateResult r = UpdateMap(&map, in, mo);
  ASSERT_TRUE(r.keyframe_added);
  EXPECT_EQ(r.new_points, 10) << "the 2D point creates no landmark";
  EXPECT_EQ(r.new_planes, 1);
  ASSERT_EQ(map.points().size(), 10u);
  for (const auto& [id, lm] : map.points()) {
    const int meas = lm.observations.at(0).measurement;
    EXPECT_LT((lm.p_in_map - pose * pts[static_cast<size_t>(meas)]).norm(), 1e-12);
    EXPECT_EQ(lm.first_frame, 0);
    EXPECT_NEAR(lm.u, f.points[static_cast<size_t>(meas)].uv.x(), 1e-9);
  }
  const MapPlane& plane = map.planes().begin()->second;
  // The plane z = 2 in the camera maps to n_map = R n, d_map = d - n_map.t.
  const Eigen::Vector3d n_map = pose.R() * Eigen::Vector3d(0, 0, -1);
  EXPECT_LT((plane.normal - n_map).norm(), 1e-12);
  EXPECT_NEAR(plane.d, 2.0 - n_map.dot(pose.translation), 1e-12);
  const Eigen::Vector3d on_plane = pose * Eigen::Vector3d(0.3, 0.1, 2.0);
  EXPECT_NEAR(plane.normal.dot(on_plane) + plane.d, 0.0, 1e-12);
  ASSERT_EQ(map.keyframes()[0].segments.size(), 2u);
  EXPECT_EQ(map.keyframes()[0].segments[0].point_ids.size(), 5u);
  EXPECT_EQ(map.keyframes()[0].segments[0].plane_ids.size(), 1u);

  // Same pose: no keyframe, nothing changes.
  EXPECT_FALSE(UpdateMap(&map, AllOf(f, k, pose, 1), mo).keyframe_added);
  EXPECT_EQ(map.keyframes().size(), 1u);

  // A moved camera: 3 matched points observe, the rest create.
  const Rigid3 pose2 = pose * Rigid3(Eigen::Quaterniond::Identity(), {0.2, 0, 0});
  MapUpdateInput in2 = AllOf(f, k, pose2, 2);
  const std::vector<LandmarkId> ids = [&] {
    std::vector<LandmarkId> v;
    for (const auto& [id, lm] : map.points()) v.push_back(id);
    return v;
  }();
  for (int i = 0; i < 3; ++i) in2.point_matches.push_back({i, ids[static_cast<size_t>(i)]});
  in2.plane_matches.push_back({0, map.planes().begin()->first});
  const MapUpdateResult r2 = UpdateMap(&map, in2, mo);
  ASSERT_TRUE(r2.keyframe_added);
  EXPECT_EQ(r2.new_observations, 4);
  EXPECT_EQ(r2.new_points, 7);
  EXPECT_EQ(r2.new_planes, 0);
  EXPECT_EQ(map.points().at(ids[0]).observations.size(), 2u);
  EXPECT_EQ(map.points().size(), 17u);
  EXPECT_EQ(Stats(map).keyframes, 2);
}

TEST(UpdateMap, UnknownMatchedLandmarkBecomesNewLandmark) {
  const Intrinsics k;
  const FrameFeatures f = MakeFrame(RandomPoints(4, 2), k);
  Map map(1);
  MapUpdateInput in = AllOf(f, k, Rigid3::Identity(), 0);
  in.point_matches.push_back({0, 999});  // no such landmark: ignored
  const MapUpdateResult r = UpdateMap(&map, in, MappingOptions{});
  EXPECT_EQ(r.new_points, 4);
  EXPECT_EQ(r.new_observations, 0);
}

// With images (registration.photometric_verification) a keyframe keeps the image and the depth
// of the segments that are this map's only: segment 0's plane is classified to it, segment 1 has
// 1 of its 5 points in it, and the pixels without a segment are nobody's.
TEST(UpdateMap, AKeyframeKeepsTheDepthOfItsOwnSegmentsOnly) {
  const Intrinsics k;
  FrameFeatures f = MakeFrame(RandomPoints(10, 3), k);
  f.segment_labels = cv::Mat(k.height, k.width, CV_32S, cv::Scalar(-1));
  f.segment_labels(cv::Rect(20, 0, k.width - 20, 100)).setTo(0);
  f.segment_labels.rowRange(100, 200).setTo(1);
  Map map(1);
  MapUpdateInput in = AllOf(f, k, Rigid3::Identity(), 0);
  in.points = {0, 5};  // segment 0's first point, one of segment 1's five
  in.image = cv::Mat(k.height, k.width, CV_8U);
  for (int v = 0; v < k.height; ++v)
    for (int u = 0; u < k.width; ++u) in.image.at<uint8_t>(v, u) = static_cast<uint8_t>(v + 3 * u);
  in.depth = cv::Mat(k.height, k.width, CV_32F, cv::Scalar(1.5));
  ASSERT_TRUE(UpdateMap(&map, in, MappingOptions{}).keyframe_added);
  // Both images are cropped to the map's pixels: segment 0's columns 20 on of rows 0-99.
  const Keyframe& kf = map.keyframes().back();
  EXPECT_EQ(kf.image_origin, cv::Point(20, 0));
  ASSERT_EQ(kf.depth.size(), cv::Size(k.width - 20, 100));
  ASSERT_EQ(kf.image.size(), kf.depth.size());
  EXPECT_EQ(kf.image.at<uint8_t>(50, 300), in.image.at<uint8_t>(50, 320));
  EXPECT_EQ(kf.image.at<uint8_t>(7, 0), in.image.at<uint8_t>(7, 20));
  EXPECT_NE(kf.image.data, in.image.data) << "the keyframe must own a copy";
  EXPECT_EQ(kf.depth.at<float>(50, 10), 1.5f);  // segment 0
  // Every kept pixel is segment 0's: segment 1 (not this map's) and the pixels without a
  // segment are outside the crop.
  EXPECT_EQ(cv::countNonZero(kf.depth), 100 * (k.width - 20));
  // Three of segment 1's five points make it this map's too: rows 100-199.
  Map again(2);
  in.points = {0, 5, 6, 7};
  in.planes = {};
  ASSERT_TRUE(UpdateMap(&again, in, MappingOptions{}).keyframe_added);
  const Keyframe& kf2 = again.keyframes().back();
  EXPECT_EQ(kf2.image_origin, cv::Point(0, 100));
  ASSERT_EQ(kf2.depth.size(), cv::Size(k.width, 100));
  EXPECT_EQ(kf2.depth.at<float>(50, 10), 1.5f);  // frame pixel (10, 150)
  EXPECT_EQ(kf2.image.at<uint8_t>(50, 10), in.image.at<uint8_t>(150, 10));
  EXPECT_EQ(cv::countNonZero(kf2.depth), 100 * k.width);  // not segment 0 (1 of 5, no plane)
  // A map with no pixel of its own in the frame keeps no image.
  Map none(4);
  in.points = {};
  ASSERT_TRUE(UpdateMap(&none, in, MappingOptions{}).keyframe_added);
  EXPECT_TRUE(none.keyframes().back().image.empty());
  EXPECT_TRUE(none.keyframes().back().depth.empty());
  // Without images a keyframe keeps none.
  Map bare(3);
  MapUpdateInput plain = AllOf(f, k, Rigid3::Identity(), 0);
  ASSERT_TRUE(UpdateMap(&bare, plain, MappingOptions{}).keyframe_added);
  EXPECT_TRUE(bare.keyframes().back().image.empty());
  EXPECT_TRUE(bare.keyframes().back().depth.empty());
  // An image without a depth is not kept (ScorePhotometric needs both).
  Map image_only(5);
  plain.image = in.image;
  ASSERT_TRUE(UpdateMap(&image_only, plain, MappingOptions{}).keyframe_added);
  EXPECT_TRUE(image_only.keyframes().back().image.empty());
  // Pixels of the map's segments without a valid depth (0, NaN, negative) are outside the crop:
  // segment 0's first 30 columns and its last row have none.
  Map holes(6);
  in.points = {0, 5};
  in.planes = {0};  // segment 0 is this map's by its plane again
  in.depth(cv::Rect(20, 0, 10, 100)).setTo(std::numeric_limits<float>::quiet_NaN());
  in.depth(cv::Rect(30, 0, 10, 100)).setTo(-1.0);
  in.depth(cv::Rect(40, 99, k.width - 40, 1)).setTo(0.0);
  ASSERT_TRUE(UpdateMap(&holes, in, MappingOptions{}).keyframe_added);
  const Keyframe& kf3 = holes.keyframes().back();
  EXPECT_EQ(kf3.image_origin, cv::Point(40, 0));
  ASSERT_EQ(kf3.depth.size(), cv::Size(k.width - 40, 99));
  EXPECT_EQ(kf3.image.at<uint8_t>(0, 0), in.image.at<uint8_t>(0, 40));
}

TEST(LandmarkSetOf, LastNKeyframesAndAll) {
  const Intrinsics k;
  Map map(0);
  MappingOptions mo;
  for (int kf = 0; kf < 3; ++kf) {
    const FrameFeatures f = MakeFrame(RandomPoints(6, 10 + kf), k);
    MapUpdateInput in = AllOf(f, k, Rigid3(Eigen::Quaterniond::Identity(), {0.5 * kf, 0, 0}), kf);
    ASSERT_TRUE(UpdateMap(&map, in, mo).keyframe_added);
  }
  const LandmarkSet last = BuildLandmarkSet(map, 1);
  last.Check();
  EXPECT_EQ(last.points.size(), 6u);
  EXPECT_EQ(last.planes.size(), 1u);
  EXPECT_EQ(last.segments.size(), 2u);
  EXPECT_EQ(last.descriptors.rows, 6);
  const LandmarkSet all = BuildLandmarkSet(map, 0);
  all.Check();
  EXPECT_EQ(all.points.size(), 18u);
  EXPECT_EQ(all.segments.size(), 6u);
  // Removal keeps the set consistent: segments lose the ids.
  std::vector<LandmarkId> gone;
  for (const auto& p : all.points) {
    if (gone.size() < 4) gone.push_back(p.id);
  }
  map.RemovePoints(gone);
  const LandmarkSet after = BuildLandmarkSet(map, 0);
  after.Check();
  EXPECT_EQ(after.points.size(), 14u);
}

// A map of 4 keyframes seeing 40 points exactly; poses 1..3 and the points perturbed. Bundle
// adjustment must bring the poses back (keyframe 0 fixed: the gauge).
TEST(BundleAdjustment, RecoversPerturbedPosesAndKeepsFirstFixed) {
  const Intrinsics k;
  const auto world = RandomPoints(40, 3);
  std::vector<Rigid3> truth;
  for (int i = 0; i < 4; ++i) {
    truth.emplace_back(QuatFromRpyDeg(2 * i, -i, 3 * i), Eigen::Vector3d(0.05 * i, 0.02 * i, 0));
  }
  Map map(0);
  MappingOptions mo;
  std::vector<LandmarkId> ids;
  for (int i = 0; i < 4; ++i) {
    std::vector<Eigen::Vector3d> pc;
    for (const auto& p : world) pc.push_back(truth[static_cast<size_t>(i)].Inverse() * p);
    FrameFeatures f = MakeFrame(pc, k, truth[static_cast<size_t>(i)]);
    Rng rng(50 + i);
    Rigid3 pose = truth[static_cast<size_t>(i)];
    if (i > 0) {
      pose = pose * Rigid3(QuatFromRpyDeg(rng.Uniform(-1, 1), rng.Uniform(-1, 1), 0.5),
                           Eigen::Vector3d(0.01, -0.008, 0.006));
    }
    MapUpdateInput in = AllOf(f, k, pose, i);
    in.force_keyframe = true;
    if (i > 0) {
      for (int j = 0; j < 40; ++j) in.point_matches.push_back({j, ids[static_cast<size_t>(j)]});
      in.plane_matches.push_back({0, map.planes().begin()->first});
    }
    UpdateMap(&map, in, mo);
    if (i == 0) {
      for (const auto& kf : map.keyframes()) ids = kf.point_landmark;
    }
  }
  BundleAdjustmentOptions bo;
  bo.max_iterations = 50;
  const BundleAdjustmentResult r = BundleAdjust(&map, k, bo);
  ASSERT_TRUE(r.success) << r.reason;
  EXPECT_LT(r.final_cost, 1e-3 * r.initial_cost);
  EXPECT_EQ(r.keyframes, 4);
  EXPECT_EQ(r.points, 40);
  EXPECT_EQ(r.planes, 1);
  for (int i = 0; i < 4; ++i) {
    const Rigid3 d = truth[static_cast<size_t>(i)].Inverse() *
                     map.keyframes()[static_cast<size_t>(i)].map_from_camera;
    EXPECT_LT(d.translation.norm(), 1e-4) << "keyframe " << i;
    EXPECT_LT(RotationAngle(d), 1e-4) << "keyframe " << i;
  }
  for (size_t j = 0; j < ids.size() && j < world.size(); ++j) {
    EXPECT_LT((map.points().at(ids[j]).p_in_map - world[j]).norm(), 1e-4);
  }
}

TEST(BundleAdjustment, SyncIsDeterministicAndAsyncMatchesIt) {
  const Intrinsics k;
  const auto world = RandomPoints(30, 4);
  Map map(0);
  std::vector<LandmarkId> ids;
  for (int i = 0; i < 3; ++i) {
    const Rigid3 T(QuatFromRpyDeg(0, i, 0), Eigen::Vector3d(0.1 * i, 0, 0));
    std::vector<Eigen::Vector3d> pc;
    Rng rng(7 + i);
    for (const auto& p : world) {
      pc.push_back(T.Inverse() * p + Eigen::Vector3d(rng.Normal(0, 0.003), rng.Normal(0, 0.003),
                                                     rng.Normal(0, 0.003)));
    }
    FrameFeatures f = MakeFrame(pc, k);
    MapUpdateInput in = AllOf(f, k, T, i);
    in.force_keyframe = true;
    for (size_t j = 0; j < ids.size(); ++j)
      in.point_matches.push_back({static_cast<int>(j), ids[j]});
    UpdateMap(&map, in, MappingOptions{});
    if (i == 0) ids = map.keyframes()[0].point_landmark;
  }
  BundleAdjustmentOptions bo;
  Map a = map, b = map;
  ASSERT_TRUE(BundleAdjust(&a, k, bo).success);
  ASSERT_TRUE(BundleAdjust(&b, k, bo).success);
  for (size_t i = 0; i < a.keyframes().size(); ++i) {
    EXPECT_EQ(a.keyframes()[i].map_from_camera.translation,
              b.keyframes()[i].map_from_camera.translation);
  }
  bo.mode = "async";
  EXPECT_EQ(bo.async_priority, "low") << "the default (docs/performance.md)";
  // The worker's priority changes when it runs, not what it computes.
  for (const char* priority : {"idle", "low", "normal"}) {
    SCOPED_TRACE(priority);
    bo.async_priority = priority;
    AsyncBundleAdjuster async(k, bo);
    ASSERT_TRUE(async.Submit(map));
    EXPECT_FALSE(async.Submit(map)) << "one job at a time";
    async.Wait();
    EXPECT_TRUE(async.priority_applied()) << "lowering a thread's priority needs no privilege";
    auto done = async.TakeResult();
    ASSERT_TRUE(done.has_value());
    ASSERT_TRUE(done->result.success);
    Map live = map;
    MergeAdjustedMap(done->adjusted, done->snapshot_keyframes, &live);
    for (size_t i = 0; i < a.keyframes().size(); ++i) {
      EXPECT_LT((live.keyframes()[i].map_from_camera.translation -
                 a.keyframes()[i].map_from_camera.translation)
                    .norm(),
                1e-12);
    }
  }
}

TEST(BundleAdjustment, BadOptionsNameTheField) {
  const auto expect_error_naming = [](const BundleAdjustmentOptions& bo, const std::string& field) {
    try {
      bo.Check();
      ADD_FAILURE() << "no error for a bad " << field;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  BundleAdjustmentOptions bo;
  bo.mode = "sometimes";
  expect_error_naming(bo, "ba.mode");
  bo.mode = "async";
  bo.async_priority = "high";
  expect_error_naming(bo, "ba.async_priority");
}

}  // namespace
}  // namespace jr
