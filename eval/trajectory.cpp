#include "eval/trajectory.h"

#include <Eigen/SVD>
#include <cmath>

#include "core/error.h"

namespace jr::eval {

AlignmentMode ParseAlignmentMode(const std::string& s) {
  if (s == "se3") return AlignmentMode::kSe3;
  if (s == "sim3") return AlignmentMode::kSim3;
  if (s == "origin") return AlignmentMode::kOrigin;
  if (s == "none") return AlignmentMode::kNone;
  throw Error("alignment: expected se3, sim3, origin or none, got '" + s + "'");
}

const char* AlignmentModeName(AlignmentMode m) {
  switch (m) {
    case AlignmentMode::kSe3:
      return "se3";
    case AlignmentMode::kSim3:
      return "sim3";
    case AlignmentMode::kOrigin:
      return "origin";
    case AlignmentMode::kNone:
      return "none";
  }
  return "?";
}

Json TrajectoryAlignment::ToJson() const {
  Eigen::Matrix4d m = gt_from_est.Matrix();
  m.topLeftCorner<3, 3>() *= scale;
  Json rows = Json::array();
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) rows.push_back(m(r, c));
  }
  return {{"mode", AlignmentModeName(mode)}, {"gt_from_run", rows}, {"scale", scale}};
}

TrajectoryAlignment AlignPositions(const std::vector<Eigen::Vector3d>& est,
                                   const std::vector<Eigen::Vector3d>& gt, bool with_scale) {
  TrajectoryAlignment out;
  out.mode = with_scale ? AlignmentMode::kSim3 : AlignmentMode::kSe3;
  const size_t n = est.size();
  if (n == 0 || n != gt.size()) {
    out.reason = "no matched poses to align";
    return out;
  }
  Eigen::Vector3d me = Eigen::Vector3d::Zero(), mg = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < n; ++i) {
    me += est[i];
    mg += gt[i];
  }
  me /= static_cast<double>(n);
  mg /= static_cast<double>(n);
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  double var_e = 0.0;
  for (size_t i = 0; i < n; ++i) {
    cov += (gt[i] - mg) * (est[i] - me).transpose();
    var_e += (est[i] - me).squaredNorm();
  }
  // A single point or coincident points: any rotation fits, identity is the natural choice.
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  double s = 1.0;
  if (cov.norm() > 0.0) {
    Eigen::JacobiSVD<Eigen::Matrix3d> svd(cov, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Matrix3d S = Eigen::Matrix3d::Identity();
    if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0) S(2, 2) = -1;
    R = svd.matrixU() * S * svd.matrixV().transpose();
    if (with_scale) {
      if (var_e <= 0.0) {
        out.reason = "sim3 alignment needs estimated positions that are not all equal";
        return out;
      }
      s = (svd.singularValues().asDiagonal() * S).trace() / var_e;
    }
  } else if (with_scale) {
    out.reason = "sim3 alignment needs estimated positions that are not all equal";
    return out;
  }
  out.scale = s;
  out.gt_from_est = Rigid3(R, mg - s * R * me);
  out.success = true;
  return out;
}

TrajectoryAlignment AlignTrajectory(const std::vector<PosePair>& pairs, AlignmentMode mode) {
  TrajectoryAlignment out;
  out.mode = mode;
  if (pairs.empty()) {
    out.reason = "no matched poses to align";
    return out;
  }
  switch (mode) {
    case AlignmentMode::kNone:
      out.success = true;
      return out;
    case AlignmentMode::kOrigin:
      // The estimate's first pose is put onto the ground truth's first pose.
      out.gt_from_est =
          pairs.front().world_from_camera_gt * pairs.front().world_from_camera_est.Inverse();
      out.success = true;
      return out;
    case AlignmentMode::kSe3:
    case AlignmentMode::kSim3: {
      std::vector<Eigen::Vector3d> est, gt;
      est.reserve(pairs.size());
      gt.reserve(pairs.size());
      for (const auto& p : pairs) {
        est.push_back(p.world_from_camera_est.translation);
        gt.push_back(p.world_from_camera_gt.translation);
      }
      TrajectoryAlignment a = AlignPositions(est, gt, mode == AlignmentMode::kSim3);
      a.mode = mode;
      return a;
    }
  }
  return out;
}

AteResult ComputeAte(const std::vector<PosePair>& pairs, AlignmentMode mode) {
  AteResult r;
  r.alignment = AlignTrajectory(pairs, mode);
  if (!r.alignment.success) {
    r.reason = r.alignment.reason;
    return r;
  }
  r.errors_m.reserve(pairs.size());
  for (const auto& p : pairs) {
    r.errors_m.push_back((r.alignment.Apply(p.world_from_camera_est.translation) -
                          p.world_from_camera_gt.translation)
                             .norm());
  }
  r.stats = ComputeStats(r.errors_m);
  r.success = true;
  return r;
}

RpeResult ComputeRpe(const std::vector<PosePair>& pairs, int delta_frames, double scale) {
  RpeResult r;
  r.delta_frames = delta_frames;
  if (delta_frames < 1) {
    r.reason = "RPE delta must be at least one frame";
    return r;
  }
  // pairs are sorted by frame; a two-pointer walk finds the partner delta frames later.
  size_t j = 0;
  for (size_t i = 0; i < pairs.size(); ++i) {
    const int want = pairs[i].frame + delta_frames;
    if (pairs[i].frame < 0) continue;
    if (j < i) j = i;
    while (j < pairs.size() && pairs[j].frame < want) ++j;
    if (j >= pairs.size()) break;
    if (pairs[j].frame != want) continue;
    const Rigid3 gt_rel = pairs[i].world_from_camera_gt.Inverse() * pairs[j].world_from_camera_gt;
    Rigid3 est_rel = pairs[i].world_from_camera_est.Inverse() * pairs[j].world_from_camera_est;
    est_rel.translation *= scale;
    const Rigid3 err = gt_rel.Inverse() * est_rel;
    r.from_frame.push_back(pairs[i].frame);
    r.trans_errors_m.push_back(err.translation.norm());
    r.rot_errors_deg.push_back(RotationAngle(err) * 180.0 / M_PI);
  }
  if (r.trans_errors_m.empty()) {
    r.reason = "no pair of localised frames " + std::to_string(delta_frames) + " frame(s) apart";
    return r;
  }
  r.trans_m = ComputeStats(r.trans_errors_m);
  r.rot_deg = ComputeStats(r.rot_errors_deg);
  r.success = true;
  return r;
}

std::vector<PosePair> AssociateTrajectories(const std::vector<StampedPose>& gt,
                                            const std::vector<StampedPose>& est, double max_dt) {
  std::vector<double> te, tg;
  te.reserve(est.size());
  tg.reserve(gt.size());
  for (const auto& p : est) te.push_back(p.timestamp);
  for (const auto& p : gt) tg.push_back(p.timestamp);
  std::vector<PosePair> out;
  for (const auto& [i, j] : AssociateTimestamps(te, tg, max_dt)) {
    PosePair p;
    p.timestamp = est[i].timestamp;
    p.world_from_camera_est = est[i].pose;
    p.world_from_camera_gt = gt[j].pose;
    out.push_back(p);
  }
  return out;
}

}  // namespace jr::eval
