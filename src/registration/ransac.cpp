#include "registration/ransac.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.h"
#include "core/rng.h"
#include "core/timer.h"

namespace jr {
namespace {

// Per-hypothesis quantities that do not depend on the pose.
struct Prepared {
  std::vector<double> thr3d;  // 3D point thresholds (m); 0 for 2D points
  std::vector<int> pool3d;    // >= 0: point index, < 0: -(plane index) - 1
  int n2d = 0, n3d = 0;
  double cos_max = 1.0;
};

double PointThreshold(double sigma_z, const RansacOptions& o) {
  return std::max(o.min_sigma_m, o.sigma_z_multiplier * sigma_z);
}

// Squared normalised residual (1 = on the threshold) of a point under T, or +inf if undefined.
inline double PointError(const PointCorrespondence& c, double thr3d, const Eigen::Matrix3d& R,
                         const Eigen::Vector3d& t, const Eigen::Matrix3d& Rt,
                         const RansacOptions& o) {
  if (c.has_depth) {
    const double e2 = (R * c.p_in_camera + t - c.p_in_map).squaredNorm();
    return e2 / (thr3d * thr3d);
  }
  const Eigen::Vector3d q = Rt * (c.p_in_map - t);  // landmark in the camera frame
  const double along = q.dot(c.bearing);
  if (along <= 0.0) return std::numeric_limits<double>::infinity();
  const double e2 = std::max(0.0, q.squaredNorm() - along * along);
  const double thr = PointThreshold(DepthSigma(q.z()), o);
  return e2 / (thr * thr);
}

inline double PlaneError(const PlaneCorrespondence& c, const Eigen::Matrix3d& R,
                         const Eigen::Vector3d& t, const RansacOptions& o, double cos_max) {
  const Eigen::Vector3d n = R * c.normal_in_camera;
  const double cs = std::clamp(n.dot(c.normal_in_map), -1.0, 1.0);
  if (cs < cos_max) return std::numeric_limits<double>::infinity();
  const double angle = std::acos(cs) / (o.plane_max_angle_deg * M_PI / 180.0);
  const double off =
      std::abs(c.d_in_camera - c.normal_in_map.dot(t) - c.d_in_map) / o.plane_max_offset_m;
  const double e = std::max(angle, off);
  return e * e;
}

struct Score {
  double msac = std::numeric_limits<double>::infinity();
  int inliers3d_pool = 0;  // inlier 3D points + planes
  int inlier_points = 0;   // inlier points (2D + 3D)
};

Score Evaluate(const Correspondences& corrs, const Prepared& prep, const Rigid3& T,
               const RansacOptions& o) {
  const Eigen::Matrix3d R = T.R();
  const Eigen::Matrix3d Rt = R.transpose();
  const Eigen::Vector3d& t = T.translation;
  Score s;
  s.msac = 0.0;
  for (size_t i = 0; i < corrs.points.size(); ++i) {
    const double e = PointError(corrs.points[i], prep.thr3d[i], R, t, Rt, o);
    if (e < 1.0) {
      s.msac += e;
      ++s.inlier_points;
      if (corrs.points[i].has_depth) ++s.inliers3d_pool;
    } else {
      s.msac += 1.0;
    }
  }
  for (const PlaneCorrespondence& c : corrs.planes) {
    const double e = PlaneError(c, R, t, o, prep.cos_max);
    if (e < 1.0) {
      s.msac += e;
      ++s.inliers3d_pool;
    } else {
      s.msac += 1.0;
    }
  }
  return s;
}

Plane3 CameraPlane(const PlaneCorrespondence& c) { return {c.normal_in_camera, c.d_in_camera}; }
Plane3 MapPlane(const PlaneCorrespondence& c) { return {c.normal_in_map, c.d_in_map}; }

// Cheap invariants of a 3D sample (distances, angles, point-plane distances) under any rigid
// motion; samples that break them cannot be all inliers.
bool SampleConsistent(const Correspondences& corrs, const Prepared& prep, const int (&s)[3],
                      const RansacOptions& o) {
  const double max_angle = o.plane_max_angle_deg * M_PI / 180.0;
  for (int a = 0; a < 3; ++a)
    for (int b = a + 1; b < 3; ++b) {
      const int i = s[a], j = s[b];
      if (i >= 0 && j >= 0) {
        const auto &p = corrs.points[i], &q = corrs.points[j];
        const double dc = (p.p_in_camera - q.p_in_camera).norm(),
                     dm = (p.p_in_map - q.p_in_map).norm();
        if (std::abs(dc - dm) > prep.thr3d[i] + prep.thr3d[j]) return false;
      } else if (i < 0 && j < 0) {
        const auto &p = corrs.planes[-i - 1], &q = corrs.planes[-j - 1];
        const double ac =
            std::acos(std::clamp(p.normal_in_camera.dot(q.normal_in_camera), -1.0, 1.0));
        const double am = std::acos(std::clamp(p.normal_in_map.dot(q.normal_in_map), -1.0, 1.0));
        if (std::abs(ac - am) > 2.0 * max_angle) return false;
      } else {
        const int pi = i >= 0 ? i : j, li = -(i >= 0 ? j : i) - 1;
        const auto& p = corrs.points[pi];
        const auto& l = corrs.planes[li];
        const double sc = l.normal_in_camera.dot(p.p_in_camera) + l.d_in_camera;
        const double sm = l.normal_in_map.dot(p.p_in_map) + l.d_in_map;
        if (std::abs(sc - sm) > prep.thr3d[pi] + o.plane_max_offset_m) return false;
      }
    }
  return true;
}

// Solves a 3D sample (indices into prep.pool3d encoding) with the matching minimal solver.
std::optional<Rigid3> Solve3D(const Correspondences& corrs, const int (&s)[3],
                              const DegeneracyOptions& d, SolverKind* kind) {
  Eigen::Vector3d pc[3], pm[3];
  Plane3 lc[3], lm[3];
  int np = 0, nl = 0;
  for (int k = 0; k < 3; ++k) {
    if (s[k] >= 0) {
      pc[np] = corrs.points[s[k]].p_in_camera;
      pm[np++] = corrs.points[s[k]].p_in_map;
    } else {
      lc[nl] = CameraPlane(corrs.planes[-s[k] - 1]);
      lm[nl++] = MapPlane(corrs.planes[-s[k] - 1]);
    }
  }
  switch (np) {
    case 3:
      *kind = SolverKind::k3Points;
      return Solve3Points(pc, pm, d);
    case 2: {
      *kind = SolverKind::k2Points1Plane;
      const Eigen::Vector3d c2[2] = {pc[0], pc[1]}, m2[2] = {pm[0], pm[1]};
      return Solve2Points1Plane(c2, m2, lc[0], lm[0], d);
    }
    case 1: {
      *kind = SolverKind::k1Point2Planes;
      const Plane3 c2[2] = {lc[0], lc[1]}, m2[2] = {lm[0], lm[1]};
      return Solve1Point2Planes(pc[0], pm[0], c2, m2, d);
    }
    default:
      *kind = SolverKind::k3Planes;
      return Solve3Planes(lc, lm, d);
  }
}

void DrawThree(Rng& rng, int n, int (&out)[3]) {
  out[0] = static_cast<int>(rng.UniformInt(n));
  do out[1] = static_cast<int>(rng.UniformInt(n));
  while (out[1] == out[0]);
  do out[2] = static_cast<int>(rng.UniformInt(n));
  while (out[2] == out[0] || out[2] == out[1]);
}

int RequiredIterations(double q, const RansacOptions& o) {
  if (q <= 0.0) return o.max_iterations;
  if (q >= 1.0) return o.min_iterations;
  const double n = std::log(1.0 - o.confidence) / std::log(1.0 - q);
  if (!std::isfinite(n) || n > o.max_iterations) return o.max_iterations;
  return std::max(o.min_iterations, static_cast<int>(std::ceil(n)));
}

}  // namespace

void RansacOptions::Check() const {
  JR_CHECK(min_sigma_m > 0.0, "RansacOptions.min_sigma_m must be > 0, got ", min_sigma_m);
  JR_CHECK(sigma_z_multiplier > 0.0, "RansacOptions.sigma_z_multiplier must be > 0, got ",
           sigma_z_multiplier);
  JR_CHECK(plane_max_angle_deg > 0.0 && plane_max_angle_deg < 90.0,
           "RansacOptions.plane_max_angle_deg must be in (0, 90), got ", plane_max_angle_deg);
  JR_CHECK(plane_max_offset_m > 0.0, "RansacOptions.plane_max_offset_m must be > 0, got ",
           plane_max_offset_m);
  JR_CHECK(min_matches >= 3, "RansacOptions.min_matches must be >= 3, got ", min_matches);
  JR_CHECK(min_inlier_ratio >= 0.0 && min_inlier_ratio <= 1.0,
           "RansacOptions.min_inlier_ratio must be in [0, 1], got ", min_inlier_ratio);
  JR_CHECK(min_inliers >= 3, "RansacOptions.min_inliers must be >= 3, got ", min_inliers);
  JR_CHECK(confidence > 0.0 && confidence < 1.0, "RansacOptions.confidence must be in (0, 1), got ",
           confidence);
  JR_CHECK(min_iterations >= 1, "RansacOptions.min_iterations must be >= 1, got ", min_iterations);
  JR_CHECK(max_iterations >= min_iterations,
           "RansacOptions.max_iterations must be >= min_iterations, got ", max_iterations);
  JR_CHECK(refine_rounds >= 0, "RansacOptions.refine_rounds must be >= 0, got ", refine_rounds);
  degeneracy.Check();
  refine.Check();
}

int CountMatchedMeasurements(const Correspondences& corrs) {
  std::vector<int> p, l;
  for (const auto& c : corrs.points) p.push_back(c.measurement);
  for (const auto& c : corrs.planes) l.push_back(c.measurement);
  std::sort(p.begin(), p.end());
  std::sort(l.begin(), l.end());
  return static_cast<int>((std::unique(p.begin(), p.end()) - p.begin()) +
                          (std::unique(l.begin(), l.end()) - l.begin()));
}

int ClassifyInliers(const Correspondences& corrs, const Rigid3& T, const RansacOptions& o,
                    std::vector<char>* point_inliers, std::vector<char>* plane_inliers,
                    double* cost) {
  const Eigen::Matrix3d R = T.R();
  const Eigen::Matrix3d Rt = R.transpose();
  const double cos_max = std::cos(o.plane_max_angle_deg * M_PI / 180.0);
  point_inliers->assign(corrs.points.size(), 0);
  plane_inliers->assign(corrs.planes.size(), 0);
  int count = 0;
  double sum = 0.0;
  // Each measurement keeps its best correspondence: owner[measurement] = correspondence index.
  auto classify = [&](auto&& error_of, size_t n, auto&& measurement_of, std::vector<char>* mask) {
    int max_m = -1;
    for (size_t i = 0; i < n; ++i) max_m = std::max(max_m, measurement_of(i));
    std::vector<int> owner(max_m + 1, -1);
    std::vector<double> best(max_m + 1, 1.0);
    for (size_t i = 0; i < n; ++i) {
      const int m = measurement_of(i);
      if (m < 0) continue;
      const double e = error_of(i);
      if (e < best[m]) {
        best[m] = e;
        owner[m] = static_cast<int>(i);
      }
    }
    for (int m = 0; m <= max_m; ++m)
      if (owner[m] >= 0) {
        (*mask)[owner[m]] = 1;
        ++count;
        sum += best[m];
      }
  };
  classify(
      [&](size_t i) {
        const auto& c = corrs.points[i];
        return PointError(c, c.has_depth ? PointThreshold(c.sigma_z, o) : 0.0, R, T.translation, Rt,
                          o);
      },
      corrs.points.size(), [&](size_t i) { return corrs.points[i].measurement; }, point_inliers);
  classify([&](size_t i) { return PlaneError(corrs.planes[i], R, T.translation, o, cos_max); },
           corrs.planes.size(), [&](size_t i) { return corrs.planes[i].measurement; },
           plane_inliers);
  if (cost) *cost = sum;
  return count;
}

RansacResult EstimatePoseRansac(const Correspondences& corrs, const RansacOptions& o,
                                uint64_t seed) {
  o.Check();
  Timer timer;
  RansacResult res;
  res.num_matched = CountMatchedMeasurements(corrs);
  if (res.num_matched < o.min_matches) {
    res.reason = "too few matches (" + std::to_string(res.num_matched) + " < " +
                 std::to_string(o.min_matches) + ")";
    return res;
  }
  Prepared prep;
  prep.cos_max = std::cos(o.plane_max_angle_deg * M_PI / 180.0);
  prep.thr3d.resize(corrs.points.size(), 0.0);
  for (size_t i = 0; i < corrs.points.size(); ++i) {
    const auto& c = corrs.points[i];
    if (c.has_depth) {
      prep.thr3d[i] = PointThreshold(c.sigma_z, o);
      prep.pool3d.push_back(static_cast<int>(i));
      ++prep.n3d;
    } else {
      ++prep.n2d;
    }
  }
  for (size_t i = 0; i < corrs.planes.size(); ++i) prep.pool3d.push_back(-static_cast<int>(i) - 1);
  const int n_points = static_cast<int>(corrs.points.size());
  const int n_pool = static_cast<int>(prep.pool3d.size());
  const bool p3p_possible = o.use_p3p && n_points >= 3 && prep.n2d > 0;
  double p3p_fraction = 0.0;
  if (n_pool < 3) {
    p3p_fraction = p3p_possible ? 1.0 : 0.0;
  } else if (p3p_possible) {
    p3p_fraction = static_cast<double>(prep.n2d) / n_points;
  }
  if (n_pool < 3 && p3p_fraction == 0.0) {
    res.reason = "not enough 3D correspondences for a minimal sample";
    return res;
  }

  Rng rng(seed);
  Score best;
  Rigid3 best_pose;
  SolverKind best_kind = SolverKind::kNone;
  int needed = o.max_iterations;
  int it = 0;
  int inconsistent = 0;  // samples rejected by the invariant check
  auto consider = [&](const Rigid3& T, SolverKind kind) {
    const Score s = Evaluate(corrs, prep, T, o);
    if (s.msac < best.msac) {
      best = s;
      best_pose = T;
      best_kind = kind;
      const double w3 = n_pool > 0 ? static_cast<double>(s.inliers3d_pool) / n_pool : 0.0;
      const double wp = n_points > 0 ? static_cast<double>(s.inlier_points) / n_points : 0.0;
      const double q = (1.0 - p3p_fraction) * w3 * w3 * w3 + p3p_fraction * wp * wp * wp;
      needed = RequiredIterations(q, o);
    }
  };
  for (; it < std::max(o.min_iterations, needed); ++it) {
    const bool p3p = p3p_fraction >= 1.0 || (p3p_fraction > 0.0 && rng.Uniform() < p3p_fraction);
    int s[3];
    if (p3p) {
      DrawThree(rng, n_points, s);
      const Eigen::Vector3d b[3] = {corrs.points[s[0]].bearing, corrs.points[s[1]].bearing,
                                    corrs.points[s[2]].bearing};
      const Eigen::Vector3d m[3] = {corrs.points[s[0]].p_in_map, corrs.points[s[1]].p_in_map,
                                    corrs.points[s[2]].p_in_map};
      for (const Rigid3& T : SolveP3P(b, m, o.degeneracy)) consider(T, SolverKind::kP3P);
    } else {
      int k[3];
      DrawThree(rng, n_pool, k);
      for (int j = 0; j < 3; ++j) s[j] = prep.pool3d[k[j]];
      if (o.check_sample_consistency && !SampleConsistent(corrs, prep, s, o)) {
        ++inconsistent;
        continue;
      }
      SolverKind kind;
      if (const auto T = Solve3D(corrs, s, o.degeneracy, &kind)) consider(*T, kind);
    }
  }
  res.iterations = it;
  res.ransac_ms = timer.ElapsedMs();
  if (best_kind == SolverKind::kNone) {
    res.reason = "no non-degenerate minimal sample (" + std::to_string(inconsistent) + " of " +
                 std::to_string(it) + " samples had inconsistent distances or angles)";
    return res;
  }
  res.solver = best_kind;
  Timer refine_timer;
  Rigid3 pose = best_pose;
  res.num_inliers =
      ClassifyInliers(corrs, pose, o, &res.point_inliers, &res.plane_inliers, &res.inlier_cost);
  for (int round = 0; round < o.refine_rounds && res.num_inliers >= 3; ++round) {
    const RefineResult ref =
        RefinePose(corrs, res.point_inliers, res.plane_inliers, pose, o.refine);
    if (!ref.success) break;
    std::vector<char> pi, li;
    const int n = ClassifyInliers(corrs, ref.map_from_camera, o, &pi, &li, &res.inlier_cost);
    pose = ref.map_from_camera;
    const bool same = pi == res.point_inliers && li == res.plane_inliers;
    res.point_inliers.swap(pi);
    res.plane_inliers.swap(li);
    res.num_inliers = n;
    if (same) break;
  }
  res.refine_ms = refine_timer.ElapsedMs();
  res.map_from_camera = pose;
  res.inlier_ratio = static_cast<double>(res.num_inliers) / res.num_matched;
  if (res.num_inliers < o.min_inliers) {
    res.reason = "too few inliers (" + std::to_string(res.num_inliers) + " < " +
                 std::to_string(o.min_inliers) + ")";
  } else if (res.inlier_ratio < o.min_inlier_ratio) {
    res.reason = "inlier ratio " + std::to_string(res.inlier_ratio) + " below " +
                 std::to_string(o.min_inlier_ratio);
  } else {
    res.success = true;
  }
  return res;
}

}  // namespace jr
