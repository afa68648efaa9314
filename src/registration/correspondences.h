#pragma once
// Measurement-to-landmark correspondences with their geometry copied in, so that the minimal
// solvers, RANSAC and the refinement read contiguous data and need neither the frame nor the map.
// Pose convention everywhere in registration: map_from_camera * p_in_camera = p_in_map; a plane
// n.x + d = 0 maps as n_map = R n_cam, d_map = d_cam - n_map . t.
#include <Eigen/Core>
#include <vector>

#include "frontend/types.h"
#include "geometry/camera.h"
#include "registration/landmarks.h"

namespace jr {

struct PointCorrespondence {
  int measurement = -1;  // index into FrameFeatures::points
  int landmark = -1;     // index into LandmarkSet::points
  bool has_depth = false;
  Eigen::Vector3d p_in_camera = Eigen::Vector3d::Zero();  // m, valid when has_depth
  Eigen::Vector3d bearing = Eigen::Vector3d::UnitZ();     // unit viewing ray through uv
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();           // px
  double sigma_z = 0.0;                                   // m, depth std (0 for 2D points)
  Eigen::Vector3d p_in_map = Eigen::Vector3d::Zero();     // m, the landmark
};

struct PlaneCorrespondence {
  int measurement = -1;  // index into FrameFeatures::planes
  int landmark = -1;     // index into LandmarkSet::planes
  Eigen::Vector3d normal_in_camera = Eigen::Vector3d::UnitZ();
  double d_in_camera = 0.0;
  Eigen::Vector3d normal_in_map = Eigen::Vector3d::UnitZ();
  double d_in_map = 0.0;
};

struct Correspondences {
  Intrinsics camera;  // for reprojection residuals of 2D points
  std::vector<PointCorrespondence> points;
  std::vector<PlaneCorrespondence> planes;
};

// Builds a correspondence from a frame measurement and a landmark (sigma_z falls back to the
// Kinect model DepthSigma(z) when the measurement carries 0).
PointCorrespondence MakePointCorrespondence(const PointMeasurement& m, int measurement,
                                            const PointLandmark& l, int landmark,
                                            const Intrinsics& camera);
PlaneCorrespondence MakePlaneCorrespondence(const PlaneMeasurement& m, int measurement,
                                            const PlaneLandmark& l, int landmark);

}  // namespace jr
