#pragma once
// Small depth-image helpers shared by the front-end stages. Depth images are CV_32FC1 in metres;
// 0, negative, NaN and infinite values are "no measurement".
#include <cmath>
#include <opencv2/core/mat.hpp>

#include "geometry/camera.h"

namespace jr {

inline bool ValidDepth(float z) { return std::isfinite(z) && z > 0.f; }

// Depth difference between neighbouring pixels above which they are treated as lying on two
// different surfaces: k_sigma standard deviations of the difference of two Kinect measurements
// plus a relative slack that keeps surfaces seen at grazing angles (where neighbouring pixels
// legitimately differ by a few per cent of the depth) in one piece.
struct DiscontinuityOptions {
  double k_sigma = 4.0;    // multiples of sigma_Z(Z) (camera.h DepthSigma), >= 0
  double relative = 0.02;  // fraction of Z, >= 0
  double Threshold(double z_m) const { return k_sigma * DepthSigma(z_m) + relative * z_m; }
  void Check(const char* where) const;
};

// Returns a copy of depth with every value outside [min_m, max_m] or not finite set to 0. Throws
// jr::Error unless depth is empty or CV_32FC1.
cv::Mat SanitizeDepth(const cv::Mat& depth, double min_m, double max_m);

}  // namespace jr
