#pragma once
// Plane measurements by agglomerative hierarchical clustering (AHC) on the organised point cloud,
// after Feng, Taguchi and Kamat, "Fast plane extraction in organized point clouds using
// agglomerative hierarchical clustering", ICRA 2014 (the method the paper uses, "Methodology").
//
// Three phases, each timed:
//  1. init:   the depth image is cut into blocks; a block becomes a graph node unless it has
//             missing depth, a depth discontinuity or a plane-fit MSE above the threshold;
//             4-neighbouring nodes are joined by edges.
//  2. merge:  the node with the smallest plane-fit MSE is merged with the neighbour whose union
//             fits a plane best (running first and second moments make each test O(1)); when
//             even that union fails the MSE threshold the node is final, and becomes a plane if
//             it holds enough pixels.
//  3. refine: each plane loses its boundary blocks; the lost and the unassigned pixels are then
//             grown from the planes' cores, pixel by pixel, to the plane they are closest to when
//             that distance is below k sigma_Z(Z); planes are re-fitted to their final pixels.
// The MSE threshold grows with depth, T(Z) = (k sigma_Z(Z) + eps)^2 (Feng et al. use the same
// form), so that far planes, whose points are noisier, still merge.
//
// Frame: the camera's optical frame. Each plane is n.x + d = 0 with |n| = 1 and d > 0 (the normal
// points towards the camera).
#include <opencv2/core/mat.hpp>
#include <vector>

#include "frontend/depth_util.h"
#include "frontend/types.h"
#include "geometry/camera.h"

namespace jr {

struct PlaneOptions {
  int block_size = 10;                 // px, side of the initial square blocks, 3..64
  int max_missing_per_block = 0;       // pixels without depth a block may have (Feng et al.: 0)
  DiscontinuityOptions discontinuity;  // neighbouring pixels this far apart split a block
  double mse_k_sigma = 1.6;            // T(Z) = (mse_k_sigma sigma_Z(Z) + mse_eps_m)^2, >= 0
  double mse_eps_m = 0.004;            // m, >= 0
  double max_merge_angle_deg = 45.0;   // nodes whose normals differ more never merge, (0, 180]
  int min_plane_pixels = 800;          // planes with fewer inlier pixels are dropped, >= 1
  bool refine = true;                  // phase 3 (pixel-level refinement); off: block-level masks
  double refine_k_sigma = 3.0;  // a pixel joins a plane within refine_k_sigma sigma_Z(Z), > 0

  // Final check on each refined plane: its MSE must not exceed max_rms_k_sigma^2 times the mean
  // sigma_Z^2 of its pixels plus rms_eps_m^2. The merge threshold's eps lets gently curved
  // surfaces (a ball, a cushion) grow into facets; their misfit is well above the noise, and
  // they are better left to the depth segments than reported as planes. 0 disables the check.
  // Final fit: remove the expected Kinect noise scatter mean(sigma_Z^2 r r^T) from each plane's
  // covariance (a consistent fit under depth noise along the rays; plain total least squares
  // tilts far planes seen at grazing angles by degrees). Turn off for noise-free depth.
  bool debias_noise = true;
  double max_rms_k_sigma = 1.5;  // >= 0
  double rms_eps_m = 0.0015;     // m, >= 0

  void Check() const;
  double MseThreshold(double z_m) const {
    const double s = mse_k_sigma * DepthSigma(z_m) + mse_eps_m;
    return s * s;
  }
};

struct PlaneResult {
  std::vector<PlaneMeasurement> planes;  // sorted by pixel count, largest first
  cv::Mat labels;                        // CV_32S per pixel: plane index or -1
  int num_blocks = 0;                    // blocks in the grid
  int num_valid_blocks = 0;              // blocks that became graph nodes
  double init_ms = 0.0, merge_ms = 0.0, refine_ms = 0.0;
};

// Scratch buffers reused across calls (a frame's worth of per-pixel arrays): passing the same
// workspace for every frame avoids re-allocating and page-faulting ~5 MB per frame. Not shared
// between threads.
struct PlaneWorkspace {
  std::vector<float> z, best;
  std::vector<int> labels, queue;
  std::vector<unsigned char> core;
};

// depth: CV_32FC1 in metres (0 / NaN / inf = invalid), already limited to the working range.
// An empty or all-invalid depth image gives no planes. Throws jr::Error on a bad type or a size
// that disagrees with the intrinsics.
PlaneResult ExtractPlanes(const cv::Mat& depth, const Intrinsics& intrinsics,
                          const PlaneOptions& options, PlaneWorkspace* workspace = nullptr);

}  // namespace jr
