#pragma once
// Hybrid RANSAC over point and plane correspondences (paper, eq. 1-4; pinpoint SLAM's inlier
// tests). Samples of three are drawn from the 3D points and planes together, so the sample's
// make-up picks the minimal solver (3 points, 2 points + 1 plane, 1 point + 2 planes, 3 planes);
// when 2D points dominate the point matches, P3P samples over all points are interleaved. The
// iteration count adapts to the best inlier ratio for that mixture. Inlier tests:
//   3D point: |T p_cam - p_map| < sigma,   sigma = max(min_sigma_m, k sigma_Z(Z_measured))
//   2D point: distance of the landmark from the viewing ray < sigma(Z of the landmark)
//   plane:    angle(R n_cam, n_map) < max_angle and |d_cam - n_map.t - d_map| < max_offset
#include <cstdint>
#include <string>
#include <vector>

#include "geometry/rigid3.h"
#include "registration/correspondences.h"
#include "registration/refine.h"
#include "registration/solvers.h"

namespace jr {

struct RansacOptions {
  double min_sigma_m = 0.01;         // paper: sigma = max(1 cm, 3 sigma_Z), > 0
  double sigma_z_multiplier = 3.0;   // k in the point threshold, > 0
  double plane_max_angle_deg = 5.0;  // plane inlier angle, (0, 90)
  double plane_max_offset_m = 0.05;  // plane inlier offset, > 0
  int min_matches = 10;              // fewer matched measurements: failure without RANSAC (paper)
  double min_inlier_ratio = 0.4;     // inlier measurements / matched measurements (paper), [0, 1]
  int min_inliers = 6;               // absolute floor on inlier measurements, >= 3
  double confidence = 0.99;          // adaptive stopping confidence, (0, 1)
  int min_iterations = 10;           // >= 1
  int max_iterations = 5000;         // >= min_iterations
  bool use_p3p = true;               // allow P3P samples when 2D points are present
  bool check_sample_consistency = true;  // reject samples whose pairwise distances/angles disagree
  int refine_rounds = 2;                 // refine, re-classify inliers, repeat; 0 = no refinement
  DegeneracyOptions degeneracy;
  RefineOptions refine;
  void Check() const;
};

struct RansacResult {
  bool success = false;
  std::string reason;  // empty on success
  Rigid3 map_from_camera;
  SolverKind solver = SolverKind::kNone;  // minimal solver of the winning hypothesis
  int iterations = 0;
  int num_matched = 0;  // distinct matched measurements (points + planes)
  int num_inliers = 0;  // distinct inlier measurements
  double inlier_ratio = 0.0;
  std::vector<char> point_inliers;  // per correspondence; at most one per measurement
  std::vector<char> plane_inliers;
  // Sum over the inlier measurements of their squared error over the squared inlier threshold
  // (each in [0, 1)): among poses with the same inliers, the lower fits them better.
  double inlier_cost = 0.0;
  double ransac_ms = 0.0, refine_ms = 0.0;
};

RansacResult EstimatePoseRansac(const Correspondences& corrs, const RansacOptions& options,
                                uint64_t seed);

// Inlier classification of all correspondences under a pose (each measurement keeps only its
// best-fitting correspondence). Returns the number of distinct inlier measurements; `cost`, when
// given, receives their summed normalised error (RansacResult::inlier_cost).
int ClassifyInliers(const Correspondences& corrs, const Rigid3& map_from_camera,
                    const RansacOptions& options, std::vector<char>* point_inliers,
                    std::vector<char>* plane_inliers, double* cost = nullptr);

// Distinct measurements among the correspondences (the denominator of the inlier ratio).
int CountMatchedMeasurements(const Correspondences& corrs);

}  // namespace jr
