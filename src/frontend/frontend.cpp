#include "frontend/frontend.h"

#include <cmath>
#include <exception>
#include <thread>

#include "core/error.h"
#include "core/timer.h"

namespace jr {

void FrontendOptions::Check() const {
  JR_CHECK(min_depth_m > 0.0 && std::isfinite(min_depth_m),
           "frontend.min_depth_m must be > 0, got ", min_depth_m);
  JR_CHECK(max_depth_m > min_depth_m && std::isfinite(max_depth_m),
           "frontend.max_depth_m must be > min_depth_m, got ", max_depth_m);
  JR_CHECK(num_threads >= 1 && num_threads <= 64, "frontend.num_threads must be in [1, 64], got ",
           num_threads);
  points.Check();
  planes.Check();
  depth_segments.Check();
  vlad.Check();
}

void BuildSegments(const cv::Mat& plane_labels, const cv::Mat& depth_labels, int num_depth_segments,
                   FrameFeatures* features) {
  FrameFeatures& f = *features;
  f.segments.clear();
  const cv::Mat& ref = !plane_labels.empty() ? plane_labels : depth_labels;
  if (ref.empty()) {
    f.segment_labels = cv::Mat();
    for (auto& p : f.points) p.segment = -1;
    return;
  }
  const int num_planes = static_cast<int>(f.planes.size());
  for (int k = 0; k < num_planes; ++k) {
    Segment s;
    s.kind = Segment::Kind::kPlane;
    s.plane = k;
    f.planes[static_cast<size_t>(k)].segment = k;
    f.segments.push_back(s);
  }
  for (int k = 0; k < num_depth_segments; ++k) f.segments.emplace_back();
  f.segment_labels = cv::Mat(ref.size(), CV_32S, cv::Scalar(-1));
  for (int v = 0; v < ref.rows; ++v) {
    const int* pl = plane_labels.empty() ? nullptr : plane_labels.ptr<int>(v);
    const int* dl = depth_labels.empty() ? nullptr : depth_labels.ptr<int>(v);
    int* out = f.segment_labels.ptr<int>(v);
    for (int u = 0; u < ref.cols; ++u) {
      int s = -1;
      if (pl && pl[u] >= 0 && pl[u] < num_planes) {
        s = pl[u];
      } else if (dl && dl[u] >= 0 && dl[u] < num_depth_segments) {
        s = num_planes + dl[u];
      }
      out[u] = s;
      if (s >= 0) ++f.segments[static_cast<size_t>(s)].pixel_count;
    }
  }
  for (size_t i = 0; i < f.points.size(); ++i) {
    PointMeasurement& p = f.points[i];
    p.segment = -1;
    if (!p.has_depth) continue;
    const int u = static_cast<int>(std::lround(p.uv.x())),
              v = static_cast<int>(std::lround(p.uv.y()));
    if (u < 0 || v < 0 || u >= ref.cols || v >= ref.rows) continue;
    const int s = f.segment_labels.at<int>(v, u);
    if (s < 0) continue;
    p.segment = s;
    f.segments[static_cast<size_t>(s)].points.push_back(static_cast<int>(i));
  }
}

void ComputeSegmentVlads(const Vocabulary& vocab, const std::string& descriptor,
                         const VladOptions& options, FrameFeatures* features) {
  JR_CHECK(vocab.descriptor == descriptor, "the vocabulary was trained on ", vocab.descriptor,
           " descriptors but the front end computes ", descriptor,
           " (set points.root_sift / points.detector, or the vocabulary, accordingly)");
  JR_CHECK(features->descriptors.empty() || features->descriptors.cols == vocab.dim(),
           "the vocabulary has dimension ", vocab.dim(), " but descriptors have ",
           features->descriptors.cols);
  for (Segment& s : features->segments) {
    s.vlad = ComputeVlad(vocab, features->descriptors, &s.points, options);
  }
}

FrontendResult ExtractFrameFeatures(const cv::Mat& bgr, const cv::Mat& depth_m,
                                    const Intrinsics& intrinsics, const FrontendOptions& options,
                                    const Vocabulary* vocab, int expected_detections) {
  options.Check();
  Timer total;
  FrontendResult result;
  FrameFeatures& f = result.features;
  JR_CHECK(bgr.empty() || bgr.type() == CV_8UC3,
           "ExtractFrameFeatures: image must be CV_8UC3 (BGR), got type ", bgr.type());
  JR_CHECK(depth_m.empty() || depth_m.type() == CV_32FC1,
           "ExtractFrameFeatures: depth must be CV_32FC1 (metres), got type ", depth_m.type());
  JR_CHECK(bgr.empty() || depth_m.empty() || bgr.size() == depth_m.size(),
           "ExtractFrameFeatures: image is ", bgr.cols, "x", bgr.rows, " but depth is ",
           depth_m.cols, "x", depth_m.rows);
  const cv::Mat& any = bgr.empty() ? depth_m : bgr;
  JR_CHECK(any.empty() || (any.cols == intrinsics.width && any.rows == intrinsics.height),
           "ExtractFrameFeatures: image is ", any.cols, "x", any.rows, " but the intrinsics say ",
           intrinsics.width, "x", intrinsics.height);

  Timer timer;
  const cv::Mat depth = SanitizeDepth(depth_m, options.min_depth_m, options.max_depth_m);
  result.timings.sanitize_ms = timer.ElapsedMs();

  // Planes and depth segments are plain loops; SIFT uses OpenCV's thread pool (TBB), which works
  // best when entered from the calling thread, so the geometry goes to the extra thread.
  PlaneResult planes;
  DepthSegmentResult depth_segments;
  std::exception_ptr geometry_error;
  auto run_geometry = [&] {
    try {
      if (options.extract_planes)
        planes = ExtractPlanes(depth, intrinsics, options.planes, nullptr, bgr);
      if (options.extract_depth_segments) {
        depth_segments = ExtractDepthSegments(depth, planes.labels, options.depth_segments,
                                              &planes.support_pixels);
      }
    } catch (...) {
      geometry_error = std::current_exception();
    }
  };
  std::thread worker;
  if (options.num_threads >= 2) {
    worker = std::thread(run_geometry);
  } else {
    run_geometry();
  }
  PointResult points;
  std::exception_ptr points_error;
  try {
    points = ExtractPoints(bgr, depth, intrinsics, options.points, expected_detections);
  } catch (...) {
    points_error = std::current_exception();
  }
  if (worker.joinable()) worker.join();
  if (points_error) std::rethrow_exception(points_error);
  if (geometry_error) std::rethrow_exception(geometry_error);

  f.points = std::move(points.points);
  f.descriptors = points.descriptors;
  f.planes = std::move(planes.planes);
  f.plane_labels = planes.labels.empty() && !depth.empty()
                       ? cv::Mat(depth.size(), CV_32S, cv::Scalar(-1))
                       : planes.labels;
  result.timings.points_ms = points.detect_ms + points.lift_ms;
  result.timings.planes_init_ms = planes.init_ms;
  result.timings.planes_merge_ms = planes.merge_ms;
  result.timings.planes_refine_ms = planes.refine_ms;
  result.timings.planes_ms = planes.init_ms + planes.merge_ms + planes.refine_ms;
  result.timings.depth_segments_ms = depth_segments.ms;
  result.num_depth_segments = static_cast<int>(depth_segments.pixel_counts.size());
  result.points_detected = points.detected;
  for (const auto& p : f.points) result.num_points_3d += p.has_depth;

  timer.Reset();
  BuildSegments(f.plane_labels, depth_segments.labels, result.num_depth_segments, &f);
  result.timings.segments_ms = timer.ElapsedMs();

  if (vocab) {
    timer.Reset();
    ComputeSegmentVlads(*vocab, options.points.DescriptorName(), options.vlad, &f);
    result.timings.vlad_ms = timer.ElapsedMs();
  }
  result.timings.total_ms = total.ElapsedMs();
  return result;
}

}  // namespace jr
