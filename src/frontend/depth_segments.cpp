#include "frontend/depth_segments.h"

#include <algorithm>
#include <numeric>

#include "core/error.h"
#include "core/timer.h"

namespace jr {

void DepthSegmentOptions::Check() const {
  discontinuity.Check("depth_segments.discontinuity");
  JR_CHECK(min_pixels >= 1, "depth_segments.min_pixels must be >= 1, got ", min_pixels);
}

DepthSegmentResult ExtractDepthSegments(const cv::Mat& depth, const cv::Mat& plane_labels,
                                        const DepthSegmentOptions& options,
                                        const std::vector<int>* excluded) {
  options.Check();
  Timer timer;
  DepthSegmentResult result;
  if (depth.empty()) return result;
  JR_CHECK(depth.type() == CV_32FC1, "ExtractDepthSegments: depth must be CV_32FC1, got type ",
           depth.type());
  JR_CHECK(plane_labels.empty() ||
               (plane_labels.type() == CV_32S && plane_labels.size() == depth.size()),
           "ExtractDepthSegments: plane_labels must be CV_32S of the depth image's size");
  const int w = depth.cols, h = depth.rows;
  const size_t n = static_cast<size_t>(w) * h;
  cv::Mat z_mat = depth.isContinuous() ? depth : depth.clone();
  const float* z = z_mat.ptr<float>(0);
  cv::Mat pl =
      plane_labels.empty() || plane_labels.isContinuous() ? plane_labels : plane_labels.clone();
  const int* planes = pl.empty() ? nullptr : pl.ptr<int>(0);
  auto free_pixel = [&](size_t i) { return ValidDepth(z[i]) && (!planes || planes[i] < 0); };
  auto connected = [&](size_t a, size_t b) {
    return std::fabs(z[a] - z[b]) <= options.discontinuity.Threshold(std::min(z[a], z[b]));
  };

  // Flood fill with an explicit stack (no recursion: a component can hold the whole image).
  std::vector<int> label(n, -1);  // -2: excluded
  if (excluded) {
    for (const int i : *excluded) {
      JR_CHECK(i >= 0 && static_cast<size_t>(i) < n, "ExtractDepthSegments: excluded pixel ", i,
               " outside the ", w, "x", h, " image");
      label[static_cast<size_t>(i)] = -2;
    }
  }
  std::vector<int> counts;
  std::vector<int> stack;
  for (size_t s = 0; s < n; ++s) {
    if (label[s] != -1 || !free_pixel(s)) continue;
    const int id = static_cast<int>(counts.size());
    int count = 0;
    label[s] = id;
    stack.push_back(static_cast<int>(s));
    while (!stack.empty()) {
      const size_t i = static_cast<size_t>(stack.back());
      stack.pop_back();
      ++count;
      const int u = static_cast<int>(i % w), v = static_cast<int>(i / w);
      const long nb[4] = {
          u > 0 ? static_cast<long>(i) - 1 : -1, u + 1 < w ? static_cast<long>(i) + 1 : -1,
          v > 0 ? static_cast<long>(i) - w : -1, v + 1 < h ? static_cast<long>(i) + w : -1};
      for (const long jl : nb) {
        if (jl < 0) continue;
        const size_t j = static_cast<size_t>(jl);
        if (label[j] != -1 || !free_pixel(j) || !connected(i, j)) continue;
        label[j] = id;
        stack.push_back(static_cast<int>(j));
      }
    }
    counts.push_back(count);
  }
  // Keep the large components, largest first (ties by first pixel: deterministic).
  std::vector<int> order;
  for (size_t k = 0; k < counts.size(); ++k) {
    if (counts[k] >= options.min_pixels) order.push_back(static_cast<int>(k));
  }
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return counts[static_cast<size_t>(a)] > counts[static_cast<size_t>(b)];
  });
  std::vector<int> remap(counts.size(), -1);
  for (size_t r = 0; r < order.size(); ++r) {
    remap[static_cast<size_t>(order[r])] = static_cast<int>(r);
    result.pixel_counts.push_back(counts[static_cast<size_t>(order[r])]);
  }
  result.labels = cv::Mat(h, w, CV_32S);
  int* out = result.labels.ptr<int>(0);
  for (size_t i = 0; i < n; ++i) out[i] = label[i] >= 0 ? remap[static_cast<size_t>(label[i])] : -1;
  result.ms = timer.ElapsedMs();
  return result;
}

}  // namespace jr
