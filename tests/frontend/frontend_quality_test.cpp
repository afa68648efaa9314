// The front-end scorer (eval/frontend_quality.h): the true planes of a scene description, and the
// acceptance numbers of the front end on a few frames of a shipped scene rendered by the
// jointrecon binary (noisy + noise-free) into a temporary folder.
#include "eval/frontend_quality.h"

#include <gtest/gtest.h>

#include <cmath>

#include "frontend/frontend.h"
#include "frontend/vlad.h"
#include "scene/scene.h"
#include "support/test_util.h"

namespace jr {
namespace {

namespace fs = std::filesystem;

TEST(FrontendQuality, TruePlanesOfABoxInTheCameraFrame) {
  Scene scene;
  StaticItem box;
  box.shape.type = Shape::Type::kBox;
  box.shape.size = Eigen::Vector3d(1.0, 2.0, 0.5);
  box.world_from_item = Rigid3(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, 3));
  scene.statics.push_back(box);
  Shape quad;
  quad.type = Shape::Type::kQuad;
  quad.size = Eigen::Vector3d(4, 4, 0);
  scene.models["q"] = quad;
  ObjectInstance obj;
  obj.id = 5;
  obj.model = "q";
  scene.objects.push_back(obj);
  const std::map<int, Rigid3> objects = {
      {5, Rigid3(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, 6))}};
  const auto planes = eval::TruePlanesInCamera(scene, Rigid3::Identity(), objects);
  ASSERT_EQ(planes.size(), 7u);  // 6 box faces + 1 quad
  // The box's -z face is 2.75 m in front of the camera, facing it.
  EXPECT_NEAR(planes[1].normal.z(), -1.0, 1e-12);
  EXPECT_NEAR(planes[1].d, 2.75, 1e-12);
  EXPECT_EQ(planes[1].gt_id, 0);
  // +x face: x = 0.5, oriented towards the camera (normal -x, d = 0.5).
  EXPECT_NEAR(planes[2].normal.x(), -1.0, 1e-12);
  EXPECT_NEAR(planes[2].d, 0.5, 1e-12);
  EXPECT_NEAR(planes[2].half_size.x() * planes[2].half_size.y(), 1.0 * 0.25, 1e-12);
  EXPECT_EQ(planes[6].gt_id, 5);
  EXPECT_NEAR(planes[6].d, 6.0, 1e-12);
  // A point on the +x face is inside its rectangle in the face frame.
  const Eigen::Vector3d on_face = planes[2].face_from_camera * Eigen::Vector3d(0.5, 0.9, 3.2);
  EXPECT_NEAR(on_face.z(), 0.0, 1e-12);
  EXPECT_LE(std::fabs(on_face.x()), planes[2].half_size.x());
  EXPECT_LE(std::fabs(on_face.y()), planes[2].half_size.y());
  // Without a pose the object has no faces.
  EXPECT_EQ(eval::TruePlanesInCamera(scene, Rigid3::Identity(), {}).size(), 6u);
}

TEST(FrontendQuality, ShippedSceneMeetsTheCriteriaItMeets) {
  const fs::path bin = test::BinDir() / "jointrecon";
  if (!fs::exists(bin)) GTEST_SKIP() << "jointrecon not built";
  const fs::path scene_file = test::SourceDir() / "scenes" / "paper_scene1_desk_discrete.json";
  test::TempDir tmp;
  const std::string common =
      bin.string() + " render --quiet " + scene_file.string() + " --frames 41 --step 20 --out ";
  ASSERT_EQ(test::RunCommand(common + (tmp / "noisy").string()), 0);
  ASSERT_EQ(test::RunCommand(common + (tmp / "clean").string() + " --no-noise"), 0);
  const Scene scene = LoadScene(scene_file);
  const Sequence noisy = Sequence::Open(tmp / "noisy"), clean = Sequence::Open(tmp / "clean");
  ASSERT_EQ(noisy.NumFrames(), 3);
  const Vocabulary vocab =
      LoadVocabulary(test::SourceDir() / "scenes" / "vocab" / "default_k64.vocab");
  const Intrinsics intr = noisy.info().intrinsics;
  const eval::FrontendFn frontend = [&](const RgbdFrame& f, double* plane_ms) {
    FrontendResult r = ExtractFrameFeatures(f.rgb, f.depth, intr, FrontendOptions(), &vocab);
    *plane_ms = r.timings.planes_ms;
    return r.features;
  };
  const eval::FrontendQualityOptions options;
  const eval::SequenceQuality q = eval::ScoreSequence(scene, noisy, clean, frontend, options);
  const eval::QualitySummary& s = q.summary;
  ASSERT_EQ(s.frames, 3);
  // Big planes exist and all but a few are matched to a true face of the scene description.
  EXPECT_GE(s.big_planes, 9);
  EXPECT_GE(s.big_planes_matched, s.big_planes - 1);
  // The criteria met on this scene (docs/frontend.md, "Scoring" has the per-scene table).
  EXPECT_LE(s.normal_error_max_deg, options.max_normal_deg);
  EXPECT_GE(s.purity_min, options.min_purity);
  EXPECT_GE(s.point_fraction, options.min_point_fraction);
  EXPECT_GT(s.points_scored, 300);
  EXPECT_GE(s.object_frames, 3);
  EXPECT_GE(s.coverage_mean, 0.8);
  // Since the step / crease block tests and the region-only fits, this scene meets the offset
  // and the coverage criteria too (the leg's grazing side face tilted a 1% plane by 3.9 deg).
  EXPECT_LE(s.offset_error_max_m, options.max_offset_m);
  EXPECT_GE(s.coverage_min, options.min_coverage);
  EXPECT_LE(s.offset_error_mean_m, options.max_offset_m);
  // A plane's centroid lies on its true plane (what the offset error is not: it is n-error x
  // distance of the plane from the camera's origin).
  EXPECT_LE(s.centroid_error_max_m, 0.01);
  const Json j = eval::ToJson(q);
  EXPECT_EQ(j["frames"].size(), 3u);
  EXPECT_EQ(j["summary"]["frames"], 3);
}

TEST(FrontendQuality, BadInputIsAnError) {
  eval::FrontendQualityOptions o;
  o.pure_segment = 0.0;
  EXPECT_THROW(o.Check(), Error);
  FrameFeatures f;
  EXPECT_THROW(eval::ScoreFrame(f, cv::Mat(480, 640, CV_32F), cv::Mat(480, 640, CV_8U),
                                Intrinsics(), {}, {}, eval::FrontendQualityOptions()),
               Error);
}

}  // namespace
}  // namespace jr
