#pragma once
// The map side of registration: a read-only set of landmarks in the map frame, filled by the
// mapping layer (for frame-based registration, the landmarks of the map's last N keyframes;
// paper, "Frame-based Registration"). Registration refers to landmarks by their ids in results
// and by their index in these vectors internally.
#include <Eigen/Core>
#include <cstdint>
#include <opencv2/core/mat.hpp>
#include <vector>

namespace jr {

using LandmarkId = int64_t;

struct PointLandmark {
  LandmarkId id = -1;
  Eigen::Vector3d p_in_map = Eigen::Vector3d::Zero();  // m
};

struct PlaneLandmark {
  LandmarkId id = -1;
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  // unit; n.x + d = 0 in the map frame
  double d = 0.0;                                     // m
};

// A segment of the map (paper, "Segment-based Registration"): the landmarks it groups and its
// appearance descriptor. Ids refer to PointLandmark::id / PlaneLandmark::id of the same set.
struct MapSegment {
  int64_t id = -1;
  std::vector<LandmarkId> point_ids;
  std::vector<LandmarkId> plane_ids;
  std::vector<float> vlad;  // L2-normalised VLAD, same length as the frame's Segment::vlad
};

struct LandmarkSet {
  std::vector<PointLandmark> points;
  cv::Mat descriptors;  // CV_32F, one row per entry of `points` (SIFT: 128 columns)
  std::vector<PlaneLandmark> planes;
  std::vector<MapSegment> segments;

  // Throws jr::Error naming the field when the set is inconsistent (row count, type, unit
  // normals, unknown or duplicate ids in segments).
  void Check() const;
};

}  // namespace jr
