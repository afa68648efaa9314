#pragma once
// Bundle adjustment of one map (paper, "Map Update and Bundle Adjustment"): keyframe poses and
// landmarks minimise 3D point residuals (weighted by sigma_Z), 2D reprojection residuals and
// plane residuals, with the first keyframe fixed and a robust (Huber) loss. Maps are
// independent: no constraint links two maps (paper). Ceres stays inside bundle_adjustment.cpp.
//
// Plane landmarks use a minimal parameterisation: the unit normal lives on the sphere (Ceres
// SphereManifold<3>, two degrees of freedom) and the offset d is a plain scalar.
#include <condition_variable>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "geometry/camera.h"
#include "mapping/map.h"

namespace jr {

struct BundleAdjustmentOptions {
  // "async" (default: a thread per map, tracking never waits), "sync" (on the tracking thread,
  // deterministic: what batch scoring uses), "off"
  std::string mode = "async";
  int every_keyframes = 1;   // run after every n-th new keyframe of a map, >= 1
  int max_iterations = 15;   // Levenberg-Marquardt iterations, >= 1
  int window_keyframes = 0;  // optimise only the last n keyframes (older fixed); 0 = all, >= 0
  double huber = 2.0;        // Huber threshold in sigmas, > 0
  double min_point_sigma_m = 0.002;  // floor on sigma_Z of 3D point residuals, > 0
  double pixel_sigma = 1.0;          // px, std of 2D keypoints, > 0
  double normal_sigma = 0.01;        // std of plane normal components, > 0
  double offset_sigma_m = 0.01;      // std of plane offsets, m, > 0
  bool use_2d_points = true;         // reprojection residuals of 2D point observations
  bool use_planes = true;
  int min_keyframes = 2;  // maps with fewer keyframes are not adjusted, >= 2
  // The async worker thread's scheduling priority: "idle" (Linux SCHED_IDLE: it runs on CPU time
  // that tracking leaves idle), "low" (nice 19 for that thread alone) or "normal" (an equal of
  // the tracking threads). A lower priority keeps the worker from slowing the frames down; on a
  // host whose cores are all busy it postpones the merges (docs/performance.md).
  std::string async_priority = "low";
  void Check() const;
  bool off() const { return mode == "off"; }
  bool async() const { return mode == "async"; }
};

struct BundleAdjustmentResult {
  bool success = false;
  std::string reason;
  int keyframes = 0, points = 0, planes = 0, residuals = 0, iterations = 0;
  double initial_cost = 0.0, final_cost = 0.0;
  double total_ms = 0.0;
};

// Adjusts the map in place. Deterministic (single-threaded Ceres).
BundleAdjustmentResult BundleAdjust(Map* map, const Intrinsics& camera,
                                    const BundleAdjustmentOptions& options);

// Copies the adjusted poses and landmarks of `adjusted` (a bundle-adjusted snapshot of `live`
// taken when it had `snapshot_keyframes` keyframes) into `live`. Keyframes added after the
// snapshot are moved by the correction of the snapshot's last keyframe; landmarks removed or
// created since the snapshot are left as they are.
void MergeAdjustedMap(const Map& adjusted, int snapshot_keyframes, Map* live);

// The asynchronous bundle adjuster of one map: a worker thread that adjusts snapshots. Tracking
// never waits: Submit() is ignored while a job runs, TakeResult() returns a finished job.
class AsyncBundleAdjuster {
 public:
  AsyncBundleAdjuster(const Intrinsics& camera, const BundleAdjustmentOptions& options);
  ~AsyncBundleAdjuster();
  AsyncBundleAdjuster(const AsyncBundleAdjuster&) = delete;
  AsyncBundleAdjuster& operator=(const AsyncBundleAdjuster&) = delete;

  // Starts adjusting a copy of `map` unless a job is running; returns whether it started.
  bool Submit(const Map& map);
  struct Done {
    Map adjusted;
    int snapshot_keyframes = 0;
    BundleAdjustmentResult result;
  };
  std::optional<Done> TakeResult();
  bool busy() const;
  void Wait();  // blocks until the running job (if any) finished
  // Whether the worker runs at options.async_priority (false: the system refused, it runs at
  // normal priority); known once the worker started, i.e. after a Wait() on a submitted job.
  bool priority_applied() const;

 private:
  void Loop();
  Intrinsics camera_;
  BundleAdjustmentOptions options_;
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::unique_ptr<Map> job_;
  std::optional<Done> done_;
  bool running_ = false, stop_ = false, priority_applied_ = false;
  std::thread thread_;
};

}  // namespace jr
