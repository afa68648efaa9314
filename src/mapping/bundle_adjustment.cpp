#include "mapping/bundle_adjustment.h"

#include <ceres/ceres.h>
#include <ceres/manifold.h>
#include <pthread.h>
#include <sched.h>
#include <sys/resource.h>
#include <unistd.h>

#include <array>
#include <unordered_map>

#include "core/error.h"
#include "core/timer.h"

namespace jr {

void BundleAdjustmentOptions::Check() const {
  JR_CHECK(mode == "sync" || mode == "async" || mode == "off",
           "ba.mode must be \"sync\", \"async\" or \"off\", got \"" + mode + "\"");
  JR_CHECK(every_keyframes >= 1, "ba.every_keyframes must be >= 1");
  JR_CHECK(max_iterations >= 1, "ba.max_iterations must be >= 1");
  JR_CHECK(window_keyframes >= 0, "ba.window_keyframes must be >= 0");
  JR_CHECK(huber > 0, "ba.huber must be > 0");
  JR_CHECK(min_point_sigma_m > 0, "ba.min_point_sigma_m must be > 0");
  JR_CHECK(pixel_sigma > 0, "ba.pixel_sigma must be > 0");
  JR_CHECK(normal_sigma > 0, "ba.normal_sigma must be > 0");
  JR_CHECK(offset_sigma_m > 0, "ba.offset_sigma_m must be > 0");
  JR_CHECK(min_keyframes >= 2, "ba.min_keyframes must be >= 2");
  JR_CHECK(
      async_priority == "idle" || async_priority == "low" || async_priority == "normal",
      "ba.async_priority must be \"idle\", \"low\" or \"normal\", got \"" + async_priority + "\"");
}

namespace {

// Pose blocks: q = map_from_camera rotation (Eigen x,y,z,w order), t = translation.
template <typename T>
Eigen::Matrix<T, 3, 1> CameraFromMap(const T* q, const T* t, const Eigen::Matrix<T, 3, 1>& p) {
  const Eigen::Map<const Eigen::Quaternion<T>> rot(q);
  const Eigen::Map<const Eigen::Matrix<T, 3, 1>> tr(t);
  return rot.conjugate() * (p - tr);
}

struct Point3dCost {
  Eigen::Vector3d measured;
  double inv_sigma;
  template <typename T>
  bool operator()(const T* q, const T* t, const T* p, T* r) const {
    const Eigen::Matrix<T, 3, 1> pc = CameraFromMap(q, t, Eigen::Matrix<T, 3, 1>(p[0], p[1], p[2]));
    for (int i = 0; i < 3; ++i) r[i] = (pc[i] - T(measured[i])) * T(inv_sigma);
    return true;
  }
};

struct Point2dCost {
  Eigen::Vector2d uv;
  Intrinsics k;
  double inv_sigma;
  template <typename T>
  bool operator()(const T* q, const T* t, const T* p, T* r) const {
    const Eigen::Matrix<T, 3, 1> pc = CameraFromMap(q, t, Eigen::Matrix<T, 3, 1>(p[0], p[1], p[2]));
    if (pc[2] < T(1e-3)) {
      r[0] = r[1] = T(0);
      return true;
    }
    r[0] = (T(k.fx) * pc[0] / pc[2] + T(k.cx) - T(uv.x())) * T(inv_sigma);
    r[1] = (T(k.fy) * pc[1] / pc[2] + T(k.cy) - T(uv.y())) * T(inv_sigma);
    return true;
  }
};

// Plane n.x + d = 0 in the map frame seen in the camera: n_c = R^T n, d_c = d + n.t.
struct PlaneCost {
  Eigen::Vector3d normal;
  double d;
  double inv_normal_sigma, inv_offset_sigma;
  template <typename T>
  bool operator()(const T* q, const T* t, const T* n, const T* dd, T* r) const {
    const Eigen::Map<const Eigen::Quaternion<T>> rot(q);
    const Eigen::Matrix<T, 3, 1> nm(n[0], n[1], n[2]);
    const Eigen::Matrix<T, 3, 1> nc = rot.conjugate() * nm;
    const T dc = dd[0] + nm.dot(Eigen::Matrix<T, 3, 1>(t[0], t[1], t[2]));
    for (int i = 0; i < 3; ++i) r[i] = (nc[i] - T(normal[i])) * T(inv_normal_sigma);
    r[3] = (dc - T(d)) * T(inv_offset_sigma);
    return true;
  }
};

}  // namespace

BundleAdjustmentResult BundleAdjust(Map* map, const Intrinsics& camera,
                                    const BundleAdjustmentOptions& options) {
  options.Check();
  BundleAdjustmentResult res;
  Timer timer;
  auto& kfs = map->mutable_keyframes();
  const int n_kf = static_cast<int>(kfs.size());
  res.keyframes = n_kf;
  if (n_kf < options.min_keyframes) {
    res.reason = "too few keyframes";
    return res;
  }
  const int first_free =
      options.window_keyframes > 0 ? std::max(1, n_kf - options.window_keyframes) : 1;

  std::vector<std::array<double, 7>> poses(static_cast<size_t>(n_kf));
  for (int k = 0; k < n_kf; ++k) {
    const Rigid3& T = kfs[static_cast<size_t>(k)].map_from_camera;
    auto& b = poses[static_cast<size_t>(k)];
    b = {T.rotation.x(),    T.rotation.y(),    T.rotation.z(),   T.rotation.w(),
         T.translation.x(), T.translation.y(), T.translation.z()};
  }
  ceres::Problem::Options po;
  po.manifold_ownership = ceres::TAKE_OWNERSHIP;
  po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;  // one loss shared by all blocks
  std::unique_ptr<ceres::LossFunction> loss(new ceres::HuberLoss(options.huber));
  ceres::Problem problem(po);
  std::vector<bool> pose_used(static_cast<size_t>(n_kf), false);
  auto add_pose = [&](int k) {
    if (pose_used[static_cast<size_t>(k)]) return;
    pose_used[static_cast<size_t>(k)] = true;
    double* b = poses[static_cast<size_t>(k)].data();
    problem.AddParameterBlock(b, 4, new ceres::EigenQuaternionManifold());
    problem.AddParameterBlock(b + 4, 3);
    if (k < first_free) {
      problem.SetParameterBlockConstant(b);
      problem.SetParameterBlockConstant(b + 4);
    }
  };

  // Landmarks observed by at least two keyframes, one of them free.
  std::unordered_map<LandmarkId, std::array<double, 3>> points;
  for (const auto& [id, lm] : map->points()) {
    if (lm.observations.size() < 2) continue;
    bool any_free = false;
    for (const Observation& o : lm.observations) any_free |= o.keyframe >= first_free;
    if (!any_free) continue;
    points[id] = {lm.p_in_map.x(), lm.p_in_map.y(), lm.p_in_map.z()};
  }
  std::unordered_map<LandmarkId, std::array<double, 4>> planes;
  if (options.use_planes) {
    for (const auto& [id, lm] : map->planes()) {
      if (lm.observations.size() < 2) continue;
      planes[id] = {lm.normal.x(), lm.normal.y(), lm.normal.z(), lm.d};
    }
  }
  // Deterministic residual order: by landmark id (std::map order), then observation order.
  for (const auto& [id, lm] : map->points()) {
    auto it = points.find(id);
    if (it == points.end()) continue;
    for (const Observation& o : lm.observations) {
      const Keyframe& kf = kfs[static_cast<size_t>(o.keyframe)];
      const PointMeasurement& pm = kf.points[static_cast<size_t>(o.measurement)];
      if (!pm.has_depth && !options.use_2d_points) continue;
      add_pose(o.keyframe);
      double* b = poses[static_cast<size_t>(o.keyframe)].data();
      if (pm.has_depth) {
        const double sigma = std::max(pm.sigma_z, options.min_point_sigma_m);
        problem.AddResidualBlock(new ceres::AutoDiffCostFunction<Point3dCost, 3, 4, 3, 3>(
                                     new Point3dCost{pm.p_in_camera, 1.0 / sigma}),
                                 loss.get(), b, b + 4, it->second.data());
      } else {
        problem.AddResidualBlock(new ceres::AutoDiffCostFunction<Point2dCost, 2, 4, 3, 3>(
                                     new Point2dCost{pm.uv, camera, 1.0 / options.pixel_sigma}),
                                 loss.get(), b, b + 4, it->second.data());
      }
      ++res.residuals;
    }
    ++res.points;
  }
  for (const auto& [id, lm] : map->planes()) {
    auto it = planes.find(id);
    if (it == planes.end()) continue;
    double* n = it->second.data();
    problem.AddParameterBlock(n, 3, new ceres::SphereManifold<3>());
    problem.AddParameterBlock(n + 3, 1);
    for (const Observation& o : lm.observations) {
      const Keyframe& kf = kfs[static_cast<size_t>(o.keyframe)];
      const PlaneMeasurement& pm = kf.planes[static_cast<size_t>(o.measurement)];
      add_pose(o.keyframe);
      double* b = poses[static_cast<size_t>(o.keyframe)].data();
      problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<PlaneCost, 4, 4, 3, 3, 1>(new PlaneCost{
              pm.normal, pm.d, 1.0 / options.normal_sigma, 1.0 / options.offset_sigma_m}),
          loss.get(), b, b + 4, n, n + 3);
      ++res.residuals;
    }
    ++res.planes;
  }
  if (res.residuals == 0 || !pose_used[0]) {
    // Without the first keyframe in the problem the gauge is free: anchor nothing, skip.
    if (res.residuals == 0) {
      res.reason = "no residuals";
      return res;
    }
    add_pose(0);
  }
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::SPARSE_SCHUR;
  so.max_num_iterations = options.max_iterations;
  so.num_threads = 1;  // deterministic
  so.logging_type = ceres::SILENT;
  so.minimizer_progress_to_stdout = false;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  res.initial_cost = summary.initial_cost;
  res.final_cost = summary.final_cost;
  res.iterations = static_cast<int>(summary.iterations.size());
  if (!summary.IsSolutionUsable() || summary.final_cost > summary.initial_cost) {
    res.reason = "solver: " + summary.message;
    res.total_ms = timer.ElapsedMs();
    return res;
  }
  for (int k = first_free; k < n_kf; ++k) {
    if (!pose_used[static_cast<size_t>(k)]) continue;
    const auto& b = poses[static_cast<size_t>(k)];
    kfs[static_cast<size_t>(k)].map_from_camera =
        Rigid3(Eigen::Quaterniond(b[3], b[0], b[1], b[2]), Eigen::Vector3d(b[4], b[5], b[6]));
  }
  for (auto& [id, p] : points) map->mutable_points()[id].p_in_map = {p[0], p[1], p[2]};
  for (auto& [id, p] : planes) {
    MapPlane& lm = map->mutable_planes()[id];
    lm.normal = Eigen::Vector3d(p[0], p[1], p[2]).normalized();
    lm.d = p[3];
  }
  res.success = true;
  res.total_ms = timer.ElapsedMs();
  return res;
}

void MergeAdjustedMap(const Map& adjusted, int snapshot_keyframes, Map* live) {
  auto& kfs = live->mutable_keyframes();
  const int n = std::min<int>(snapshot_keyframes, static_cast<int>(adjusted.keyframes().size()));
  if (n <= 0) return;
  const Rigid3 before = kfs[static_cast<size_t>(n - 1)].map_from_camera;
  for (int k = 0; k < n && k < static_cast<int>(kfs.size()); ++k) {
    kfs[static_cast<size_t>(k)].map_from_camera =
        adjusted.keyframes()[static_cast<size_t>(k)].map_from_camera;
  }
  const Rigid3 correction = kfs[static_cast<size_t>(n - 1)].map_from_camera * before.Inverse();
  for (size_t k = static_cast<size_t>(n); k < kfs.size(); ++k) {
    kfs[k].map_from_camera = correction * kfs[k].map_from_camera;
  }
  for (auto& [id, p] : live->mutable_points()) {
    auto it = adjusted.points().find(id);
    if (it != adjusted.points().end()) {
      p.p_in_map = it->second.p_in_map;
    } else {
      p.p_in_map = correction * p.p_in_map;  // created after the snapshot
    }
  }
  for (auto& [id, p] : live->mutable_planes()) {
    auto it = adjusted.planes().find(id);
    if (it != adjusted.planes().end()) {
      p.normal = it->second.normal;
      p.d = it->second.d;
    }
  }
}

AsyncBundleAdjuster::AsyncBundleAdjuster(const Intrinsics& camera,
                                         const BundleAdjustmentOptions& options)
    : camera_(camera), options_(options) {
  thread_ = std::thread([this] { Loop(); });
}

AsyncBundleAdjuster::~AsyncBundleAdjuster() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  cv_.notify_all();
  thread_.join();
}

bool AsyncBundleAdjuster::Submit(const Map& map) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (running_ || job_ || done_) return false;
  job_ = std::make_unique<Map>(map);  // the snapshot: the worker never touches the live map
  cv_.notify_all();
  return true;
}

std::optional<AsyncBundleAdjuster::Done> AsyncBundleAdjuster::TakeResult() {
  std::lock_guard<std::mutex> lock(mutex_);
  std::optional<Done> out = std::move(done_);
  done_.reset();
  return out;
}

bool AsyncBundleAdjuster::busy() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return running_ || job_ != nullptr;
}

bool AsyncBundleAdjuster::priority_applied() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return priority_applied_;
}

void AsyncBundleAdjuster::Wait() {
  std::unique_lock<std::mutex> lock(mutex_);
  cv_.wait(lock, [this] { return !running_ && !job_; });
}

// Sets the calling thread's scheduling priority ("idle", "low" or "normal", options.Check());
// "idle" falls back to "low" where SCHED_IDLE is missing or refused; false when the system
// refused both. Linux applies a nice value set for a thread id to that thread.
static bool SetThisThreadPriority(const std::string& priority) {
  if (priority == "normal") return true;
#ifdef SCHED_IDLE
  if (priority == "idle") {
    sched_param param{};
    param.sched_priority = 0;
    if (pthread_setschedparam(pthread_self(), SCHED_IDLE, &param) == 0) return true;
  }
#endif
#ifdef __linux__
  return setpriority(PRIO_PROCESS, static_cast<id_t>(gettid()), 19) == 0;
#else
  return false;
#endif
}

void AsyncBundleAdjuster::Loop() {
  // A refusal leaves the worker at normal priority: slower frames, same results.
  const bool applied = SetThisThreadPriority(options_.async_priority);
  std::unique_lock<std::mutex> lock(mutex_);
  priority_applied_ = applied;
  for (;;) {
    cv_.wait(lock, [this] { return stop_ || job_ != nullptr; });
    if (stop_) return;
    std::unique_ptr<Map> map = std::move(job_);
    running_ = true;
    lock.unlock();
    Done d;
    d.snapshot_keyframes = static_cast<int>(map->keyframes().size());
    d.result = BundleAdjust(map.get(), camera_, options_);
    d.adjusted = std::move(*map);
    lock.lock();
    running_ = false;
    done_ = std::move(d);
    cv_.notify_all();
  }
}

}  // namespace jr
