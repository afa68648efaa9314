#include "frontend/points.h"

#include <algorithm>
#include <cmath>
#include <opencv2/core/utility.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "core/timer.h"
#include "frontend/vlad.h"

namespace jr {

void PointOptions::Check() const {
  JR_CHECK(max_features >= 1, "points.max_features must be >= 1, got ", max_features);
  JR_CHECK(grid_cols >= 1 && grid_rows >= 1,
           "points.grid_cols and points.grid_rows must be >= 1, got ", grid_cols, " x ", grid_rows);
  JR_CHECK(n_octave_layers >= 1, "points.n_octave_layers must be >= 1, got ", n_octave_layers);
  JR_CHECK(contrast_threshold > 0.0, "points.contrast_threshold must be > 0, got ",
           contrast_threshold);
  JR_CHECK(edge_threshold > 0.0, "points.edge_threshold must be > 0, got ", edge_threshold);
  JR_CHECK(sigma > 0.0, "points.sigma must be > 0, got ", sigma);
  JR_CHECK(depth_window_radius >= 0 && depth_window_radius <= 10,
           "points.depth_window_radius must be in [0, 10], got ", depth_window_radius);
  JR_CHECK(min_depth_support >= 1, "points.min_depth_support must be >= 1, got ",
           min_depth_support);
  depth_consistency.Check("points.depth_consistency");
  JR_CHECK(detector == "sift" || detector == "orb",
           "points.detector must be \"sift\" or \"orb\", got \"", detector, "\"");
  JR_CHECK(!(root_sift && detector != "sift"), "points.root_sift needs points.detector = \"sift\"");
  JR_CHECK(describe_kept_surplus >= -1, "points.describe_kept_surplus must be >= -1, got ",
           describe_kept_surplus);
}

std::string PointOptions::DescriptorName() const {
  if (detector == "orb") return "orb";
  return root_sift ? "rootsift" : "sift";
}

int PointOptions::DescriptorDim() const { return DescriptorDimOf(DescriptorName()); }

namespace {

// ORB's 32 bytes per row as 256 floats of 0 or 1 (bit k of byte b at column 8 b + k).
cv::Mat UnpackBits(const cv::Mat& binary) {
  cv::Mat out(binary.rows, binary.cols * 8, CV_32F);
  for (int r = 0; r < binary.rows; ++r) {
    const uint8_t* in = binary.ptr<uint8_t>(r);
    float* o = out.ptr<float>(r);
    for (int b = 0; b < binary.cols; ++b) {
      for (int k = 0; k < 8; ++k) o[8 * b + k] = static_cast<float>((in[b] >> k) & 1);
    }
  }
  return out;
}

}  // namespace

float RobustDepth(const cv::Mat& depth, double u, double v, const PointOptions& options) {
  if (depth.empty()) return 0.f;
  const int uc = static_cast<int>(std::lround(u)), vc = static_cast<int>(std::lround(v));
  if (uc < 0 || vc < 0 || uc >= depth.cols || vc >= depth.rows) return 0.f;
  const int r = options.depth_window_radius;
  float window[21 * 21];
  int n = 0;
  float nearest = 0.f;
  for (int y = std::max(0, vc - r); y <= std::min(depth.rows - 1, vc + r); ++y) {
    const float* row = depth.ptr<float>(y);
    for (int x = std::max(0, uc - r); x <= std::min(depth.cols - 1, uc + r); ++x) {
      const float z = row[x];
      if (!ValidDepth(z)) continue;
      window[n++] = z;
      if (nearest == 0.f || z < nearest) nearest = z;
    }
  }
  if (n == 0) return 0.f;
  const float centre = depth.at<float>(vc, uc);
  // The centre decides which surface the keypoint is on; without it, the nearest surface is the
  // likely one (a keypoint on an occluding contour belongs to the occluder).
  const float ref = ValidDepth(centre) ? centre : nearest;
  const float tol = static_cast<float>(options.depth_consistency.Threshold(ref));
  int m = 0;
  for (int i = 0; i < n; ++i) {
    if (std::fabs(window[i] - ref) <= tol) window[m++] = window[i];
  }
  if (m < options.min_depth_support) return 0.f;
  std::nth_element(window, window + m / 2, window + m);
  return window[m / 2];
}

void ToRootSift(cv::Mat& descriptors) {
  JR_CHECK(descriptors.empty() || descriptors.type() == CV_32F,
           "RootSIFT needs CV_32F descriptors, got type ", descriptors.type());
  for (int i = 0; i < descriptors.rows; ++i) {
    float* row = descriptors.ptr<float>(i);
    double l1 = 0.0;
    for (int j = 0; j < descriptors.cols; ++j) l1 += std::fabs(row[j]);
    if (l1 <= 0.0) continue;
    for (int j = 0; j < descriptors.cols; ++j) {
      row[j] = static_cast<float>(std::sqrt(std::fabs(row[j]) / l1));
    }
  }
}

std::vector<int> SelectKeypointsOnGrid(const std::vector<cv::KeyPoint>& keypoints, cv::Size image,
                                       int cols, int rows, int budget) {
  JR_CHECK(cols >= 1 && rows >= 1 && budget >= 0, "SelectKeypointsOnGrid: bad grid or budget");
  const int n = static_cast<int>(keypoints.size());
  if (n <= budget) {
    std::vector<int> all(static_cast<size_t>(n));
    for (int i = 0; i < n; ++i) all[static_cast<size_t>(i)] = i;
    return all;
  }
  // Strongest first; ties by position then index, so the order never depends on the sort.
  std::vector<int> order(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) order[static_cast<size_t>(i)] = i;
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    const cv::KeyPoint &ka = keypoints[static_cast<size_t>(a)],
                       &kb = keypoints[static_cast<size_t>(b)];
    if (ka.response != kb.response) return ka.response > kb.response;
    if (ka.pt.y != kb.pt.y) return ka.pt.y < kb.pt.y;
    if (ka.pt.x != kb.pt.x) return ka.pt.x < kb.pt.x;
    return a < b;
  });
  const int cells = cols * rows;
  const int quota = budget / cells;
  std::vector<int> used(static_cast<size_t>(cells), 0);
  std::vector<char> taken(static_cast<size_t>(n), 0);
  int count = 0;
  for (int i : order) {
    const cv::Point2f& p = keypoints[static_cast<size_t>(i)].pt;
    const int cx = std::clamp(static_cast<int>(p.x * cols / std::max(1, image.width)), 0, cols - 1);
    const int cy =
        std::clamp(static_cast<int>(p.y * rows / std::max(1, image.height)), 0, rows - 1);
    int& u = used[static_cast<size_t>(cy * cols + cx)];
    if (u < quota) {
      ++u;
      taken[static_cast<size_t>(i)] = 1;
      ++count;
    }
  }
  for (int i : order) {  // the rest of the budget: strongest left anywhere
    if (count >= budget) break;
    if (!taken[static_cast<size_t>(i)]) {
      taken[static_cast<size_t>(i)] = 1;
      ++count;
    }
  }
  std::vector<int> keep;
  keep.reserve(static_cast<size_t>(budget));
  for (int i : order) {
    if (taken[static_cast<size_t>(i)]) keep.push_back(i);
  }
  return keep;
}

PointResult ExtractPoints(const cv::Mat& bgr, const cv::Mat& depth, const Intrinsics& intrinsics,
                          const PointOptions& options, int expected_detections) {
  options.Check();
  PointResult result;
  result.descriptors = cv::Mat(0, options.DescriptorDim(), CV_32F);
  if (bgr.empty()) return result;
  JR_CHECK(bgr.type() == CV_8UC3 || bgr.type() == CV_8UC1,
           "ExtractPoints: image must be CV_8UC3 (BGR) or CV_8UC1, got type ", bgr.type());
  JR_CHECK(depth.empty() || (depth.type() == CV_32FC1 && depth.size() == bgr.size()),
           "ExtractPoints: depth must be CV_32FC1 of the image size");

  Timer timer;
  cv::Mat grey;
  if (bgr.channels() == 3) {
    cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
  } else {
    grey = bgr;
  }
  const bool orb = options.detector == "orb";
  double scale = 1.0;
  if (!options.upsample && !orb) {
    cv::resize(grey, grey, cv::Size(grey.cols / 2, grey.rows / 2), 0, 0, cv::INTER_AREA);
    scale = 2.0;
  }
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
  const bool grid = options.grid_cols * options.grid_rows > 1;
  if (orb && grey.cols >= 64 && grey.rows >= 64) {
    // With the grid, ORB is asked for four times the budget and the grid selects from those
    // (ORB spreads its own budget over the pyramid levels, not over the image).
    cv::Ptr<cv::ORB> detector =
        cv::ORB::create(grid ? 4 * options.max_features : options.max_features, 1.2f, 8, 31, 0, 2,
                        cv::ORB::HARRIS_SCORE, 31, 20);
    cv::Mat binary;
    detector->detectAndCompute(grey, cv::noArray(), keypoints, binary);
    if (!binary.empty()) descriptors = UnpackBits(binary);
  }
  // SIFT detects every keypoint with the grid and the selection happens below; the keypoints are
  // described with the detection, or after the selection when many more are expected.
  cv::Ptr<cv::SIFT> sift;
  bool describe_kept = false;
  if (!orb && grey.cols >= 16 && grey.rows >= 16) {
    sift = cv::SIFT::create(grid ? 0 : options.max_features, options.n_octave_layers,
                            options.contrast_threshold, options.edge_threshold, options.sigma);
    describe_kept =
        grid && options.describe_kept_surplus >= 0 &&
        expected_detections >
            options.max_features + options.describe_kept_surplus * std::max(1, cv::getNumThreads());
    if (describe_kept) {
      sift->detect(grey, keypoints);
    } else {
      sift->detectAndCompute(grey, cv::noArray(), keypoints, descriptors);
    }
  }
  result.detected = static_cast<int>(keypoints.size());
  if (grid && static_cast<int>(keypoints.size()) > options.max_features) {
    const std::vector<int> keep = SelectKeypointsOnGrid(keypoints, grey.size(), options.grid_cols,
                                                        options.grid_rows, options.max_features);
    std::vector<cv::KeyPoint> kept;
    kept.reserve(keep.size());
    for (int i : keep) kept.push_back(keypoints[static_cast<size_t>(i)]);
    keypoints = std::move(kept);
    if (!describe_kept) {
      cv::Mat kept_desc(static_cast<int>(keep.size()), descriptors.cols, descriptors.type());
      for (size_t i = 0; i < keep.size(); ++i) {
        descriptors.row(keep[i]).copyTo(kept_desc.row(static_cast<int>(i)));
      }
      descriptors = kept_desc;
    }
  }
  if (describe_kept) {
    // compute() keeps the keypoints as they are (OpenCV drops none it was given) and describes
    // them on the same pyramid as detectAndCompute (tested: Points.
    // DescribingOnlyTheKeptKeypointsGivesTheSameResult).
    sift->compute(grey, keypoints, descriptors);
    JR_CHECK(descriptors.rows == static_cast<int>(keypoints.size()),
             "ExtractPoints: SIFT described ", descriptors.rows, " of ", keypoints.size(),
             " kept keypoints");
    result.described_kept_only = true;
  }
  // OpenCV may return slightly more than max_features when responses tie; keep the order stable.
  if (static_cast<int>(keypoints.size()) > options.max_features) {
    keypoints.resize(static_cast<size_t>(options.max_features));
    descriptors = descriptors.rowRange(0, options.max_features).clone();
  }
  if (options.root_sift) ToRootSift(descriptors);
  result.detect_ms = timer.ElapsedMs();

  timer.Reset();
  result.points.reserve(keypoints.size());
  for (const cv::KeyPoint& kp : keypoints) {
    PointMeasurement p;
    // A half-resolution pixel i covers full-resolution pixels 2i and 2i+1 (centre 2i + 0.5).
    p.uv = Eigen::Vector2d(kp.pt.x * scale + (scale - 1.0) * 0.5,
                           kp.pt.y * scale + (scale - 1.0) * 0.5);
    p.size = static_cast<float>(kp.size * scale);
    p.angle = kp.angle;
    p.response = kp.response;
    p.octave = kp.octave;
    const float z = RobustDepth(depth, p.uv.x(), p.uv.y(), options);
    if (z > 0.f) {
      p.has_depth = true;
      p.p_in_camera = intrinsics.Backproject(p.uv.x(), p.uv.y(), z);
      p.sigma_z = DepthSigma(z);
    }
    result.points.push_back(p);
  }
  result.descriptors =
      descriptors.empty() ? cv::Mat(0, options.DescriptorDim(), CV_32F) : descriptors;
  result.lift_ms = timer.ElapsedMs();
  return result;
}

}  // namespace jr
