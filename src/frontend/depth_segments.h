#pragma once
// Depth segments (paper, "Methodology": segments of the pixels that are not on planes): connected
// components of the valid, non-plane pixels, 4-connected, cut wherever neighbouring depths differ
// by more than a threshold relative to sigma_Z(Z) (depth_util.h DiscontinuityOptions).
#include <opencv2/core/mat.hpp>
#include <vector>

#include "frontend/depth_util.h"

namespace jr {

struct DepthSegmentOptions {
  DiscontinuityOptions discontinuity;  // neighbours this far apart are not connected
  int min_pixels = 400;                // components with fewer pixels are dropped, >= 1
  void Check() const;
};

struct DepthSegmentResult {
  cv::Mat labels;                 // CV_32S per pixel: depth segment index (0..count-1) or -1
  std::vector<int> pixel_counts;  // per segment, sorted largest first
  double ms = 0.0;
};

// depth: CV_32FC1 metres (0 / NaN = invalid); plane_labels: CV_32S (>= 0 = on a plane) of the same
// size, or empty (no planes). Throws jr::Error on bad types or sizes.
// excluded: optional pixel indices (v * width + u) that join no segment either (the planes'
// noise bands, PlaneResult::support_pixels: support-plane pixels around an object's contact line).
DepthSegmentResult ExtractDepthSegments(const cv::Mat& depth, const cv::Mat& plane_labels,
                                        const DepthSegmentOptions& options,
                                        const std::vector<int>* excluded = nullptr);

}  // namespace jr
