// Every mover of every shipped scene is textured richly enough for SIFT: at least 50 keypoints per
// 5% of the image it covers (the scene requirement), measured on its largest view in a sample of
// noisy rendered frames, with OpenCV SIFT at default settings.
#include <gtest/gtest.h>

#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include "render/render_sequence.h"
#include "render/sensor.h"
#include "scene/scene.h"
#include "support/test_util.h"

namespace jr {
namespace {

class MoverTexture : public ::testing::TestWithParam<std::string> {};

TEST_P(MoverTexture, AtLeastFiftySiftKeypointsPerFivePercentOfTheImage) {
  const Scene scene = LoadScene(test::SourceDir() / "scenes" / (GetParam() + ".json"));
  const SceneRenderer renderer(scene, scene.seed);
  auto sift = cv::SIFT::create();
  const int step = std::max(1, scene.frames / 10);
  for (const auto& obj : scene.objects) {
    int best_frame = -1, best_area = 0;
    for (int f = 0; f < scene.frames; f += step) {
      const auto fr = renderer.Render(f);
      const int area = cv::countNonZero(fr.images.ids == obj.id);
      if (area > best_area) best_area = area, best_frame = f;
    }
    ASSERT_GT(best_area, 0) << "object " << obj.id << " never visible";
    const auto fr = renderer.Render(best_frame);
    const SensorImages img = ApplySensorModel(fr.images, scene.sensor, true, 1);
    cv::Mat gray;
    cv::cvtColor(img.bgr, gray, cv::COLOR_BGR2GRAY);
    std::vector<cv::KeyPoint> kps;
    sift->detect(gray, kps);
    int inside = 0;
    for (const auto& k : kps) {
      const int u = cvRound(k.pt.x), v = cvRound(k.pt.y);
      if (u >= 0 && v >= 0 && u < gray.cols && v < gray.rows &&
          fr.images.ids.at<uint16_t>(v, u) == obj.id)
        ++inside;
    }
    const double five_percent = 0.05 * gray.cols * gray.rows;
    const double per_five_percent = inside * five_percent / best_area;
    EXPECT_GE(per_five_percent, 50.0)
        << GetParam() << " object " << obj.id << ": " << inside << " keypoints on " << best_area
        << " px (frame " << best_frame << ")";
    RecordProperty("object" + std::to_string(obj.id) + "_keypoints_per_5pct",
                   std::to_string(per_five_percent));
  }
}

INSTANTIATE_TEST_SUITE_P(ScenesWithMovers, MoverTexture,
                         ::testing::Values("paper_scene1_desk_discrete", "paper_scene2_robot_toy",
                                           "paper_scene3_office_two_instances",
                                           "two_objects_simultaneous", "object_dominant_view"));

}  // namespace
}  // namespace jr
