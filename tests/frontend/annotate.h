#pragma once
// Ground-truth annotation of front-end output (issue 4, item 7), kept outside the front end: for
// each point the instance id at its pixel, for each plane and segment the majority instance id
// and its purity (fraction of its pixels from that instance). The scoring layer can reuse it.
#include <cmath>
#include <map>
#include <opencv2/core.hpp>
#include <vector>

#include "frontend/types.h"

namespace jr::test {

struct RegionAnnotation {
  int majority_id = 0;
  double purity = 0.0;
  int pixels = 0;
};

struct FeatureAnnotation {
  std::vector<int> point_ids;              // instance id at each point's pixel
  std::vector<RegionAnnotation> planes;    // per FrameFeatures::planes
  std::vector<RegionAnnotation> segments;  // per FrameFeatures::segments
};

inline std::vector<RegionAnnotation> AnnotateLabels(const cv::Mat& labels, int count,
                                                    const cv::Mat& ids) {
  std::vector<std::map<int, int>> hist(static_cast<size_t>(count));
  for (int v = 0; v < labels.rows; ++v) {
    for (int u = 0; u < labels.cols; ++u) {
      const int k = labels.at<int>(v, u);
      if (k >= 0 && k < count) ++hist[static_cast<size_t>(k)][ids.at<int>(v, u)];
    }
  }
  std::vector<RegionAnnotation> out(static_cast<size_t>(count));
  for (int k = 0; k < count; ++k) {
    int total = 0, best = 0;
    for (const auto& [id, c] : hist[static_cast<size_t>(k)]) {
      total += c;
      if (c > best) {
        best = c;
        out[static_cast<size_t>(k)].majority_id = id;
      }
    }
    out[static_cast<size_t>(k)].pixels = total;
    out[static_cast<size_t>(k)].purity = total ? static_cast<double>(best) / total : 0.0;
  }
  return out;
}

// ids: CV_32S instance id per pixel (0 = background / nothing).
inline FeatureAnnotation Annotate(const FrameFeatures& f, const cv::Mat& ids) {
  FeatureAnnotation a;
  for (const PointMeasurement& p : f.points) {
    const int u = static_cast<int>(std::lround(p.uv.x())),
              v = static_cast<int>(std::lround(p.uv.y()));
    a.point_ids.push_back(u >= 0 && v >= 0 && u < ids.cols && v < ids.rows ? ids.at<int>(v, u) : 0);
  }
  if (!f.plane_labels.empty()) {
    a.planes = AnnotateLabels(f.plane_labels, static_cast<int>(f.planes.size()), ids);
  }
  if (!f.segment_labels.empty()) {
    a.segments = AnnotateLabels(f.segment_labels, static_cast<int>(f.segments.size()), ids);
  }
  return a;
}

// Fraction of instance `id`'s pixels covered by segments whose purity is >= min_purity.
inline double PureCoverage(const FrameFeatures& f, const FeatureAnnotation& a, const cv::Mat& ids,
                           int id, double min_purity) {
  int total = 0, covered = 0;
  for (int v = 0; v < ids.rows; ++v) {
    for (int u = 0; u < ids.cols; ++u) {
      if (ids.at<int>(v, u) != id) continue;
      ++total;
      const int s = f.segment_labels.empty() ? -1 : f.segment_labels.at<int>(v, u);
      if (s >= 0 && a.segments[static_cast<size_t>(s)].majority_id == id &&
          a.segments[static_cast<size_t>(s)].purity >= min_purity) {
        ++covered;
      }
    }
  }
  return total ? static_cast<double>(covered) / total : 0.0;
}

}  // namespace jr::test
