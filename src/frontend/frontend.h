#pragma once
// The frame front end (paper, "Methodology"): one RGB-D frame in, its measurements out: SIFT
// points (3D where the depth is valid), planes (AHC), depth segments of the remaining pixels,
// segments that group planes and 3D points, and a VLAD descriptor per segment.
//
// Threads: OpenCV's thread count (cv::setNumThreads) is process-global, so the front end never
// changes it; the caller (the CLI, a benchmark) sets it once. FrontendOptions::num_threads only
// controls the front end's own parallelism: with 2 or more, planes and depth segments run on one
// extra std::thread while SIFT runs on the calling thread. Results do not depend on it.
#include <opencv2/core/mat.hpp>
#include <string>

#include "frontend/depth_segments.h"
#include "frontend/planes.h"
#include "frontend/points.h"
#include "frontend/types.h"
#include "frontend/vlad.h"
#include "geometry/camera.h"

namespace jr {

struct FrontendOptions {
  double min_depth_m = 0.3;  // depths outside [min_depth_m, max_depth_m] are invalid, > 0
  double max_depth_m = 6.0;  // m, > min_depth_m
  PointOptions points;
  bool extract_planes = true;
  PlaneOptions planes;
  bool extract_depth_segments = true;
  DepthSegmentOptions depth_segments;
  VladOptions vlad;
  int num_threads = 1;  // 1: sequential; >= 2: points run concurrently with planes/segments
  void Check() const;
};

struct FrontendTimings {
  double sanitize_ms = 0.0;
  double points_ms = 0.0;  // SIFT + 3D lifting
  double planes_init_ms = 0.0, planes_merge_ms = 0.0, planes_refine_ms = 0.0;
  double planes_ms = 0.0;  // the three plane phases
  double depth_segments_ms = 0.0;
  double segments_ms = 0.0;  // grouping points into segments
  double vlad_ms = 0.0;
  double total_ms = 0.0;  // wall clock of ExtractFrameFeatures
};

struct FrontendResult {
  FrameFeatures features;
  FrontendTimings timings;
  int num_points_3d = 0;
  int num_depth_segments = 0;
  int points_detected = 0;  // PointResult::detected: the next frame's expected_detections
};

// Groups planes and 3D points into segments: one per plane (its pixels and the 3D points on them)
// then one per depth segment, and writes FrameFeatures::segment_labels and each point's and
// plane's `segment`. 2D points never join a segment; a 3D point joins the segment of its
// (rounded) pixel. plane_labels / depth_labels: CV_32S, -1 = none.
void BuildSegments(const cv::Mat& plane_labels, const cv::Mat& depth_labels, int num_depth_segments,
                   FrameFeatures* features);

// Computes Segment::vlad for every segment from the descriptors of its points (left empty for a
// segment without points). Throws jr::Error if the vocabulary was trained on another descriptor
// type than `descriptor` ("sift" or "rootsift") or has another dimension.
void ComputeSegmentVlads(const Vocabulary& vocab, const std::string& descriptor,
                         const VladOptions& options, FrameFeatures* features);

// bgr: CV_8UC3 (BGR); depth_m: CV_32FC1 metres (0 / NaN / out of range = invalid), same size, or
// empty. vocab: may be null (no VLAD). Degenerate frames (black, no valid depth, NaNs) give empty
// results. expected_detections: passed to ExtractPoints (a speed hint: the previous frame's
// points_detected; -1 = unknown; the result does not depend on it). Throws jr::Error on bad
// options, image types or sizes.
FrontendResult ExtractFrameFeatures(const cv::Mat& bgr, const cv::Mat& depth_m,
                                    const Intrinsics& intrinsics, const FrontendOptions& options,
                                    const Vocabulary* vocab = nullptr,
                                    int expected_detections = -1);

}  // namespace jr
