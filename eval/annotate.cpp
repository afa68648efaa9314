#include "eval/annotate.h"

#include <cmath>
#include <unordered_map>

#include "core/error.h"

namespace jr::eval {
namespace {

RegionAnnotation Majority(const std::unordered_map<int, int>& counts) {
  RegionAnnotation a;
  int best = 0;
  for (const auto& [id, n] : counts) {
    a.pixel_count += n;
    if (n > best || (n == best && id < a.gt_id)) {
      best = n;
      a.gt_id = id;
    }
  }
  if (a.pixel_count > 0) a.purity = static_cast<double>(best) / a.pixel_count;
  return a;
}

// Per label value 0..n-1 of a CV_32S label image, the histogram of mask ids under it.
std::vector<std::unordered_map<int, int>> RegionHistograms(const cv::Mat& labels,
                                                           const cv::Mat& mask16, size_t n) {
  std::vector<std::unordered_map<int, int>> h(n);
  for (int y = 0; y < labels.rows; ++y) {
    const int32_t* l = labels.ptr<int32_t>(y);
    const uint16_t* m = mask16.ptr<uint16_t>(y);
    for (int x = 0; x < labels.cols; ++x) {
      if (l[x] >= 0 && static_cast<size_t>(l[x]) < n) ++h[static_cast<size_t>(l[x])][m[x]];
    }
  }
  return h;
}

}  // namespace

void AnnotateOptions::Check() const {
  JR_CHECK(boundary_radius_px >= 0 && boundary_radius_px <= 50,
           "AnnotateOptions.boundary_radius_px: must be in [0, 50], got ", boundary_radius_px);
}

int MaskIdAt(const cv::Mat& mask16, double u, double v) {
  const int x = static_cast<int>(std::floor(u + 0.5)), y = static_cast<int>(std::floor(v + 0.5));
  if (x < 0 || y < 0 || x >= mask16.cols || y >= mask16.rows) return -1;
  return mask16.at<uint16_t>(y, x);
}

bool NearMaskBoundary(const cv::Mat& mask16, int x, int y, int radius_px) {
  if (x < 0 || y < 0 || x >= mask16.cols || y >= mask16.rows) return false;
  const uint16_t id = mask16.at<uint16_t>(y, x);
  const int r2 = radius_px * radius_px;
  for (int dy = -radius_px; dy <= radius_px; ++dy) {
    const int yy = y + dy;
    if (yy < 0 || yy >= mask16.rows) continue;
    const uint16_t* row = mask16.ptr<uint16_t>(yy);
    for (int dx = -radius_px; dx <= radius_px; ++dx) {
      const int xx = x + dx;
      if (xx < 0 || xx >= mask16.cols || dx * dx + dy * dy > r2) continue;
      if (row[xx] != id) return true;
    }
  }
  return false;
}

FrameAnnotation AnnotateFrame(const FrameFeatures& features, const cv::Mat& mask16,
                              const AnnotateOptions& options) {
  options.Check();
  JR_CHECK(mask16.type() == CV_16UC1, "AnnotateFrame: the ground-truth mask must be CV_16UC1");
  FrameAnnotation a;
  a.point_gt_id.reserve(features.points.size());
  a.point_near_boundary.reserve(features.points.size());
  for (const auto& p : features.points) {
    a.point_gt_id.push_back(MaskIdAt(mask16, p.uv.x(), p.uv.y()));
    const int x = static_cast<int>(std::floor(p.uv.x() + 0.5)),
              y = static_cast<int>(std::floor(p.uv.y() + 0.5));
    a.point_near_boundary.push_back(NearMaskBoundary(mask16, x, y, options.boundary_radius_px) ? 1
                                                                                               : 0);
  }
  auto check_size = [&](const cv::Mat& l, const char* name) {
    JR_CHECK(l.empty() || (l.type() == CV_32SC1 && l.size() == mask16.size()),
             "AnnotateFrame: ", name, " must be CV_32S of the mask's size");
  };
  check_size(features.plane_labels, "plane_labels");
  check_size(features.segment_labels, "segment_labels");

  auto from_points = [&](const std::vector<int>& point_ids) {
    std::unordered_map<int, int> h;
    for (int i : point_ids) {
      if (i >= 0 && static_cast<size_t>(i) < a.point_gt_id.size() &&
          a.point_gt_id[static_cast<size_t>(i)] >= 0) {
        ++h[a.point_gt_id[static_cast<size_t>(i)]];
      }
    }
    return Majority(h);
  };

  if (!features.segment_labels.empty()) {
    for (const auto& h :
         RegionHistograms(features.segment_labels, mask16, features.segments.size())) {
      a.segments.push_back(Majority(h));
    }
  } else {
    for (const auto& s : features.segments) a.segments.push_back(from_points(s.points));
  }
  if (!features.plane_labels.empty()) {
    for (const auto& h : RegionHistograms(features.plane_labels, mask16, features.planes.size())) {
      a.planes.push_back(Majority(h));
    }
  } else {
    for (const auto& pl : features.planes) {
      const bool has_seg =
          pl.segment >= 0 && static_cast<size_t>(pl.segment) < features.segments.size();
      a.planes.push_back(
          has_seg ? from_points(features.segments[static_cast<size_t>(pl.segment)].points)
                  : RegionAnnotation{});
    }
  }
  return a;
}

std::vector<RegionAnnotation> AnnotateLabels(const cv::Mat& labels, int count,
                                             const cv::Mat& mask16) {
  JR_CHECK(mask16.type() == CV_16UC1, "AnnotateLabels: the ground-truth mask must be CV_16UC1");
  JR_CHECK(labels.type() == CV_32SC1 && labels.size() == mask16.size(),
           "AnnotateLabels: labels must be CV_32S of the mask's size");
  JR_CHECK(count >= 0, "AnnotateLabels: count must be >= 0, got ", count);
  std::vector<RegionAnnotation> out;
  for (const auto& h : RegionHistograms(labels, mask16, static_cast<size_t>(count))) {
    out.push_back(Majority(h));
  }
  return out;
}

double PureCoverage(const cv::Mat& labels, const std::vector<RegionAnnotation>& regions,
                    const cv::Mat& mask16, int id, double min_purity) {
  JR_CHECK(mask16.type() == CV_16UC1, "PureCoverage: the ground-truth mask must be CV_16UC1");
  JR_CHECK(labels.empty() || (labels.type() == CV_32SC1 && labels.size() == mask16.size()),
           "PureCoverage: labels must be empty or CV_32S of the mask's size");
  int total = 0, covered = 0;
  for (int y = 0; y < mask16.rows; ++y) {
    const uint16_t* m = mask16.ptr<uint16_t>(y);
    const int32_t* l = labels.empty() ? nullptr : labels.ptr<int32_t>(y);
    for (int x = 0; x < mask16.cols; ++x) {
      if (m[x] != id) continue;
      ++total;
      if (!l || l[x] < 0 || static_cast<size_t>(l[x]) >= regions.size()) continue;
      const RegionAnnotation& r = regions[static_cast<size_t>(l[x])];
      covered += r.gt_id == id && r.purity >= min_purity;
    }
  }
  return total ? static_cast<double>(covered) / total : 0.0;
}

}  // namespace jr::eval
