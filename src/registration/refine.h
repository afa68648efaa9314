#pragma once
// Non-linear refinement of map_from_camera over inlier correspondences (paper eq. 1 and 3 solved
// to the optimum after RANSAC): 3D point distances weighted by sigma_Z, reprojection errors of 2D
// points, plane residuals. A small Levenberg-Marquardt with analytic Jacobians and Huber IRLS:
// six unknowns and at most a few thousand residuals, so it beats building a Ceres problem.
//
// Perturbation used by the Jacobians (delta = [omega, v]): R <- Exp(omega) R, t <- t + v.
#include <Eigen/Core>
#include <vector>

#include "geometry/rigid3.h"
#include "registration/correspondences.h"

namespace jr {

struct RefineOptions {
  int max_iterations = 15;           // LM iterations, >= 0 (0: no refinement)
  double min_point_sigma_m = 0.002;  // floor on sigma_Z for 3D point weights, > 0
  double pixel_sigma = 1.0;          // px, std of 2D keypoints, > 0
  double normal_sigma = 0.01;        // std of plane normal components, > 0
  double offset_sigma_m = 0.01;      // std of plane offsets, > 0
  double huber = 3.0;                // Huber threshold in units of sigma, 0 = plain least squares
  double min_depth_m = 1e-3;         // 2D residuals of landmarks closer than this are skipped
  void Check() const;
};

struct RefineResult {
  bool success =
      false;  // false when there was nothing to refine or the normal equations are singular
  Rigid3 map_from_camera;
  double initial_cost = 0.0, final_cost = 0.0;  // 0.5 * sum of robustified squared residuals
  int iterations = 0;
};

// Refines over the correspondences whose mask entry is non-zero (empty mask = all).
RefineResult RefinePose(const Correspondences& corrs, const std::vector<char>& point_mask,
                        const std::vector<char>& plane_mask, const Rigid3& initial_map_from_camera,
                        const RefineOptions& options);

// Whitened residuals and their Jacobians with respect to the perturbation above (exposed for the
// gradient checks). Return false when the residual is undefined (landmark behind the camera).
bool PointResidual3D(const PointCorrespondence& c, const Rigid3& map_from_camera,
                     const RefineOptions& options, Eigen::Vector3d* r,
                     Eigen::Matrix<double, 3, 6>* J);
bool PointResidual2D(const PointCorrespondence& c, const Intrinsics& camera,
                     const Rigid3& map_from_camera, const RefineOptions& options,
                     Eigen::Vector2d* r, Eigen::Matrix<double, 2, 6>* J);
bool PlaneResidual(const PlaneCorrespondence& c, const Rigid3& map_from_camera,
                   const RefineOptions& options, Eigen::Vector4d* r,
                   Eigen::Matrix<double, 4, 6>* J);

// Applies the perturbation delta = [omega, v] to a pose.
Rigid3 Perturb(const Rigid3& map_from_camera, const Eigen::Matrix<double, 6, 1>& delta);

}  // namespace jr
