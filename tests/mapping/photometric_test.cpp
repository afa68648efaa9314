// ScorePhotometric (mapping/photometric.h): a textured plane seen by a keyframe and by a frame
// from another pose, rendered exactly (ray-plane intersection, bilinear texture lookup).
#include "mapping/photometric.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "core/rng.h"

namespace jr {
namespace {

constexpr double kPlaneZ = 1.0;  // the plane z = 1 m of the map (= keyframe camera) frame

Intrinsics SmallCamera() {
  Intrinsics k;
  k.fx = k.fy = 160.0;
  k.cx = 79.5;
  k.cy = 59.5;
  k.width = 160;
  k.height = 120;
  return k;
}

// Keyframe image: smoothed noise as seen from the identity pose (the texture lives on the plane,
// in keyframe pixels).
cv::Mat Texture(uint64_t seed) {
  Rng rng(seed);
  cv::Mat t(120, 160, CV_32F);
  for (int v = 0; v < t.rows; ++v)
    for (int u = 0; u < t.cols; ++u) t.at<float>(v, u) = static_cast<float>(rng.Uniform(0, 255));
  cv::GaussianBlur(t, t, cv::Size(0, 0), 1.5);
  cv::normalize(t, t, 0, 255, cv::NORM_MINMAX);
  cv::Mat out;
  t.convertTo(out, CV_8U);
  return out;
}

// The plane seen from map_from_camera: each pixel's ray meets the plane; its intensity is the
// texture's there (bilinear), its depth the hit's z in this camera. Pixels whose hit falls outside
// the texture get depth 0.
void Render(const cv::Mat& texture, const Intrinsics& k, const Rigid3& map_from_camera,
            cv::Mat* image, cv::Mat* depth) {
  *image = cv::Mat(k.height, k.width, CV_8U, cv::Scalar(0));
  *depth = cv::Mat(k.height, k.width, CV_32F, cv::Scalar(0));
  const Eigen::Vector3d o = map_from_camera.translation;
  for (int v = 0; v < k.height; ++v) {
    for (int u = 0; u < k.width; ++u) {
      const Eigen::Vector3d dir = map_from_camera.R() * k.Ray(u, v);
      if (std::abs(dir.z()) < 1e-9) continue;
      const double s = (kPlaneZ - o.z()) / dir.z();
      if (s <= 0) continue;
      const Eigen::Vector2d uv = k.Project(o + s * dir);
      if (uv.x() < 0 || uv.y() < 0 || uv.x() > texture.cols - 1.001 ||
          uv.y() > texture.rows - 1.001)
        continue;
      cv::Mat px;
      cv::getRectSubPix(texture, cv::Size(1, 1), cv::Point2f(uv.x(), uv.y()), px, CV_32F);
      image->at<uint8_t>(v, u) = cv::saturate_cast<uint8_t>(px.at<float>(0, 0));
      depth->at<float>(v, u) = static_cast<float>((map_from_camera.Inverse() * (o + s * dir)).z());
    }
  }
}

class Photometric : public ::testing::Test {
 protected:
  void SetUp() override {
    o_.blur_sigma_px = 1.0;
    o_.pixel_stride = 2;
    o_.min_pixels = 200;
    texture_ = Texture(3);
    // Keyframe 0 near the frame (not at the map origin, so that a wrong composition of the poses
    // would carry the pixels elsewhere); keyframe 1 40 cm to the side, seeing less of the frame's
    // part of the plane: keyframe 0 decides.
    const Rigid3 kf_poses[2] = {
        Rigid3(Eigen::Quaterniond(Eigen::AngleAxisd(5 * M_PI / 180, Eigen::Vector3d::UnitX())),
               Eigen::Vector3d(-0.04, 0.03, 0.02)),
        Rigid3(Eigen::Quaterniond::Identity(), Eigen::Vector3d(-0.4, 0.0, 0.0))};
    for (int i = 0; i < 2; ++i) {
      Keyframe kf;
      kf.id = i;
      kf.map_from_camera = kf_poses[i];
      cv::Mat image;
      Render(texture_, k_, kf.map_from_camera, &image, &kf.depth);
      kf.image = PhotometricImage(image, o_);
      map_.mutable_keyframes().push_back(kf);
    }
    // The frame: 6 cm to the side, 4 cm closer, turned 8 deg about the vertical.
    truth_ = Rigid3(Eigen::Quaterniond(Eigen::AngleAxisd(8 * M_PI / 180, Eigen::Vector3d::UnitY())),
                    Eigen::Vector3d(0.06, 0.0, 0.04));
    cv::Mat image;
    Render(texture_, k_, truth_, &image, &depth_);
    image_ = PhotometricImage(image, o_);
    labels_ = cv::Mat(k_.height, k_.width, CV_32S, cv::Scalar(0));
  }
  PhotometricScore Score(const Rigid3& pose, const std::vector<int>& segments = {0}) const {
    return ScorePhotometric(image_, depth_, labels_, segments, k_, pose, map_, o_);
  }
  Intrinsics k_ = SmallCamera();
  PhotometricOptions o_;
  cv::Mat texture_, image_, depth_, labels_;
  Map map_{1};
  Rigid3 truth_;
};

TEST_F(Photometric, TheTruePoseLinesTheTexturesUp) {
  const PhotometricScore s = Score(truth_);
  ASSERT_TRUE(s.verdict());
  EXPECT_EQ(s.keyframe, 0);
  EXPECT_GT(s.pixels, 1500);
  EXPECT_GT(s.ncc, 0.9);
  // Through keyframe 1 alone the same pose also lines the textures up, over fewer pixels.
  Map far{3};
  far.mutable_keyframes().push_back(map_.keyframes()[1]);
  const PhotometricScore f = ScorePhotometric(image_, depth_, labels_, {0}, k_, truth_, far, o_);
  ASSERT_TRUE(f.verdict());
  EXPECT_EQ(f.keyframe, 1);
  EXPECT_LT(f.pixels, s.pixels);
  EXPECT_GT(f.ncc, 0.9);
  // Keyframes keep their images cropped to their own pixels (Keyframe::image_origin). A crop
  // scores exactly as the whole images with the depth outside the crop zeroed.
  const cv::Rect box(30, 20, 90, 70);
  Keyframe zeroed = map_.keyframes()[0];
  zeroed.depth = cv::Mat(zeroed.depth.size(), CV_32F, cv::Scalar(0));
  map_.keyframes()[0].depth(box).copyTo(zeroed.depth(box));
  Keyframe crop = map_.keyframes()[0];
  crop.image = crop.image(box).clone();
  crop.depth = crop.depth(box).clone();
  crop.image_origin = box.tl();
  Map a{5}, b{6};
  a.mutable_keyframes().push_back(zeroed);
  b.mutable_keyframes().push_back(crop);
  const PhotometricScore za = ScorePhotometric(image_, depth_, labels_, {0}, k_, truth_, a, o_);
  const PhotometricScore cb = ScorePhotometric(image_, depth_, labels_, {0}, k_, truth_, b, o_);
  ASSERT_TRUE(za.verdict());
  EXPECT_LT(za.pixels, s.pixels);
  EXPECT_EQ(cb.pixels, za.pixels);
  EXPECT_EQ(cb.ncc, za.ncc);
  EXPECT_GT(cb.ncc, 0.9);
}

// Turned 180 deg about the optical axis, the frame's pixels land on the plane at the same depth
// (co-visible) but on another part of its texture; shifted by 3 cm they land a few texture blobs
// off.
TEST_F(Photometric, WrongPosesOnTheSameSurfaceDoNotCorrelate) {
  const Rigid3 turned =
      truth_ * Rigid3(Eigen::Quaterniond(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitZ())),
                      Eigen::Vector3d::Zero());
  const PhotometricScore t = Score(turned);
  ASSERT_TRUE(t.verdict());
  EXPECT_LT(std::abs(t.ncc), 0.3);
  const Rigid3 shifted(truth_.rotation, truth_.translation + Eigen::Vector3d(0.03, 0.0, 0.0));
  const PhotometricScore s = Score(shifted);
  ASSERT_TRUE(s.verdict());
  EXPECT_LT(s.ncc, 0.5);
  EXPECT_GT(Score(truth_).ncc - s.ncc, 0.4);
}

// A pose that puts the pixels 10 cm in front of the surface the keyframe saw: not co-visible, no
// verdict; nor without pixels of the given segments, or without keyframe images.
TEST_F(Photometric, NoVerdictWithoutCoVisiblePixels) {
  const Rigid3 in_front(truth_.rotation, truth_.translation + Eigen::Vector3d(0.0, 0.0, -0.1));
  EXPECT_FALSE(Score(in_front).verdict());
  EXPECT_FALSE(Score(truth_, {5}).verdict());
  EXPECT_FALSE(Score(truth_, {}).verdict());
  Map bare{2};
  bare.mutable_keyframes() = map_.keyframes();
  for (Keyframe& kf : bare.mutable_keyframes()) kf.image = cv::Mat();
  EXPECT_FALSE(ScorePhotometric(image_, depth_, labels_, {0}, k_, truth_, bare, o_).verdict());
}

// A face without texture: the same plane with its texture faded to 3 grey levels, in the frame,
// in the keyframe, or in both. The keyframe that decides is the same in every case.
// - Both faint: no verdict, whatever the NCC (with min_contrast 0 the same pixels give one).
// - Only the frame's side faint: no verdict either (the frame's face says nothing).
// - Only the keyframe's side faint: a verdict, against the pose (a textured face carried onto
//   where the keyframe saw none).
TEST_F(Photometric, AFaceWithoutTextureGivesNoVerdictAndCannotPassAPose) {
  cv::Mat faint;
  texture_.convertTo(faint, CV_8U, 3.0 / 255.0, 126.0);
  Map flat{4};
  Keyframe kf = map_.keyframes()[0];
  cv::Mat image;
  Render(faint, k_, kf.map_from_camera, &image, &kf.depth);
  kf.image = PhotometricImage(image, o_);
  flat.mutable_keyframes().push_back(kf);
  cv::Mat depth;
  Render(faint, k_, truth_, &image, &depth);
  const cv::Mat frame = PhotometricImage(image, o_);

  const PhotometricScore both = ScorePhotometric(frame, depth, labels_, {0}, k_, truth_, flat, o_);
  EXPECT_EQ(both.keyframe, 0);
  EXPECT_GT(both.pixels, 1500);
  EXPECT_LT(both.frame_contrast, o_.min_contrast);
  EXPECT_LT(both.keyframe_contrast, o_.min_contrast);
  EXPECT_FALSE(both.verdict());
  EXPECT_FALSE(both.Agrees(-1.0));
  PhotometricOptions any = o_;
  any.min_contrast = 0.0;
  EXPECT_TRUE(ScorePhotometric(frame, depth, labels_, {0}, k_, truth_, flat, any).verdict());

  const PhotometricScore frame_flat =
      ScorePhotometric(frame, depth, labels_, {0}, k_, truth_, map_, o_);
  EXPECT_EQ(frame_flat.keyframe, 0);
  EXPECT_LT(frame_flat.frame_contrast, o_.min_contrast);
  EXPECT_GT(frame_flat.keyframe_contrast, 4 * o_.min_contrast);
  EXPECT_FALSE(frame_flat.verdict());

  const PhotometricScore kf_flat =
      ScorePhotometric(image_, depth_, labels_, {0}, k_, truth_, flat, o_);
  EXPECT_EQ(kf_flat.keyframe, 0);
  EXPECT_GT(kf_flat.frame_contrast, 4 * o_.min_contrast);
  EXPECT_LT(kf_flat.keyframe_contrast, o_.min_contrast);
  EXPECT_TRUE(kf_flat.verdict());
  EXPECT_FALSE(kf_flat.Agrees(-1.0));

  // Textured on both sides, the true pose agrees.
  const PhotometricScore textured = Score(truth_);
  EXPECT_TRUE(textured.Agrees(0.9));
  EXPECT_FALSE(textured.Agrees(textured.ncc + 0.01));
}

// A keyframe that saw a plain part of the frame's surface does not hide one that saw a textured
// part. The frame sees the plane with its texture faded to 3 grey levels left of texture column
// 80 and whole right of it. Keyframe "plain" keeps keyframe 0's depth on its columns 0-59 only
// (about texture columns 0-66: the frame's faint part), keyframe "textured" on columns 100-159
// of rows 0-25 only: fewer co-visible pixels, all on the frame's textured part.
TEST_F(Photometric, AKeyframeOnAPlainPartDoesNotHideATexturedOne) {
  cv::Mat half;
  texture_.convertTo(half, CV_8U, 3.0 / 255.0, 126.0);
  texture_.colRange(80, texture_.cols).copyTo(half.colRange(80, half.cols));
  cv::Mat image, depth;
  Render(half, k_, truth_, &image, &depth);
  const cv::Mat frame = PhotometricImage(image, o_);
  Keyframe plain = map_.keyframes()[0], textured = map_.keyframes()[0];
  plain.id = 0;
  textured.id = 1;
  plain.depth = cv::Mat(plain.depth.size(), CV_32F, cv::Scalar(0));
  map_.keyframes()[0].depth.colRange(0, 60).copyTo(plain.depth.colRange(0, 60));
  textured.depth = cv::Mat(textured.depth.size(), CV_32F, cv::Scalar(0));
  const cv::Rect top_right(100, 0, 60, 26);
  map_.keyframes()[0].depth(top_right).copyTo(textured.depth(top_right));
  // Each alone: the plain one has more pixels and no verdict; the textured one agrees.
  Map p{7}, t{8}, both{9};
  p.mutable_keyframes().push_back(plain);
  t.mutable_keyframes().push_back(textured);
  const PhotometricScore sp = ScorePhotometric(frame, depth, labels_, {0}, k_, truth_, p, o_);
  const PhotometricScore st = ScorePhotometric(frame, depth, labels_, {0}, k_, truth_, t, o_);
  ASSERT_EQ(sp.keyframe, 0);
  ASSERT_EQ(st.keyframe, 1);
  ASSERT_GT(sp.pixels, st.pixels);
  ASSERT_FALSE(sp.verdict());
  ASSERT_TRUE(st.Agrees(0.9));
  // Together, in either order, the textured one decides.
  both.mutable_keyframes() = {plain, textured};
  const PhotometricScore ab = ScorePhotometric(frame, depth, labels_, {0}, k_, truth_, both, o_);
  both.mutable_keyframes() = {textured, plain};
  const PhotometricScore ba = ScorePhotometric(frame, depth, labels_, {0}, k_, truth_, both, o_);
  for (const PhotometricScore& s : {ab, ba}) {
    EXPECT_EQ(s.keyframe, 1);
    EXPECT_EQ(s.pixels, st.pixels);
    EXPECT_EQ(s.ncc, st.ncc);
    EXPECT_TRUE(s.Agrees(0.9));
  }
  // Both sides textured everywhere: the most pixels decides, as before.
  const PhotometricScore whole = Score(truth_);
  EXPECT_EQ(whole.keyframe, 0);
}

TEST_F(Photometric, BadInputIsAClearError) {
  EXPECT_THROW(ScorePhotometric(image_, cv::Mat(depth_.size(), CV_16U, cv::Scalar(0)), labels_, {0},
                                k_, truth_, map_, o_),
               Error);
  PhotometricOptions bad = o_;
  bad.pixel_stride = 0;
  EXPECT_THROW(ScorePhotometric(image_, depth_, labels_, {0}, k_, truth_, map_, bad), Error);
  EXPECT_THROW(PhotometricImage(cv::Mat(4, 4, CV_32F), o_), Error);
  bad = o_;
  bad.blur_sigma_px = std::numeric_limits<double>::infinity();
  EXPECT_THROW(bad.Check(), Error);
  bad = o_;
  bad.min_contrast = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(bad.Check(), Error);
}

}  // namespace
}  // namespace jr
