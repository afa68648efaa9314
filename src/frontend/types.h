#pragma once
// What the front end extracts from one RGB-D frame (paper, "Methodology"): point measurements (3D
// where the depth is valid, 2D otherwise), plane measurements, and segments that group 3D points
// and planes (segments never hold 2D points). All geometry is in the camera's optical frame.
#include <Eigen/Core>
#include <cstdint>
#include <opencv2/core/mat.hpp>
#include <vector>

namespace jr {

struct PointMeasurement {
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();  // keypoint, px (pixel-centre convention, camera.h)
  bool has_depth = false;                        // true: 3D point; false: 2D point
  Eigen::Vector3d p_in_camera = Eigen::Vector3d::Zero();  // m, valid when has_depth
  double sigma_z = 0.0;                           // m, depth std 1.425e-3 Z^2 (0 for 2D points)
  int segment = -1;                               // index into FrameFeatures::segments, or -1
  float size = 0.f, angle = 0.f, response = 0.f;  // SIFT keypoint attributes
  int octave = 0;
};

struct PlaneMeasurement {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();   // unit; n.x + d = 0 in the camera frame,
  double d = 0.0;                                      // oriented towards the camera (d > 0)
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();  // m
  int pixel_count = 0;
  double mse = 0.0;  // m^2, mean squared point-to-plane distance of its inlier pixels
  int segment = -1;  // its segment
};

struct Segment {
  enum class Kind : uint8_t { kPlane, kDepth };
  Kind kind = Kind::kDepth;
  int plane = -1;           // index into FrameFeatures::planes for plane segments
  std::vector<int> points;  // indices into FrameFeatures::points (3D points only)
  int pixel_count = 0;
  std::vector<float> vlad;  // VLAD descriptor (empty until computed), L2-normalised
};

struct FrameFeatures {
  std::vector<PointMeasurement> points;
  cv::Mat descriptors;  // CV_32F, one row per point (SIFT: 128 columns)
  std::vector<PlaneMeasurement> planes;
  std::vector<Segment> segments;
  cv::Mat plane_labels;    // CV_32S per pixel: plane index or -1
  cv::Mat segment_labels;  // CV_32S per pixel: segment index or -1
};

}  // namespace jr
