#pragma once
// Point measurements (paper, "Methodology": 2D and 3D point features). SIFT keypoints and
// descriptors from OpenCV; a keypoint becomes a 3D point when a robust depth can be read around
// its pixel, otherwise it stays a 2D point. 3D points carry the Kinect depth uncertainty
// sigma_Z(Z) = 1.425e-3 Z^2 m (camera.h DepthSigma).
#include <opencv2/core/mat.hpp>
#include <opencv2/core/types.hpp>
#include <string>
#include <vector>

#include "frontend/depth_util.h"
#include "frontend/types.h"
#include "geometry/camera.h"

namespace jr {

struct PointOptions {
  // SIFT keypoints kept, >= 1. 2000 rather than 1000: on the shipped scenes a small object gets
  // enough points to be detected at once and tracked (manifests/default.json batch: object F1
  // 0.75 -> 0.82 on scene 1, 0.83 -> 0.96 on two_objects_simultaneous).
  int max_features = 2000;
  // Spatially balanced selection: the image is cut into grid_cols x grid_rows cells and each
  // cell keeps its strongest keypoints up to max_features / cells; the rest of the budget goes to
  // the strongest keypoints left anywhere. Without it (grid_cols = grid_rows = 1) the strongest
  // keypoints of a busy background crowd out a low-contrast object (scene 1's box kept 2.5% of
  // the keypoints on 3.6% of the image). 1 x 1 = strongest first, OpenCV's own selection.
  int grid_cols = 8;                 // >= 1
  int grid_rows = 6;                 // >= 1
  int n_octave_layers = 3;           // SIFT scales per octave, >= 1
  double contrast_threshold = 0.04;  // SIFT DoG contrast threshold (OpenCV units), > 0
  double edge_threshold = 10.0;      // SIFT edge (principal curvature ratio) threshold, > 0
  double sigma = 1.6;                // SIFT base blur, px, > 0
  // OpenCV's SIFT always doubles the image before building its first octave (firstOctave = -1),
  // which finds many small keypoints and costs most of the time. upsample = false is the fast
  // preset: detection runs on the image halved, which is the same pyramid without the doubled
  // octave (firstOctave = 0 in Lowe's terms), and keypoints are mapped back to full resolution.
  bool upsample = true;
  // SIFT with the grid describes every detected keypoint (detection and description share one
  // Gaussian pyramid) and the grid keeps max_features of them. When the caller expects more than
  // max_features + describe_kept_surplus x T detections (the previous frame's count; T = OpenCV's
  // thread count, which shares out the description but not the pyramid), detection, selection
  // and description of the kept keypoints only are run instead: one more pyramid (about 19 ms at
  // 640x480 doubled) against about 20 us per keypoint not described (docs/performance.md). The
  // keypoints and descriptors are the same either way; only the time differs. -1: never; >= -1.
  int describe_kept_surplus = 1000;
  bool root_sift = false;  // RootSIFT (Arandjelovic & Zisserman 2012): L1-normalise, square root
  // "sift" (default) or "orb": OpenCV's ORB (FAST corners on an 8-level 1.2x pyramid, rotated
  // BRIEF) as the speed option. Its 256 bits are unpacked into 256 floats of 0 or 1, so the L2
  // matchers and VLAD work unchanged (squared L2 = Hamming distance); it needs a vocabulary
  // trained on ORB descriptors (scenes/vocab/orb_k64.vocab). upsample, n_octave_layers,
  // contrast_threshold, edge_threshold, sigma and root_sift apply to SIFT only.
  std::string detector = "sift";
  // Robust depth (3D lifting): window of (2 r + 1)^2 pixels around the keypoint's pixel.
  int depth_window_radius = 2;  // r, px, 0..10
  int min_depth_support = 3;    // window pixels that must agree with the chosen depth, >= 1
  DiscontinuityOptions depth_consistency;  // when two depths in the window "agree"

  void Check() const;
  // "sift", "rootsift" or "orb": what the descriptors are (a vocabulary must match it).
  std::string DescriptorName() const;
  int DescriptorDim() const;  // 128 (SIFT) or 256 (ORB, unpacked bits)
};

// The robust depth at continuous pixel (u, v) of a CV_32FC1 depth image (metres, 0 = invalid): the
// median of the window depths that agree with the centre pixel's depth, or, when the centre has
// no depth, with the nearest (smallest) valid depth of the window. Returns 0 when fewer than
// min_depth_support pixels agree (the point stays 2D).
float RobustDepth(const cv::Mat& depth, double u, double v, const PointOptions& options);

struct PointResult {
  std::vector<PointMeasurement> points;
  cv::Mat descriptors;     // CV_32F, one row per point (PointOptions::DescriptorDim() floats)
  double detect_ms = 0.0;  // SIFT detection + description
  double lift_ms = 0.0;    // depth look-up and back-projection
  int detected = 0;        // keypoints the detector found, before the selection
  bool described_kept_only = false;  // the two-pass path of PointOptions::describe_kept_surplus
};

// bgr: CV_8UC3 (or CV_8UC1 grey); depth: CV_32FC1 metres, already sanitised (0 = invalid), or
// empty (all points 2D). expected_detections: how many keypoints the caller expects the detector
// to find (e.g. the previous frame's PointResult::detected; -1 = unknown), which picks the faster
// of two ways to the same result (PointOptions::describe_kept_surplus). Throws jr::Error on bad
// types or sizes.
PointResult ExtractPoints(const cv::Mat& bgr, const cv::Mat& depth, const Intrinsics& intrinsics,
                          const PointOptions& options, int expected_detections = -1);

// Indices of at most `budget` keypoints, strongest first: per cell of a cols x rows grid over the
// image its strongest up to budget / (cols * rows), then the strongest of the rest.
std::vector<int> SelectKeypointsOnGrid(const std::vector<cv::KeyPoint>& keypoints, cv::Size image,
                                       int cols, int rows, int budget);

// Converts SIFT descriptors (CV_32F rows) to RootSIFT in place.
void ToRootSift(cv::Mat& descriptors);

}  // namespace jr
