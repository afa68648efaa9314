// Written sequences carry exact ground truth: depth of frame i, back-projected with the written
// intrinsics and poses and re-projected into frame j, agrees with frame j's depth (static pixels
// with the camera poses, object pixels with the object poses), for every shipped scene.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "io/groundtruth.h"
#include "render/render_sequence.h"
#include "scene/scene.h"
#include "support/test_util.h"

namespace jr {
namespace {

struct Agreement {
  std::vector<double> static_err, object_err;
  std::map<int, std::vector<double>> per_object;
};

double Median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// Bilinear depth at (u, v) if the four neighbours are valid and carry the expected id.
bool SampleDepth(const cv::Mat& depth, const cv::Mat& mask, double u, double v, uint16_t id,
                 double* out) {
  const int u0 = static_cast<int>(std::floor(u)), v0 = static_cast<int>(std::floor(v));
  if (u0 < 0 || v0 < 0 || u0 + 1 >= depth.cols || v0 + 1 >= depth.rows) return false;
  const double a = u - u0, b = v - v0;
  double z = 0;
  for (int dv = 0; dv < 2; ++dv) {
    for (int du = 0; du < 2; ++du) {
      const float d = depth.at<float>(v0 + dv, u0 + du);
      if (d <= 0 || mask.at<uint16_t>(v0 + dv, u0 + du) != id) return false;
      z += d * (du ? a : 1 - a) * (dv ? b : 1 - b);
    }
  }
  *out = z;
  return true;
}

void CompareFrames(const Sequence& seq, const GroundTruth& gt, int i, int j, Agreement* agg) {
  const Intrinsics& K = seq.info().intrinsics;
  const RgbdFrame fi = seq.Load(i), fj = seq.Load(j);
  const cv::Mat mi = gt.LoadMask(i, K), mj = gt.LoadMask(j, K);
  const Rigid3 wci = *gt.world_from_camera[static_cast<size_t>(i)];
  const Rigid3 wcj = *gt.world_from_camera[static_cast<size_t>(j)];
  for (int v = 0; v < K.height; v += 2) {
    for (int u = 0; u < K.width; u += 2) {
      const double z = fi.depth.at<float>(v, u);
      if (z <= 0) continue;
      const uint16_t id = mi.at<uint16_t>(v, u);
      Eigen::Vector3d p_w = wci * K.Backproject(u, v, z);
      if (id != 0) {
        const Rigid3 woi = *gt.world_from_object.at(id)[static_cast<size_t>(i)];
        const Rigid3 woj = *gt.world_from_object.at(id)[static_cast<size_t>(j)];
        p_w = woj * (woi.Inverse() * p_w);
      }
      const Eigen::Vector3d p_cj = wcj.Inverse() * p_w;
      if (p_cj.z() <= 0.1) continue;
      const Eigen::Vector2d uv = K.Project(p_cj);
      double zj;
      if (!SampleDepth(fj.depth, mj, uv.x(), uv.y(), id, &zj)) continue;
      const double err = std::abs(zj - p_cj.z());
      if (id == 0)
        agg->static_err.push_back(err);
      else
        agg->per_object[id].push_back(err);
    }
  }
}

class ShippedSceneGt : public ::testing::TestWithParam<std::string> {};

TEST_P(ShippedSceneGt, ReprojectedDepthAgreesWithinOneMillimetre) {
  const auto scene_file = test::SourceDir() / "scenes" / (GetParam() + ".json");
  ASSERT_TRUE(std::filesystem::exists(scene_file)) << scene_file;
  const Scene scene = LoadScene(scene_file);
  test::TempDir tmp;
  RenderOptions opt;
  opt.noise = false;
  opt.progress = false;
  opt.step = std::max(1, scene.frames / 16);  // about 16 frames spread over the whole sequence
  RenderSequence(scene, tmp / "seq", opt);
  const Sequence seq = Sequence::Open(tmp / "seq");
  const GroundTruth gt = LoadGroundTruth(seq);
  ASSERT_GE(seq.NumFrames(), 2);
  Agreement agg;
  for (int i = 0; i + 1 < seq.NumFrames(); ++i) CompareFrames(seq, gt, i, i + 1, &agg);
  for (int i = 0; i + 2 < seq.NumFrames(); ++i) CompareFrames(seq, gt, i + 2, i, &agg);
  CompareFrames(seq, gt, seq.NumFrames() - 1, 0, &agg);
  ASSERT_GT(agg.static_err.size(), 10000u);
  const double med_static = Median(agg.static_err);
  EXPECT_LT(med_static, 1e-3) << "static median depth disagreement " << med_static << " m";
  RecordProperty("static_median_m", std::to_string(med_static));
  for (const auto& o : scene.objects) {
    auto it = agg.per_object.find(o.id);
    ASSERT_TRUE(it != agg.per_object.end() && it->second.size() > 200)
        << "object " << o.id << " has too few re-projected pixels";
    const double med = Median(it->second);
    EXPECT_LT(med, 1e-3) << "object " << o.id << " median depth disagreement " << med << " m";
    RecordProperty("object" + std::to_string(o.id) + "_median_m", std::to_string(med));
  }
}

INSTANTIATE_TEST_SUITE_P(AllShippedScenes, ShippedSceneGt,
                         ::testing::Values("paper_scene1_desk_discrete", "paper_scene2_robot_toy",
                                           "paper_scene3_office_two_instances",
                                           "two_objects_simultaneous", "object_dominant_view",
                                           "static_only"));

TEST(RenderDeterminism, SameSeedGivesIdenticalBytes) {
  const Scene scene = LoadScene(test::SourceDir() / "scenes" / "paper_scene1_desk_discrete.json");
  test::TempDir tmp;
  RenderOptions opt;
  opt.frames = 4;
  opt.progress = false;
  RenderSequence(scene, tmp / "a", opt);
  RenderSequence(scene, tmp / "b", opt);
  opt.seed = 999;
  RenderSequence(scene, tmp / "c", opt);
  size_t files = 0;
  bool any_diff_c = false;
  for (const auto& e : std::filesystem::recursive_directory_iterator(tmp / "a")) {
    if (!e.is_regular_file()) continue;
    const auto rel = std::filesystem::relative(e.path(), tmp / "a");
    ASSERT_TRUE(std::filesystem::exists(tmp / "b" / rel)) << rel;
    EXPECT_EQ(test::ReadFile(e.path()), test::ReadFile(tmp / "b" / rel)) << rel << " differs";
    any_diff_c |= test::ReadFile(e.path()) != test::ReadFile(tmp / "c" / rel);
    ++files;
  }
  EXPECT_GT(files, 15u);
  EXPECT_TRUE(any_diff_c) << "a different seed must change the noise";
}

TEST(RenderFailure, ExistingOutputIsNotOverwrittenWithoutForce) {
  const Scene scene = LoadScene(test::SourceDir() / "scenes" / "static_only.json");
  test::TempDir tmp;
  std::filesystem::create_directories(tmp / "seq");
  test::WriteFile(tmp / "seq" / "keep.txt", "precious");
  RenderOptions opt;
  opt.frames = 1;
  opt.progress = false;
  EXPECT_THROW(RenderSequence(scene, tmp / "seq", opt), Error);
  EXPECT_EQ(test::ReadFile(tmp / "seq" / "keep.txt"), "precious");
  opt.overwrite = true;
  RenderSequence(scene, tmp / "seq", opt);
  EXPECT_FALSE(std::filesystem::exists(tmp / "seq" / "keep.txt"));
  EXPECT_TRUE(std::filesystem::exists(tmp / "seq" / "sequence.json"));
  // No staging folders are left behind.
  for (const auto& e : std::filesystem::directory_iterator(tmp.path())) {
    EXPECT_EQ(e.path().filename().string().rfind(".partial-", 0), std::string::npos) << e.path();
  }
}

}  // namespace
}  // namespace jr
