#pragma once
// Pinhole camera, optical frame (x right, y down, z forward). Pixel convention: the centre of the
// pixel at integer index (u, v) has continuous image coordinates (u, v), as in OpenCV and the TUM
// benchmark: cx = 319.5 for a 640-wide image is the exact centre of the image.
#include <Eigen/Core>

namespace jr {

struct Intrinsics {
  double fx = 525.0;  // px
  double fy = 525.0;  // px
  double cx = 319.5;  // px
  double cy = 239.5;  // px
  int width = 640;    // px
  int height = 480;   // px

  Eigen::Vector2d Project(const Eigen::Vector3d& p_in_camera) const {
    return {fx * p_in_camera.x() / p_in_camera.z() + cx,
            fy * p_in_camera.y() / p_in_camera.z() + cy};
  }
  // Point at depth z (metres along the optical axis) through pixel coordinates (u, v).
  Eigen::Vector3d Backproject(double u, double v, double z) const {
    return {(u - cx) / fx * z, (v - cy) / fy * z, z};
  }
  // Ray direction with z = 1 through (u, v).
  Eigen::Vector3d Ray(double u, double v) const { return {(u - cx) / fx, (v - cy) / fy, 1.0}; }
  bool InImage(double u, double v) const {
    return u >= -0.5 && v >= -0.5 && u < width - 0.5 && v < height - 0.5;
  }
  Eigen::Matrix3d K() const {
    Eigen::Matrix3d k;
    k << fx, 0, cx, 0, fy, cy, 0, 0, 1;
    return k;
  }
};

// Kinect v1 axial depth noise (Khoshelham & Elberink 2012): sigma_Z(Z) = 1.425e-3 * Z^2 metres.
inline double DepthSigma(double z_m) { return 1.425e-3 * z_m * z_m; }

}  // namespace jr
