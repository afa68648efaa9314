#pragma once
// Minimal pose solvers for map_from_camera (point-plane SLAM, Taguchi et al. ICRA 2013): three
// primitives among 3D points and planes fix a rigid pose; P3P (via OpenCV) handles points without
// depth. Every solver rejects degenerate samples by returning no solution. Rotation is estimated
// first from direction correspondences (plane normals, point differences), then translation by
// linear least squares from the points (3 equations each) and the planes (1 equation each:
// n_map . t = d_cam - d_map).
#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <vector>

#include "geometry/rigid3.h"

namespace jr {

enum class SolverKind : uint8_t { kNone, k3Points, k2Points1Plane, k1Point2Planes, k3Planes, kP3P };
const char* SolverName(SolverKind kind);

struct DegeneracyOptions {
  double min_triangle_ratio = 0.02;  // 2 * triangle area / longest side^2 (~ height/length)
  double min_point_separation_m = 1e-3;
  double min_plane_angle_deg = 10.0;  // between plane normals, and point difference vs normal
  void Check() const;
};

struct Plane3 {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  // unit
  double d = 0.0;                                     // n.x + d = 0
};

// map = map_from_camera * camera for each input pair.
std::optional<Rigid3> Solve3Points(const Eigen::Vector3d (&p_in_camera)[3],
                                   const Eigen::Vector3d (&p_in_map)[3],
                                   const DegeneracyOptions& options);
std::optional<Rigid3> Solve2Points1Plane(const Eigen::Vector3d (&p_in_camera)[2],
                                         const Eigen::Vector3d (&p_in_map)[2],
                                         const Plane3& plane_in_camera, const Plane3& plane_in_map,
                                         const DegeneracyOptions& options);
std::optional<Rigid3> Solve1Point2Planes(const Eigen::Vector3d& p_in_camera,
                                         const Eigen::Vector3d& p_in_map,
                                         const Plane3 (&planes_in_camera)[2],
                                         const Plane3 (&planes_in_map)[2],
                                         const DegeneracyOptions& options);
std::optional<Rigid3> Solve3Planes(const Plane3 (&planes_in_camera)[3],
                                   const Plane3 (&planes_in_map)[3],
                                   const DegeneracyOptions& options);
// bearings: unit (or any positive-scale) viewing rays in the camera frame; up to 4 solutions.
std::vector<Rigid3> SolveP3P(const Eigen::Vector3d (&bearings)[3],
                             const Eigen::Vector3d (&p_in_map)[3],
                             const DegeneracyOptions& options);

// Rotation R minimising sum w_i |b_i - R a_i|^2 for directions (Kabsch without centring), given
// H = sum w_i b_i a_i^T. Always a proper rotation.
Eigen::Matrix3d RotationFromCovariance(const Eigen::Matrix3d& H);

}  // namespace jr
