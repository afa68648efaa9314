// Asynchronous bundle adjustment overlapping tracking (issue 10, the ThreadSanitizer stage):
// the worker adjusts a snapshot while the main thread keeps adding keyframes to the live map,
// reading it and building landmark sets, then the result is merged. Under TSan
// (scripts/test-tsan.sh) any unsynchronised access between the two threads is a report.
#include <gtest/gtest.h>

#include <cmath>

#include "core/rng.h"
#include "mapping/bundle_adjustment.h"
#include "mapping/map.h"

namespace jr {
namespace {

// n 3D points seen from world_from_camera (descriptor row i is a one-hot pattern of i), split
// into two segments; segment 0 also holds a plane z = 2 (world).
FrameFeatures MakeFrame(const std::vector<Eigen::Vector3d>& world, const Intrinsics& k,
                        const Rigid3& world_from_camera, Rng* noise) {
  FrameFeatures f;
  const int n = static_cast<int>(world.size());
  f.descriptors = cv::Mat::zeros(n, 128, CV_32F);
  f.segments.resize(2);
  const Rigid3 camera_from_world = world_from_camera.Inverse();
  for (int i = 0; i < n; ++i) {
    PointMeasurement m;
    m.has_depth = true;
    m.p_in_camera =
        camera_from_world * world[static_cast<size_t>(i)] +
        Eigen::Vector3d(noise->Normal(0, 0.002), noise->Normal(0, 0.002), noise->Normal(0, 0.002));
    m.uv = k.Project(m.p_in_camera);
    m.sigma_z = DepthSigma(m.p_in_camera.z());
    m.segment = i < n / 2 ? 0 : 1;
    f.segments[static_cast<size_t>(m.segment)].points.push_back(i);
    f.points.push_back(m);
    f.descriptors.at<float>(i, i % 128) = 1.f + static_cast<float>(i / 128);
  }
  PlaneMeasurement pl;
  const Eigen::Vector3d n_world(0, 0, -1);
  pl.normal = world_from_camera.R().transpose() * n_world;
  pl.d = 2.0 + n_world.dot(world_from_camera.translation);
  pl.centroid = camera_from_world * Eigen::Vector3d(0, 0, 2);
  pl.segment = 0;
  f.planes.push_back(pl);
  f.segments[0].kind = Segment::Kind::kPlane;
  f.segments[0].plane = 0;
  f.segments[0].vlad = {1.f, 0.f};
  f.segments[1].vlad = {0.f, 1.f};
  return f;
}

class LiveMap {
 public:
  LiveMap() : world_(MakeWorld()), noise_(99) {}
  // Adds keyframe i (camera moving along x), matching every point to the landmarks of keyframe 0.
  void AddKeyframe(int i) {
    const Rigid3 pose(QuatFromRpyDeg(0.5 * i, -0.3 * i, 0.2 * i),
                      Eigen::Vector3d(0.04 * i, 0.01 * i, 0));
    frames_.push_back(std::make_unique<FrameFeatures>(MakeFrame(world_, k_, pose, &noise_)));
    const FrameFeatures& f = *frames_.back();
    MapUpdateInput in;
    in.frame = i;
    in.timestamp = i / 30.0;
    in.map_from_camera = pose;
    in.features = &f;
    in.camera = &k_;
    for (int j = 0; j < static_cast<int>(f.points.size()); ++j) in.points.push_back(j);
    in.planes = {0};
    in.force_keyframe = true;
    if (!ids_.empty()) {
      for (size_t j = 0; j < ids_.size(); ++j)
        in.point_matches.push_back({static_cast<int>(j), ids_[j]});
      in.plane_matches.push_back({0, map.planes().begin()->first});
    }
    const MapUpdateResult r = UpdateMap(&map, in, MappingOptions{});
    ASSERT_TRUE(r.keyframe_added);
    if (ids_.empty()) ids_ = map.keyframes()[0].point_landmark;
  }
  // What tracking reads from the live map every frame.
  double ReadEverything() const {
    double s = 0;
    for (const auto& kf : map.keyframes()) s += kf.map_from_camera.translation.norm();
    for (const auto& [id, p] : map.points()) s += p.p_in_map.norm() + p.descriptor.at<float>(0, 0);
    for (const auto& [id, p] : map.planes()) s += p.d;
    const LandmarkSet set = BuildLandmarkSet(map, 5);
    s += static_cast<double>(set.points.size());
    return s;
  }
  const Intrinsics& camera() const { return k_; }
  Map map{0};

 private:
  static std::vector<Eigen::Vector3d> MakeWorld() {
    Rng rng(11);
    std::vector<Eigen::Vector3d> p;
    for (int i = 0; i < 120; ++i) {
      p.emplace_back(rng.Uniform(-0.6, 0.6), rng.Uniform(-0.4, 0.4), rng.Uniform(1.0, 2.5));
    }
    return p;
  }
  Intrinsics k_;
  std::vector<Eigen::Vector3d> world_;
  Rng noise_;
  std::vector<LandmarkId> ids_;
  std::vector<std::unique_ptr<FrameFeatures>> frames_;
};

TEST(AsyncBundleAdjustmentOverlap, TrackingGoesOnWhileTheWorkerAdjustsAndResultsMerge) {
  LiveMap live;
  int next = 0;
  for (; next < 6; ++next) live.AddKeyframe(next);
  BundleAdjustmentOptions bo;
  bo.mode = "async";
  bo.max_iterations = 30;
  // This test is about the threads' accesses; at the default low priority the worker could wait
  // long for a core while this thread spins and another test runs beside it (ctest -j2).
  bo.async_priority = "normal";
  AsyncBundleAdjuster async(live.camera(), bo);
  int overlapped = 0, merges = 0;
  double checksum = 0;
  for (int round = 0; round < 4; ++round) {
    const int snapshot = static_cast<int>(live.map.keyframes().size());
    ASSERT_TRUE(async.Submit(live.map)) << "round " << round;
    EXPECT_FALSE(async.Submit(live.map)) << "one job at a time";
    // Track while the worker runs: at most a few keyframes per round, so the map stays small.
    for (int added = 0; added < 3 && async.busy(); ++added) {
      live.AddKeyframe(next++);
      checksum += live.ReadEverything();
      if (async.busy()) ++overlapped;  // the update ran entirely while the worker was busy
    }
    std::optional<AsyncBundleAdjuster::Done> done;
    while (!(done = async.TakeResult())) checksum += live.ReadEverything();
    ASSERT_TRUE(done->result.success) << done->result.reason;
    EXPECT_EQ(done->snapshot_keyframes, snapshot);
    EXPECT_LE(done->result.final_cost, done->result.initial_cost);
    const size_t before = live.map.keyframes().size();
    MergeAdjustedMap(done->adjusted, done->snapshot_keyframes, &live.map);
    ++merges;
    ASSERT_EQ(live.map.keyframes().size(), before) << "merging keeps keyframes added meanwhile";
    for (const auto& kf : live.map.keyframes()) {
      ASSERT_TRUE(kf.map_from_camera.translation.allFinite());
    }
    // Keyframe 0 is the gauge: fixed by the adjustment and by the merge.
    EXPECT_LT(live.map.keyframes()[0].map_from_camera.translation.norm(), 1e-12);
  }
  EXPECT_EQ(merges, 4);
  EXPECT_TRUE(std::isfinite(checksum));
  // The point of the test: map updates really ran while a job was in flight.
  EXPECT_GE(overlapped, 1) << "bundle adjustment never overlapped tracking";
}

}  // namespace
}  // namespace jr
