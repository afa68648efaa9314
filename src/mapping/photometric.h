#pragma once
// Photometric verification of an object-map pose (beyond the paper): the frame's pixels of given
// segments, lifted with the frame's depth, are carried by a pose hypothesis into a keyframe of the
// map that kept its (smoothed) intensity and depth images, and compared there by normalised cross
// correlation. A right pose lines the textures up; a box's symmetric wrong poses (the planes and
// the few SIFT inliers of a face seen 50 degrees off agree with them as well) carry the pixels to
// another face's texture, or to where the keyframe saw something else. docs/pipeline.md.
#include <opencv2/core/mat.hpp>
#include <vector>

#include "geometry/camera.h"
#include "geometry/rigid3.h"
#include "mapping/map.h"

namespace jr {

struct PhotometricOptions {
  int pixel_stride = 3;             // every stride-th pixel of the segments in u and v, >= 1
  double max_depth_diff_m = 0.015;  // co-visibility: the keyframe's depth agrees within this, > 0
  int min_pixels = 300;             // co-visible pixels for a verdict, >= 2
  double blur_sigma_px = 3.0;       // Gaussian smoothing of the intensities, >= 0
  // Texture (the standard deviation of the intensities, grey levels, after the blur): the frame's
  // side needs this for a verdict, the keyframe's side for a verdict for the pose. On a face
  // without texture the NCC is noise, and would veto or pass a pose at random.
  double min_contrast = 6.0;  // [0, 127.5] (an 8-bit standard deviation is at most 127.5)
  void Check() const;
};

// An intensity image as the check compares it: grey, smoothed with blur_sigma_px, CV_8U.
cv::Mat PhotometricImage(const cv::Mat& bgr_or_gray, const PhotometricOptions& options);

struct PhotometricScore {
  int pixels = 0;            // co-visible pixels in the keyframe that decided
  double ncc = 0.0;          // their normalised cross correlation, [-1, 1]; 0 if none decided
  KeyframeId keyframe = -1;  // the keyframe that decided (ScorePhotometric), -1 if none
  // The standard deviation of each side's intensities over those pixels (grey levels), and
  // whether it reaches PhotometricOptions::min_contrast.
  double frame_contrast = 0.0, keyframe_contrast = 0.0;
  bool frame_textured = false, keyframe_textured = false;
  // A verdict: a keyframe decided and the frame's side has texture (a face without texture says
  // nothing: its NCC is noise).
  bool verdict() const { return keyframe >= 0 && frame_textured; }
  // The verdict is for the pose: the textures line up (NCC >= min_ncc), and the keyframe's side
  // has texture too. A textured face carried onto where the keyframe saw none (a box's plain
  // face) is a verdict against.
  bool Agrees(double min_ncc) const { return verdict() && keyframe_textured && ncc >= min_ncc; }
};

// The pixels of `frame_labels` (CV_32S) equal to one of `segments`, with positive depth in
// `frame_depth` (CV_32F, metres), mapped by map_from_camera into every keyframe of `map` holding
// an image and a depth (Keyframe::image, Keyframe::depth). Among the keyframes with min_pixels
// co-visible pixels (projected inside it, its depth within max_depth_diff_m), the one with the
// most decides, but one whose co-visible pixels have min_contrast on the frame's side comes before
// those without (which give no verdict): a keyframe that saw a plain part of the frame's surface
// hides no textured one.
// `frame_image` is PhotometricImage of the frame.
PhotometricScore ScorePhotometric(const cv::Mat& frame_image, const cv::Mat& frame_depth,
                                  const cv::Mat& frame_labels, const std::vector<int>& segments,
                                  const Intrinsics& camera, const Rigid3& map_from_camera,
                                  const Map& map, const PhotometricOptions& options);

}  // namespace jr
