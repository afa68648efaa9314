#pragma once
// Small depth-image helpers shared by the front-end stages. Depth images are CV_32FC1 in metres;
// 0, negative, NaN and infinite values are "no measurement".
#include <algorithm>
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

// The same test for per-pixel loops: |a - b| > Threshold(min(a, b)), with Threshold written as
// z (k_sigma 1.425e-3 z + relative) in float and no branch (the plane extraction runs it for every
// pixel pair of its blocks and of its growth).
class DepthStepTest {
 public:
  explicit DepthStepTest(const DiscontinuityOptions& o)
      : quad_(static_cast<float>(o.k_sigma * DepthSigma(1.0))),
        lin_(static_cast<float>(o.relative)) {}
  bool operator()(float a, float b) const {
    const float m = std::min(a, b);
    return std::fabs(a - b) > m * (quad_ * m + lin_);
  }

 private:
  float quad_, lin_;
};

// Returns a copy of depth with every value outside [min_m, max_m] or not finite set to 0. Throws
// jr::Error unless depth is empty or CV_32FC1.
cv::Mat SanitizeDepth(const cv::Mat& depth, double min_m, double max_m);

}  // namespace jr
