#include <opencv2/imgproc.hpp>

#include "core/rng.h"
#include "scene/render_mesh.h"

namespace jr {

cv::Mat ProceduralTexture(const Material& m, uint64_t seed, int size, int tiles) {
  // A texture of tiles x tiles tiles, each tile_px pixels, with the pattern density of one tile
  // everywhere: the pattern never repeats inside it.
  tiles = std::max(1, tiles);
  const int tile_px = std::max(8, size / tiles);
  size = tile_px * tiles;
  Rng rng(seed);
  const cv::Scalar base(m.color[0] * 255, m.color[1] * 255, m.color[2] * 255);
  cv::Mat tex(size, size, CV_8UC3, base);
  auto random_color = [&](double spread) {
    return cv::Scalar(std::clamp(base[0] + rng.Uniform(-spread, spread), 0.0, 255.0),
                      std::clamp(base[1] + rng.Uniform(-spread, spread), 0.0, 255.0),
                      std::clamp(base[2] + rng.Uniform(-spread, spread), 0.0, 255.0));
  };
  if (m.pattern == "checker") {
    const int cells = 8 * tiles;
    const int c = tile_px / 8;
    for (int y = 0; y < cells; ++y)
      for (int x = 0; x < cells; ++x)
        cv::rectangle(tex, cv::Rect(x * c, y * c, c, c), random_color(90), cv::FILLED);
  }
  if (m.pattern == "blobs" || m.pattern == "checker") {
    const int n = (m.pattern == "blobs" ? 260 : 120) * tiles * tiles;
    for (int i = 0; i < n; ++i) {
      const cv::Point centre(static_cast<int>(rng.UniformInt(static_cast<uint64_t>(size))),
                             static_cast<int>(rng.UniformInt(static_cast<uint64_t>(size))));
      const double scale = tile_px * std::pow(rng.Uniform(), 2.0) * 0.12 + 3;
      const cv::Scalar col = random_color(140);
      switch (rng.UniformInt(4)) {
        case 0:
          cv::ellipse(
              tex, centre,
              cv::Size(static_cast<int>(scale), static_cast<int>(scale * rng.Uniform(0.3, 1.0))),
              rng.Uniform(0, 180), 0, 360, col, cv::FILLED, cv::LINE_8);
          break;
        case 1: {
          const cv::Point d(static_cast<int>(scale),
                            static_cast<int>(scale * rng.Uniform(0.3, 1.5)));
          cv::rectangle(tex, centre - d, centre + d, col, cv::FILLED, cv::LINE_8);
          break;
        }
        case 2: {
          const cv::Point d(static_cast<int>(rng.Uniform(-2, 2) * scale),
                            static_cast<int>(rng.Uniform(-2, 2) * scale));
          cv::line(tex, centre, centre + d, col, 1 + static_cast<int>(rng.UniformInt(4)),
                   cv::LINE_8);
          break;
        }
        default: {
          std::vector<cv::Point> pts;
          for (int k = 0; k < 3; ++k)
            pts.emplace_back(centre.x + static_cast<int>(rng.Uniform(-1, 1) * scale),
                             centre.y + static_cast<int>(rng.Uniform(-1, 1) * scale));
          cv::fillConvexPoly(tex, pts, col, cv::LINE_8);
        }
      }
    }
  }
  // Fine multi-scale noise everywhere (also the whole of the "noise" pattern).
  const double amp = m.pattern == "noise" ? 90.0 : 18.0;
  for (int octave = 8 * tiles; octave <= size; octave *= 4) {
    cv::Mat small(octave, octave, CV_32FC3);
    for (int y = 0; y < octave; ++y)
      for (int x = 0; x < octave; ++x)
        small.at<cv::Vec3f>(y, x) =
            cv::Vec3f(static_cast<float>(rng.Normal()), static_cast<float>(rng.Normal()),
                      static_cast<float>(rng.Normal()));
    cv::Mat up;
    cv::resize(small, up, tex.size(), 0, 0, cv::INTER_CUBIC);
    cv::Mat texf;
    tex.convertTo(texf, CV_32FC3);
    texf += up * (amp * (octave == size ? 0.5 : 1.0));
    texf.convertTo(tex, CV_8UC3);
  }
  return tex;
}

}  // namespace jr
