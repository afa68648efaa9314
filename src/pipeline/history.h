#pragma once
// Where a detected object stood before it moved (Pipeline::ObjectHistories): the refit at the end
// of the run of the motion its detection found, to the static landmarks at its old place.
#include <Eigen/Core>
#include <cstdint>
#include <opencv2/core/mat.hpp>
#include <optional>
#include <vector>

#include "geometry/rigid3.h"
#include "mapping/map.h"

namespace jr {

// A static point landmark at an object's place before it moved: its position in the static map,
// its descriptor, its id there and the frame it was made in.
struct HistoryPoint {
  Eigen::Vector3d p_in_static;
  cv::Mat descriptor;
  LandmarkId id = -1;
  int first_frame = -1;
};

// The detection's evidence of the motion: the static-outlier matches that shared it, as the
// measurement in the object map's frame and the static landmark it matched (where it was made).
struct MotionEvidence {
  std::vector<Eigen::Vector3d> in_objectmap, in_static;
};

// The fewest evidence pairs the guard below is applied with (a rigid motion's minimum): one or
// two pairs, which a non-robust group motion can leave, would let a single noisy pair reject a
// refit that many more pairs support.
constexpr int kMinGuardEvidence = 3;

// How many pairs of `e` static_from_objectmap maps within `tol` of each other.
int PairsFitting(const Rigid3& static_from_objectmap, const MotionEvidence& e, double tol);

struct HistoryRefitOptions {
  double tol = 0.03;    // m: a pair fits within tol (RANSAC, the guard), the final inliers tol / 2
  int min_inliers = 6;  // fewer final inliers keep the detection's motion
  int samples = 500;    // 3-pair RANSAC samples
  uint64_t seed = 0;
};

struct HistoryRefit {
  std::optional<Rigid3> static_from_objectmap;  // nullopt: keep the detection's motion
  std::vector<int> inliers;                     // indices into the history of the fitting pairs
  int pairs = 0;                                // descriptor pairs of history and object map
  // The detection's evidence pairs, and how many of them the refit fits within tol (counted only
  // when the refit has min_inliers). With at least kMinGuardEvidence pairs, a refit that fits no
  // more than half of them is rejected (a repeated texture or a symmetric object can give a fit
  // with more pairs elsewhere near the old place than at it).
  int evidence = 0, evidence_fitting = 0;
  bool rejected = false;
};

// Refits static_from_objectmap: each history point is matched to the object map's point
// landmarks by descriptor (mutual nearest neighbours passing the 0.8 ratio test); the fit with
// the most pairs within tol, among `prior` (the detection's motion) and opts.samples fits of 3
// random pairs, is refined by least squares on its inliers (twice at tol, then at tol / 2). Kept
// when at least opts.min_inliers pairs fit within tol / 2 and more than half of `evidence` fits
// within tol (when it has at least kMinGuardEvidence pairs; else unguarded). `evidence` must have
// as many in_objectmap as in_static points. Deterministic for a given opts.seed.
HistoryRefit RefitBeforeMotion(const std::vector<HistoryPoint>& history, const Map& object_map,
                               const MotionEvidence& evidence, const Rigid3& prior,
                               const HistoryRefitOptions& opts);

}  // namespace jr
