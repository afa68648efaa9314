#include "frontend/procedural.h"

#include <algorithm>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "core/error.h"
#include "core/rng.h"

namespace jr {

cv::Mat MakeProceduralImage(int width, int height, uint64_t seed) {
  JR_CHECK(width >= 8 && height >= 8, "MakeProceduralImage: size must be >= 8x8, got ", width, "x",
           height);
  Rng rng(seed);
  auto colour = [&] {
    return cv::Scalar(rng.Uniform(0, 255), rng.Uniform(0, 255), rng.Uniform(0, 255));
  };
  // Background: a coarse random grid blown up with bicubic interpolation (smooth value noise).
  cv::Mat coarse(std::max(2, height / 32), std::max(2, width / 32), CV_8UC3);
  for (int v = 0; v < coarse.rows; ++v) {
    for (int u = 0; u < coarse.cols; ++u) {
      const cv::Scalar c = colour();
      coarse.at<cv::Vec3b>(v, u) =
          cv::Vec3b(static_cast<uchar>(c[0]), static_cast<uchar>(c[1]), static_cast<uchar>(c[2]));
    }
  }
  cv::Mat image;
  cv::resize(coarse, image, cv::Size(width, height), 0, 0, cv::INTER_CUBIC);
  const double scale = std::min(width, height);
  const int shapes = std::max(8, width * height / 1500);
  for (int i = 0; i < shapes; ++i) {
    const cv::Point centre(static_cast<int>(rng.Uniform(0, width)),
                           static_cast<int>(rng.Uniform(0, height)));
    const double size = scale * rng.Uniform(0.01, 0.08);
    const cv::Scalar c = colour();
    switch (rng.UniformInt(4)) {
      case 0:
        cv::ellipse(image, centre,
                    cv::Size(static_cast<int>(size), static_cast<int>(size * rng.Uniform(0.3, 1))),
                    rng.Uniform(0, 180), 0, 360, c, cv::FILLED, cv::LINE_AA);
        break;
      case 1: {
        const cv::RotatedRect r(centre,
                                cv::Size2f(static_cast<float>(size * 2),
                                           static_cast<float>(size * rng.Uniform(0.5, 2))),
                                static_cast<float>(rng.Uniform(0, 180)));
        cv::Point2f corners[4];
        r.points(corners);
        std::vector<cv::Point> poly(corners, corners + 4);
        cv::fillConvexPoly(image, poly, c, cv::LINE_AA);
        break;
      }
      case 2: {
        std::vector<cv::Point> poly;
        const int n = 3 + static_cast<int>(rng.UniformInt(4));
        for (int k = 0; k < n; ++k) {
          poly.emplace_back(centre.x + static_cast<int>(rng.Uniform(-size, size)),
                            centre.y + static_cast<int>(rng.Uniform(-size, size)));
        }
        cv::fillPoly(image, std::vector<std::vector<cv::Point>>{poly}, c, cv::LINE_AA);
        break;
      }
      default: {
        const cv::Point end(centre.x + static_cast<int>(rng.Uniform(-3 * size, 3 * size)),
                            centre.y + static_cast<int>(rng.Uniform(-3 * size, 3 * size)));
        cv::line(image, centre, end, c, 1 + static_cast<int>(rng.UniformInt(4)), cv::LINE_AA);
        break;
      }
    }
  }
  return image;
}

}  // namespace jr
