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
#include <algorithm>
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
  // Initial blocks use the tighter T_block(Z) = (mse_k_sigma sigma_Z(Z) + block_mse_eps_m)^2: a
  // 10 px block is one surface or none. With the merge eps, a block straddling a small depth
  // step (a few rows of a table edge over a leg 2.5 cm behind it, below the discontinuity
  // threshold) passes and bridges the two surfaces; pure noise stays near sigma_Z^2.
  double block_mse_eps_m = 0.001;  // m, >= 0
  // Two neighbouring blocks are not joined when the mean distance of each one's border line to the
  // other's plane exceeds block_step_k_sigma sigma_Z(Z) + block_step_eps_m (a step between
  // parallel surfaces; the line mean has noise sigma_Z / sqrt(block_size)). 0 disables the test.
  // A complete block is rejected when the second difference of its row (or column) means of
  // inverse depth exceeds block_bend_k_sigma times its noise: a step or a crease inside the block
  // (on a plane 1/z is affine in the pixel coordinates). 0 disables the test.
  double block_bend_k_sigma = 5.0;  // >= 0
  // Second differences over 1..block_bend_max_span lines (a crease's slope change adds up over s
  // lines, the noise does not). 3 also catches a leg's 2-3 px grazing side face (robot_toy legs
  // 2.2 -> < 1 deg) but rejects more blocks of far grazing planes: the office scene's far table
  // top stopped being a plane and its small box lost its pure segment. Default 1.
  int block_bend_max_span = 1;        // [1, (block_size - 1) / 2]
  double block_step_k_sigma = 3.0;    // >= 0
  double block_step_eps_m = 0.002;    // m, >= 0
  double max_merge_angle_deg = 45.0;  // nodes whose normals differ more never merge, (0, 180]
  // Normal test on the parts of a merge: each node's own normal (noise scatter removed) must lie
  // within merge_normal_k_sigma sigma_n + merge_normal_eps_deg of the union's, where sigma_n =
  // sigma_Z(Z) / sqrt(N lambda_mid) is the node's normal uncertainty (N points, lambda_mid its
  // smaller in-plane variance). The MSE thresholds cannot tell a small block of a gently curved
  // surface from a plane (at 1.3 m a 10 px block tilted 30 deg still fits within mse_eps_m); its
  // normal can: sigma_n of such a block is ~2 deg. 0 disables the test.
  double merge_normal_k_sigma = 4.0;  // >= 0
  double merge_normal_eps_deg = 2.0;  // >= 0
  // Merge test on the parts, not only the union: each of the two nodes must fit the merged plane
  // (mean squared distance <= T at its own depth). The union's MSE alone lets a node grow block by
  // block across a small depth step between parallel surfaces (a table's front edge and a leg
  // face 2.5 cm behind it: 10 sigma_Z at 1.3 m, yet one block barely moves a long strip's MSE).
  bool merge_part_test = true;
  int min_plane_pixels = 800;  // planes with fewer inlier pixels are dropped, >= 1
  bool refine = true;          // phase 3 (pixel-level refinement); off: block-level masks
  // Pixels join a plane only within this many blocks of its block-level region (-1: anywhere
  // connected). Unbounded growth follows surfaces that touch the plane tangentially.
  int refine_reach_blocks = 1;
  double refine_k_sigma = 3.0;  // a pixel joins a plane within refine_k_sigma sigma_Z(Z), > 0
  // PlaneResult::support_pixels: the unlabelled pixels connected to a plane (no depth
  // discontinuity) through pixels within support_k_sigma sigma_Z of its final plane. 0: off.
  double support_k_sigma = 3.0;  // >= 0
  // Growth (refine_...) and band (support_...) thresholds in units of the distance noise
  // sigma_Z clamp(|n.r|, noise_along_normal_min, 1) instead of sigma_Z (n: the plane's normal,
  // r = (rx, ry, 1): a point moves by dz r when its depth does; |n.r| = |d| / Z on the plane, small
  // on floors and walls seen at grazing angles). The refinement's release of labelled pixels keeps
  // sigma_Z: with the tighter limit there, a grazing wall's refit followed its own tilt
  // (two_objects side wall 0.15 -> 0.29 deg, 3 -> 15 mm at the origin). On by default: with both
  // on, the office's small far box keeps its base (front-end coverage 0.632 -> 0.827); the growth
  // limit alone gives 0.648 and the band alone 0.728 (docs/frontend.md).
  bool refine_noise_along_normal = true;
  bool support_noise_along_normal = true;
  double noise_along_normal_min = 0.25;  // (0, 1]
  // Growth into a free pixel also needs colour continuity: the largest per-channel difference
  // (0-255) between the pixel and the plane pixel it grows from at most this (a curved object
  // touching a plane tangentially, or a face of it coplanar with the plane, is usually another
  // colour: the robot toy's belly band and hoof on the table edge, plane purity 0.933 -> 0.991 on
  // the uncorrected scene; 25-35 all do that, 40 does not; docs/frontend.md). Used only with the
  // colour image (ExtractPlanes' `bgr`; without one the growth is depth-only); 0 = off.
  double refine_max_color_step = 35.0;  // >= 0

  // Final check on each refined plane: its MSE must not exceed max_rms_k_sigma^2 times the mean
  // sigma_Z^2 of its pixels plus rms_eps_m^2. The merge threshold's eps lets gently curved
  // surfaces (a ball, a cushion) grow into facets; their misfit is well above the noise, and
  // they are better left to the depth segments than reported as planes. 0 disables the check.
  // Final fit: remove the expected Kinect noise scatter mean(sigma_Z^2 r r^T) from each plane's
  // covariance (a consistent fit under depth noise along the rays; plain total least squares
  // tilts far planes seen at grazing angles by degrees). Turn off for noise-free depth.
  bool debias_noise = true;
  // AHC's block and union fits with the same noise removal (one depth per node): without it the
  // fits of small nodes beyond about 4 m turn edge-on and the part test cuts far walls into
  // tilted pieces (planes.cpp, FitNode).
  bool debias_merge = true;
  // Fit each plane (refinement pass 2 and the final fit) to its pixels inside its block-level
  // region only; the pixels grown beyond it are inliers but do not move the plane.
  bool fit_block_region_only = true;
  double max_rms_k_sigma = 1.5;  // >= 0
  double rms_eps_m = 0.0015;     // m, >= 0

  void Check() const;
  double MseThreshold(double z_m) const {
    const double s = mse_k_sigma * DepthSigma(z_m) + mse_eps_m;
    return s * s;
  }
  double BlockMseThreshold(double z_m) const {
    const double s = mse_k_sigma * DepthSigma(z_m) + std::min(block_mse_eps_m, mse_eps_m);
    return s * s;
  }
};

struct PlaneResult {
  std::vector<PlaneMeasurement> planes;  // sorted by pixel count, largest first
  cv::Mat labels;                        // CV_32S per pixel: plane index or -1
  // Pixel indices (v * width + u, ascending) of the planes' noise bands: unlabelled pixels
  // connected to a plane through pixels within support_k_sigma sigma_Z of it
  // (PlaneOptions::support_k_sigma). The depth segments skip them.
  std::vector<int> support_pixels;
  int num_blocks = 0;        // blocks in the grid
  int num_valid_blocks = 0;  // blocks that became graph nodes
  double init_ms = 0.0, merge_ms = 0.0, refine_ms = 0.0;
};

// Scratch buffers reused across calls (a frame's worth of per-pixel arrays): passing the same
// workspace for every frame avoids re-allocating and page-faulting ~5 MB per frame. Not shared
// between threads.
struct PlaneWorkspace {
  std::vector<float> z, best;
  std::vector<int> labels, queue;
};

// depth: CV_32FC1 in metres (0 / NaN / inf = invalid), already limited to the working range.
// An empty or all-invalid depth image gives no planes. Throws jr::Error on a bad type or a size
// that disagrees with the intrinsics. bgr (CV_8UC3, the depth's size, or empty) is used only by
// refine_max_color_step.
PlaneResult ExtractPlanes(const cv::Mat& depth, const Intrinsics& intrinsics,
                          const PlaneOptions& options, PlaneWorkspace* workspace = nullptr,
                          const cv::Mat& bgr = cv::Mat());

}  // namespace jr
