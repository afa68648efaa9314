#include "frontend/depth_util.h"

#include "core/error.h"

namespace jr {

void DiscontinuityOptions::Check(const char* where) const {
  JR_CHECK(k_sigma >= 0.0 && std::isfinite(k_sigma), where, ".k_sigma must be >= 0, got ", k_sigma);
  JR_CHECK(relative >= 0.0 && std::isfinite(relative), where, ".relative must be >= 0, got ",
           relative);
  JR_CHECK(k_sigma > 0.0 || relative > 0.0, where, ": k_sigma and relative cannot both be 0");
}

cv::Mat SanitizeDepth(const cv::Mat& depth, double min_m, double max_m) {
  if (depth.empty()) return cv::Mat();
  JR_CHECK(depth.type() == CV_32FC1, "depth image must be CV_32FC1 (metres), got type ",
           depth.type());
  cv::Mat out(depth.size(), CV_32FC1);
  const float lo = static_cast<float>(min_m), hi = static_cast<float>(max_m);
  for (int v = 0; v < depth.rows; ++v) {
    const float* src = depth.ptr<float>(v);
    float* dst = out.ptr<float>(v);
    for (int u = 0; u < depth.cols; ++u) {
      const float z = src[u];
      dst[u] = (ValidDepth(z) && z >= lo && z <= hi) ? z : 0.f;
    }
  }
  return out;
}

}  // namespace jr
