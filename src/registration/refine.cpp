#include "registration/refine.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cmath>

#include "core/error.h"

namespace jr {
namespace {

Eigen::Matrix3d Skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

double HuberWeight(double norm, double k) { return (k <= 0.0 || norm <= k) ? 1.0 : k / norm; }
double HuberCost(double norm, double k) {
  return (k <= 0.0 || norm <= k) ? 0.5 * norm * norm : k * (norm - 0.5 * k);
}

struct Normal {
  Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> g = Eigen::Matrix<double, 6, 1>::Zero();
  double cost = 0.0;
  int blocks = 0;
};

template <int N>
void Accumulate(const Eigen::Matrix<double, N, 1>& r, const Eigen::Matrix<double, N, 6>* J,
                double huber, Normal* ne) {
  const double n = r.norm();
  ne->cost += HuberCost(n, huber);
  ++ne->blocks;
  if (!J) return;
  const double w = HuberWeight(n, huber);
  ne->H.noalias() += w * J->transpose() * *J;
  ne->g.noalias() += w * J->transpose() * r;
}

Normal Evaluate(const Correspondences& corrs, const std::vector<char>& pm,
                const std::vector<char>& lm, const Rigid3& T, const RefineOptions& o, bool jac) {
  Normal ne;
  for (size_t i = 0; i < corrs.points.size(); ++i) {
    if (!pm.empty() && !pm[i]) continue;
    const PointCorrespondence& c = corrs.points[i];
    if (c.has_depth) {
      Eigen::Vector3d r;
      Eigen::Matrix<double, 3, 6> J;
      if (PointResidual3D(c, T, o, &r, jac ? &J : nullptr))
        Accumulate<3>(r, jac ? &J : nullptr, o.huber, &ne);
    } else {
      Eigen::Vector2d r;
      Eigen::Matrix<double, 2, 6> J;
      if (PointResidual2D(c, corrs.camera, T, o, &r, jac ? &J : nullptr))
        Accumulate<2>(r, jac ? &J : nullptr, o.huber, &ne);
    }
  }
  for (size_t i = 0; i < corrs.planes.size(); ++i) {
    if (!lm.empty() && !lm[i]) continue;
    Eigen::Vector4d r;
    Eigen::Matrix<double, 4, 6> J;
    if (PlaneResidual(corrs.planes[i], T, o, &r, jac ? &J : nullptr))
      Accumulate<4>(r, jac ? &J : nullptr, o.huber, &ne);
  }
  return ne;
}

}  // namespace

void RefineOptions::Check() const {
  JR_CHECK(max_iterations >= 0, "RefineOptions.max_iterations must be >= 0, got ", max_iterations);
  JR_CHECK(min_point_sigma_m > 0.0, "RefineOptions.min_point_sigma_m must be > 0, got ",
           min_point_sigma_m);
  JR_CHECK(pixel_sigma > 0.0, "RefineOptions.pixel_sigma must be > 0, got ", pixel_sigma);
  JR_CHECK(normal_sigma > 0.0, "RefineOptions.normal_sigma must be > 0, got ", normal_sigma);
  JR_CHECK(offset_sigma_m > 0.0, "RefineOptions.offset_sigma_m must be > 0, got ", offset_sigma_m);
  JR_CHECK(huber >= 0.0, "RefineOptions.huber must be >= 0, got ", huber);
  JR_CHECK(min_depth_m > 0.0, "RefineOptions.min_depth_m must be > 0, got ", min_depth_m);
}

Rigid3 Perturb(const Rigid3& T, const Eigen::Matrix<double, 6, 1>& delta) {
  const Eigen::Vector3d w = delta.head<3>();
  const double angle = w.norm();
  const Eigen::Quaterniond dq = angle > 0.0
                                    ? Eigen::Quaterniond(Eigen::AngleAxisd(angle, w / angle))
                                    : Eigen::Quaterniond::Identity();
  return Rigid3(dq * T.rotation, T.translation + delta.tail<3>());
}

bool PointResidual3D(const PointCorrespondence& c, const Rigid3& T, const RefineOptions& o,
                     Eigen::Vector3d* r, Eigen::Matrix<double, 3, 6>* J) {
  const double s = std::max(c.sigma_z, o.min_point_sigma_m);
  const Eigen::Vector3d q = T.rotation * c.p_in_camera;
  *r = (q + T.translation - c.p_in_map) / s;
  if (J) {
    J->leftCols<3>() = -Skew(q) / s;
    J->rightCols<3>() = Eigen::Matrix3d::Identity() / s;
  }
  return true;
}

bool PointResidual2D(const PointCorrespondence& c, const Intrinsics& K, const Rigid3& T,
                     const RefineOptions& o, Eigen::Vector2d* r, Eigen::Matrix<double, 2, 6>* J) {
  const Eigen::Matrix3d Rt = T.R().transpose();
  const Eigen::Vector3d a = c.p_in_map - T.translation;
  const Eigen::Vector3d p = Rt * a;  // landmark in the camera frame
  if (p.z() < o.min_depth_m) return false;
  const double iz = 1.0 / p.z();
  *r = Eigen::Vector2d(K.fx * p.x() * iz + K.cx - c.uv.x(), K.fy * p.y() * iz + K.cy - c.uv.y()) /
       o.pixel_sigma;
  if (J) {
    Eigen::Matrix<double, 2, 3> dproj;
    dproj << K.fx * iz, 0.0, -K.fx * p.x() * iz * iz, 0.0, K.fy * iz, -K.fy * p.y() * iz * iz;
    // p' = R^T Exp(-omega) (a - v): dp/domega = R^T [a]x, dp/dv = -R^T.
    J->leftCols<3>() = dproj * Rt * Skew(a) / o.pixel_sigma;
    J->rightCols<3>() = -dproj * Rt / o.pixel_sigma;
  }
  return true;
}

bool PlaneResidual(const PlaneCorrespondence& c, const Rigid3& T, const RefineOptions& o,
                   Eigen::Vector4d* r, Eigen::Matrix<double, 4, 6>* J) {
  const Eigen::Vector3d m = T.rotation * c.normal_in_camera;
  r->head<3>() = (m - c.normal_in_map) / o.normal_sigma;
  (*r)(3) = (c.d_in_camera - m.dot(T.translation) - c.d_in_map) / o.offset_sigma_m;
  if (J) {
    J->block<3, 3>(0, 0) = -Skew(m) / o.normal_sigma;
    J->block<3, 3>(0, 3).setZero();
    J->block<1, 3>(3, 0) = (T.translation.transpose() * Skew(m)) / o.offset_sigma_m;
    J->block<1, 3>(3, 3) = -m.transpose() / o.offset_sigma_m;
  }
  return true;
}

RefineResult RefinePose(const Correspondences& corrs, const std::vector<char>& point_mask,
                        const std::vector<char>& plane_mask, const Rigid3& initial,
                        const RefineOptions& o) {
  o.Check();
  RefineResult res;
  res.map_from_camera = initial;
  Normal ne = Evaluate(corrs, point_mask, plane_mask, initial, o, true);
  res.initial_cost = res.final_cost = ne.cost;
  if (ne.blocks == 0) return res;
  double lambda = 1e-4;
  Rigid3 T = initial;
  for (int it = 0; it < o.max_iterations; ++it) {
    res.iterations = it + 1;
    Eigen::Matrix<double, 6, 6> A = ne.H;
    A.diagonal() += lambda * ne.H.diagonal().cwiseMax(1e-12);
    Eigen::LDLT<Eigen::Matrix<double, 6, 6>> ldlt(A);
    if (ldlt.info() != Eigen::Success) break;
    const Eigen::Matrix<double, 6, 1> delta = ldlt.solve(-ne.g);
    if (!delta.allFinite()) break;
    const Rigid3 candidate = Perturb(T, delta);
    Normal nc = Evaluate(corrs, point_mask, plane_mask, candidate, o, true);
    if (nc.cost <= ne.cost) {
      const double gain = ne.cost - nc.cost;
      T = candidate;
      ne = nc;
      lambda = std::max(lambda / 10.0, 1e-10);
      if (gain <= 1e-12 * std::max(1.0, ne.cost) || delta.norm() < 1e-12) break;
    } else {
      lambda *= 10.0;
      if (lambda > 1e8) break;
    }
  }
  // A rank-deficient problem (e.g. a single plane) must not report a refined pose.
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eig(ne.H);
  res.success = eig.eigenvalues()(0) > 1e-9 * std::max(1.0, eig.eigenvalues()(5));
  res.map_from_camera = T;
  res.final_cost = ne.cost;
  return res;
}

}  // namespace jr
