#include "mapping/photometric.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "core/error.h"

namespace jr {

void PhotometricOptions::Check() const {
  JR_CHECK(pixel_stride >= 1, "PhotometricOptions.pixel_stride must be >= 1, got ", pixel_stride);
  JR_CHECK(max_depth_diff_m > 0.0, "PhotometricOptions.max_depth_diff_m must be > 0, got ",
           max_depth_diff_m);
  JR_CHECK(min_pixels >= 2, "PhotometricOptions.min_pixels must be >= 2, got ", min_pixels);
  JR_CHECK(blur_sigma_px >= 0.0 && blur_sigma_px <= 50.0,
           "PhotometricOptions.blur_sigma_px must be in [0, 50], got ", blur_sigma_px);
  JR_CHECK(min_contrast >= 0.0 && min_contrast <= 127.5,
           "PhotometricOptions.min_contrast must be in [0, 127.5], got ", min_contrast);
  JR_CHECK(std::isfinite(max_depth_diff_m), "PhotometricOptions.max_depth_diff_m must be finite");
}

cv::Mat PhotometricImage(const cv::Mat& bgr_or_gray, const PhotometricOptions& options) {
  JR_CHECK(
      bgr_or_gray.depth() == CV_8U && (bgr_or_gray.channels() == 1 || bgr_or_gray.channels() == 3),
      "PhotometricImage: needs an 8-bit grey or BGR image, got type ", bgr_or_gray.type());
  cv::Mat gray;
  if (bgr_or_gray.channels() == 3) {
    cv::cvtColor(bgr_or_gray, gray, cv::COLOR_BGR2GRAY);
  } else {
    gray = bgr_or_gray.clone();
  }
  if (options.blur_sigma_px > 0.0) {
    cv::GaussianBlur(gray, gray, cv::Size(0, 0), options.blur_sigma_px, options.blur_sigma_px,
                     cv::BORDER_REPLICATE);
  }
  return gray;
}

PhotometricScore ScorePhotometric(const cv::Mat& frame_image, const cv::Mat& frame_depth,
                                  const cv::Mat& frame_labels, const std::vector<int>& segments,
                                  const Intrinsics& camera, const Rigid3& map_from_camera,
                                  const Map& map, const PhotometricOptions& options) {
  options.Check();
  PhotometricScore best;
  if (segments.empty() || frame_image.empty() || frame_depth.empty() || frame_labels.empty()) {
    return best;
  }
  JR_CHECK(frame_image.type() == CV_8U && frame_depth.type() == CV_32F &&
               frame_labels.type() == CV_32S && frame_image.size() == frame_depth.size() &&
               frame_image.size() == frame_labels.size(),
           "ScorePhotometric: needs a CV_8U image, CV_32F depth and CV_32S labels of one size (got "
           "types ",
           frame_image.type(), ", ", frame_depth.type(), ", ", frame_labels.type(), " and sizes ",
           frame_image.cols, "x", frame_image.rows, ", ", frame_depth.cols, "x", frame_depth.rows,
           ", ", frame_labels.cols, "x", frame_labels.rows, ")");
  struct Sample {
    Eigen::Vector3d p;  // in the frame's camera
    double intensity;
  };
  std::vector<Sample> samples;
  const int stride = options.pixel_stride;
  for (int v = 0; v < frame_labels.rows; v += stride) {
    const int* lab = frame_labels.ptr<int>(v);
    const float* z = frame_depth.ptr<float>(v);
    const uint8_t* g = frame_image.ptr<uint8_t>(v);
    for (int u = 0; u < frame_labels.cols; u += stride) {
      if (!(z[u] > 0.f) || lab[u] < 0) continue;
      bool in = false;
      for (int s : segments) in = in || s == lab[u];
      if (in) samples.push_back({camera.Backproject(u, v, z[u]), static_cast<double>(g[u])});
    }
  }
  if (static_cast<int>(samples.size()) < options.min_pixels) return best;
  for (const Keyframe& kf : map.keyframes()) {
    if (kf.image.empty() || kf.depth.empty()) continue;
    JR_CHECK(
        kf.image.type() == CV_8U && kf.depth.type() == CV_32F && kf.image.size() == kf.depth.size(),
        "ScorePhotometric: keyframe ", kf.id, " needs a CV_8U image and CV_32F depth of one size");
    const Rigid3 kf_from_camera = kf.map_from_camera.Inverse() * map_from_camera;
    int n = 0;
    double sa = 0, sb = 0, saa = 0, sbb = 0, sab = 0;
    for (const Sample& s : samples) {
      const Eigen::Vector3d p = kf_from_camera * s.p;
      if (p.z() <= 0.05) continue;
      const Eigen::Vector2d uv = camera.Project(p);
      if (!(std::abs(uv.x()) < 1e6 && std::abs(uv.y()) < 1e6)) continue;  // far off (or NaN)
      // The keyframe's images are cropped (Keyframe::image_origin).
      const int u = static_cast<int>(std::lround(uv.x())) - kf.image_origin.x;
      const int v = static_cast<int>(std::lround(uv.y())) - kf.image_origin.y;
      if (u < 0 || v < 0 || u >= kf.depth.cols || v >= kf.depth.rows) continue;
      const float zk = kf.depth.at<float>(v, u);
      if (!(zk > 0.f) || std::abs(zk - p.z()) > options.max_depth_diff_m) continue;
      const double a = s.intensity, b = kf.image.at<uint8_t>(v, u);
      ++n;
      sa += a, sb += b, saa += a * a, sbb += b * b, sab += a * b;
    }
    if (n < options.min_pixels) continue;
    PhotometricScore score;
    score.pixels = n;
    score.keyframe = kf.id;
    const double va = saa - sa * sa / n, vb = sbb - sb * sb / n;
    score.ncc = va > 0 && vb > 0 ? (sab - sa * sb / n) / std::sqrt(va * vb) : 0.0;
    score.frame_contrast = std::sqrt(std::max(0.0, va) / n);
    score.keyframe_contrast = std::sqrt(std::max(0.0, vb) / n);
    score.frame_textured = score.frame_contrast >= options.min_contrast;
    score.keyframe_textured = score.keyframe_contrast >= options.min_contrast;
    // A keyframe that sees a textured part of the frame's pixels decides before one that sees
    // more of them, all without texture (that one gives no verdict); then the most pixels.
    const bool better = best.keyframe < 0 || (score.frame_textured && !best.frame_textured) ||
                        (score.frame_textured == best.frame_textured && n > best.pixels);
    if (better) best = score;
  }
  return best;
}

}  // namespace jr
