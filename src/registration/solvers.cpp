#include "registration/solvers.h"

#include <Eigen/SVD>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include "core/error.h"

namespace jr {
namespace {

double SinMin(const DegeneracyOptions& o) { return std::sin(o.min_plane_angle_deg * M_PI / 180.0); }

bool Collinear(const Eigen::Vector3d (&p)[3], const DegeneracyOptions& o) {
  const Eigen::Vector3d a = p[1] - p[0], b = p[2] - p[0], c = p[2] - p[1];
  const double longest2 = std::max({a.squaredNorm(), b.squaredNorm(), c.squaredNorm()});
  const double shortest2 = std::min({a.squaredNorm(), b.squaredNorm(), c.squaredNorm()});
  if (shortest2 < o.min_point_separation_m * o.min_point_separation_m) return true;
  return a.cross(b).norm() < o.min_triangle_ratio * longest2;
}

bool Parallel(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double sin_min) {
  return a.normalized().cross(b.normalized()).norm() < sin_min;
}

// Translation from points (t = p_map - R p_cam) and planes (n_map . t = d_cam - d_map).
std::optional<Eigen::Vector3d> SolveTranslation(const Eigen::Matrix3d& R, const Eigen::Vector3d* pc,
                                                const Eigen::Vector3d* pm, int n_points,
                                                const Plane3* lc, const Plane3* lm, int n_planes) {
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (int i = 0; i < n_points; ++i) {
    A += Eigen::Matrix3d::Identity();
    b += pm[i] - R * pc[i];
  }
  for (int i = 0; i < n_planes; ++i) {
    A += lm[i].normal * lm[i].normal.transpose();
    b += lm[i].normal * (lc[i].d - lm[i].d);
  }
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(A, Eigen::ComputeFullU | Eigen::ComputeFullV);
  if (svd.singularValues()(2) < 1e-9 * std::max(1.0, svd.singularValues()(0))) return std::nullopt;
  return svd.solve(b);
}

Eigen::Matrix3d RotationFromTwoDirections(const Eigen::Vector3d& a1c, const Eigen::Vector3d& a1m,
                                          const Eigen::Vector3d& a2c, const Eigen::Vector3d& a2m) {
  const Eigen::Vector3d u1c = a1c.normalized(), u1m = a1m.normalized();
  const Eigen::Vector3d u2c = a2c.normalized(), u2m = a2m.normalized();
  const Eigen::Vector3d u3c = u1c.cross(u2c).normalized(), u3m = u1m.cross(u2m).normalized();
  const Eigen::Matrix3d H = u1m * u1c.transpose() + u2m * u2c.transpose() + u3m * u3c.transpose();
  return RotationFromCovariance(H);
}

}  // namespace

const char* SolverName(SolverKind kind) {
  switch (kind) {
    case SolverKind::kNone:
      return "none";
    case SolverKind::k3Points:
      return "3_points";
    case SolverKind::k2Points1Plane:
      return "2_points_1_plane";
    case SolverKind::k1Point2Planes:
      return "1_point_2_planes";
    case SolverKind::k3Planes:
      return "3_planes";
    case SolverKind::kP3P:
      return "p3p";
  }
  return "unknown";
}

void DegeneracyOptions::Check() const {
  JR_CHECK(min_triangle_ratio >= 0.0, "DegeneracyOptions.min_triangle_ratio must be >= 0, got ",
           min_triangle_ratio);
  JR_CHECK(min_point_separation_m >= 0.0,
           "DegeneracyOptions.min_point_separation_m must be >= 0, got ", min_point_separation_m);
  JR_CHECK(min_plane_angle_deg >= 0.0 && min_plane_angle_deg < 90.0,
           "DegeneracyOptions.min_plane_angle_deg must be in [0, 90), got ", min_plane_angle_deg);
}

Eigen::Matrix3d RotationFromCovariance(const Eigen::Matrix3d& H) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0.0) D(2, 2) = -1.0;
  return svd.matrixU() * D * svd.matrixV().transpose();
}

std::optional<Rigid3> Solve3Points(const Eigen::Vector3d (&pc)[3], const Eigen::Vector3d (&pm)[3],
                                   const DegeneracyOptions& o) {
  if (Collinear(pc, o) || Collinear(pm, o)) return std::nullopt;
  const Eigen::Vector3d cc = (pc[0] + pc[1] + pc[2]) / 3.0, cm = (pm[0] + pm[1] + pm[2]) / 3.0;
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
  for (int i = 0; i < 3; ++i) H += (pm[i] - cm) * (pc[i] - cc).transpose();
  // With only three points the covariance has rank 2; adding the triangle normals pins the
  // reflection ambiguity without changing the exact solution.
  const Eigen::Vector3d nc = (pc[1] - pc[0]).cross(pc[2] - pc[0]);
  const Eigen::Vector3d nm = (pm[1] - pm[0]).cross(pm[2] - pm[0]);
  H += (nm.normalized() * nc.normalized().transpose()) * std::sqrt(H.squaredNorm() / 3.0);
  const Eigen::Matrix3d R = RotationFromCovariance(H);
  return Rigid3(R, cm - R * cc);
}

std::optional<Rigid3> Solve2Points1Plane(const Eigen::Vector3d (&pc)[2],
                                         const Eigen::Vector3d (&pm)[2], const Plane3& lc,
                                         const Plane3& lm, const DegeneracyOptions& o) {
  const Eigen::Vector3d dc = pc[1] - pc[0], dm = pm[1] - pm[0];
  if (dc.norm() < o.min_point_separation_m || dm.norm() < o.min_point_separation_m)
    return std::nullopt;
  const double s = SinMin(o);
  if (Parallel(dc, lc.normal, s) || Parallel(dm, lm.normal, s)) return std::nullopt;
  const Eigen::Matrix3d R = RotationFromTwoDirections(lc.normal, lm.normal, dc, dm);
  const auto t = SolveTranslation(R, pc, pm, 2, &lc, &lm, 1);
  if (!t) return std::nullopt;
  return Rigid3(R, *t);
}

std::optional<Rigid3> Solve1Point2Planes(const Eigen::Vector3d& pc, const Eigen::Vector3d& pm,
                                         const Plane3 (&lc)[2], const Plane3 (&lm)[2],
                                         const DegeneracyOptions& o) {
  const double s = SinMin(o);
  if (Parallel(lc[0].normal, lc[1].normal, s) || Parallel(lm[0].normal, lm[1].normal, s))
    return std::nullopt;
  const Eigen::Matrix3d R =
      RotationFromTwoDirections(lc[0].normal, lm[0].normal, lc[1].normal, lm[1].normal);
  const auto t = SolveTranslation(R, &pc, &pm, 1, lc, lm, 2);
  if (!t) return std::nullopt;
  return Rigid3(R, *t);
}

std::optional<Rigid3> Solve3Planes(const Plane3 (&lc)[3], const Plane3 (&lm)[3],
                                   const DegeneracyOptions& o) {
  const double s = SinMin(o);
  for (int i = 0; i < 3; ++i)
    for (int j = i + 1; j < 3; ++j)
      if (Parallel(lc[i].normal, lc[j].normal, s) || Parallel(lm[i].normal, lm[j].normal, s))
        return std::nullopt;
  // Normals close to one plane (e.g. three walls around a vertical axis) leave the translation
  // along their common perpendicular free.
  auto det = [](const Plane3(&l)[3]) {
    Eigen::Matrix3d N;
    for (int i = 0; i < 3; ++i) N.col(i) = l[i].normal.normalized();
    return std::abs(N.determinant());
  };
  if (det(lc) < s || det(lm) < s) return std::nullopt;
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
  for (int i = 0; i < 3; ++i) H += lm[i].normal * lc[i].normal.transpose();
  const Eigen::Matrix3d R = RotationFromCovariance(H);
  const auto t = SolveTranslation(R, nullptr, nullptr, 0, lc, lm, 3);
  if (!t) return std::nullopt;
  return Rigid3(R, *t);
}

std::vector<Rigid3> SolveP3P(const Eigen::Vector3d (&bearings)[3], const Eigen::Vector3d (&pm)[3],
                             const DegeneracyOptions& o) {
  std::vector<Rigid3> out;
  if (Collinear(pm, o)) return out;
  for (const auto& b : bearings)
    if (!(b.z() > 1e-9)) return out;  // the normalised-coordinate interface needs z > 0
  std::vector<cv::Point3d> object(3);
  std::vector<cv::Point2d> image(3);
  for (int i = 0; i < 3; ++i) {
    object[i] = {pm[i].x(), pm[i].y(), pm[i].z()};
    image[i] = {bearings[i].x() / bearings[i].z(), bearings[i].y() / bearings[i].z()};
  }
  std::vector<cv::Mat> rvecs, tvecs;
  const cv::Matx33d K = cv::Matx33d::eye();
  int n = 0;
  try {
    n = cv::solveP3P(object, image, K, cv::noArray(), rvecs, tvecs, cv::SOLVEPNP_P3P);
  } catch (const cv::Exception&) {
    return out;
  }
  for (int i = 0; i < n; ++i) {
    cv::Mat Rcv;
    cv::Rodrigues(rvecs[i], Rcv);
    Eigen::Matrix3d R;
    Eigen::Vector3d t;
    cv::cv2eigen(Rcv, R);
    cv::cv2eigen(tvecs[i], t);
    if (!R.allFinite() || !t.allFinite()) continue;
    out.push_back(Rigid3(R, t).Inverse());  // OpenCV returns camera_from_map
  }
  return out;
}

}  // namespace jr
