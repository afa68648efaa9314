#pragma once
// TUM RGB-D benchmark text formats (Sturm et al. 2012): list files "timestamp path" and
// trajectories "timestamp tx ty tz qx qy qz qw", '#' comments. Header lines without '#' before the
// first data line are tolerated (the real fr1_xyz lists have one); anything malformed after the
// first data line is an error naming file and line.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "geometry/rigid3.h"

namespace jr {

struct TumListEntry {
  double timestamp = 0.0;  // seconds
  std::string path;        // relative to the list file's folder
};

struct StampedPose {
  double timestamp = 0.0;  // seconds
  Rigid3 pose;
};

std::vector<TumListEntry> ReadTumList(const std::filesystem::path& file);
std::vector<TumListEntry> ParseTumList(const std::string& text, const std::string& source);
std::vector<StampedPose> ReadTumTrajectory(const std::filesystem::path& file);
std::vector<StampedPose> ParseTumTrajectory(const std::string& text, const std::string& source);

std::string FormatTumList(const std::vector<TumListEntry>& entries, const std::string& header);
std::string FormatTumTrajectory(const std::vector<StampedPose>& poses, const std::string& header);
std::string FormatTimestamp(double t);  // fixed 6 decimals

// One-to-one association of two sorted timestamp lists: pairs (i, j) with |a_i - b_j| <= max_dt,
// chosen greedily by smallest difference (as TUM's associate.py), returned sorted by i.
std::vector<std::pair<size_t, size_t>> AssociateTimestamps(const std::vector<double>& a,
                                                           const std::vector<double>& b,
                                                           double max_dt);

// Pose at time t by linear/slerp interpolation between the bracketing samples of a sorted
// trajectory; nullopt if t is outside it or the bracketing samples are more than max_gap apart.
std::optional<Rigid3> InterpolatePose(const std::vector<StampedPose>& traj, double t,
                                      double max_gap);

}  // namespace jr
