#include "geometry/align.h"

#include <Eigen/SVD>

namespace jr {

Alignment AlignUmeyama(const std::vector<Eigen::Vector3d>& a, const std::vector<Eigen::Vector3d>& b,
                       bool with_scale) {
  Alignment out;
  const size_t n = a.size();
  if (n != b.size() || n < 3) return out;
  Eigen::Vector3d ma = Eigen::Vector3d::Zero(), mb = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < n; ++i) {
    ma += a[i];
    mb += b[i];
  }
  ma /= static_cast<double>(n);
  mb /= static_cast<double>(n);
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  double var_a = 0.0;
  for (size_t i = 0; i < n; ++i) {
    cov += (b[i] - mb) * (a[i] - ma).transpose();
    var_a += (a[i] - ma).squaredNorm();
  }
  cov /= static_cast<double>(n);
  var_a /= static_cast<double>(n);
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(cov, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Vector3d sv = svd.singularValues();
  if (sv(1) < 1e-12 * std::max(1.0, sv(0))) return out;  // collinear or coincident
  Eigen::Matrix3d S = Eigen::Matrix3d::Identity();
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0) S(2, 2) = -1;
  const Eigen::Matrix3d R = svd.matrixU() * S * svd.matrixV().transpose();
  double s = 1.0;
  if (with_scale) {
    if (var_a <= 0) return out;
    s = (sv.asDiagonal() * S).trace() / var_a;
  }
  out.scale = s;
  out.b_from_a = Rigid3(R, mb - s * R * ma);
  out.success = true;
  return out;
}

}  // namespace jr
