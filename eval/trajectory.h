#pragma once
// Camera trajectory metrics (docs/run-folder.md, "Camera metrics"): absolute trajectory error after
// alignment and relative pose error, as defined by the TUM RGB-D benchmark (Sturm et al. 2012,
// evaluate_ate.py / evaluate_rpe.py): ATE = RMSE of translational differences after a rigid
// Horn/Umeyama alignment of the estimated positions onto the ground-truth positions; RPE compares
// relative motions inverse(gt_i) gt_j against inverse(est_i) est_j.
#include <string>
#include <vector>

#include "eval/stats.h"
#include "geometry/rigid3.h"
#include "io/tum.h"

namespace jr::eval {

enum class AlignmentMode { kSe3, kSim3, kOrigin, kNone };
AlignmentMode ParseAlignmentMode(
    const std::string& s);  // "se3"|"sim3"|"origin"|"none", else throws
const char* AlignmentModeName(AlignmentMode m);

// One estimated pose with the ground truth it is compared with.
struct PosePair {
  int frame = -1;          // sequence frame index (-1 if unknown)
  double timestamp = 0.0;  // s, of the estimate
  Rigid3 world_from_camera_gt;
  Rigid3 world_from_camera_est;
};

// gt_from_est similarity: p_gt = scale * R * p_est + t.
struct TrajectoryAlignment {
  bool success = false;
  std::string reason;
  AlignmentMode mode = AlignmentMode::kSe3;
  Rigid3 gt_from_est;
  double scale = 1.0;
  Eigen::Vector3d Apply(const Eigen::Vector3d& p_est) const {
    return gt_from_est.rotation * (scale * p_est) + gt_from_est.translation;
  }
  Json ToJson() const;  // {"mode", "gt_from_run" (4x4 row-major, scale folded in), "scale"}
};

// Horn/Umeyama on positions (est -> gt). Unlike geometry/align.h it accepts degenerate sets (one
// point, two points, a straight line), where the minimiser is not unique but the residual is, so
// ATE stays defined for a camera moving on a line, as in evaluate_ate.py.
TrajectoryAlignment AlignPositions(const std::vector<Eigen::Vector3d>& est,
                                   const std::vector<Eigen::Vector3d>& gt, bool with_scale);

TrajectoryAlignment AlignTrajectory(const std::vector<PosePair>& pairs, AlignmentMode mode);

struct AteResult {
  bool success = false;
  std::string reason;
  TrajectoryAlignment alignment;
  ErrorStats stats;              // metres
  std::vector<double> errors_m;  // per pair, same order
};
AteResult ComputeAte(const std::vector<PosePair>& pairs, AlignmentMode mode);

struct RpeResult {
  bool success = false;
  std::string reason;
  int delta_frames = 1;
  ErrorStats trans_m;           // translational error of the relative motion, metres
  ErrorStats rot_deg;           // rotation angle of the relative-motion error, degrees
  std::vector<int> from_frame;  // per relative pair
  std::vector<double> trans_errors_m, rot_errors_deg;
};
// Pairs (i, j) with frame_j - frame_i == delta_frames (pairs must carry frame indices, sorted).
// `scale` multiplies the estimated relative translation (the sim3 scale; 1 otherwise).
RpeResult ComputeRpe(const std::vector<PosePair>& pairs, int delta_frames, double scale = 1.0);

// Matches an estimated trajectory against a ground-truth trajectory by timestamps, one-to-one
// within max_dt (TUM associate.py), as evaluate_ate.py does; frame indices stay -1.
std::vector<PosePair> AssociateTrajectories(const std::vector<StampedPose>& gt,
                                            const std::vector<StampedPose>& est, double max_dt);

}  // namespace jr::eval
