#include "render/sensor.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "core/rng.h"
#include "geometry/camera.h"

namespace jr {
namespace {

// Standard normal quantiles at (i + 0.5) / 65536: a colour-noise deviate is one table entry chosen
// by 16 random bits (four per 64-bit draw), which is exact to far below one 8-bit grey level and
// about 20x cheaper than a polar-method draw per channel. Depth noise keeps the exact normal draws.
const std::vector<float>& NormalQuantiles() {
  static const std::vector<float> table = [] {
    std::vector<float> t(65536);
    for (size_t i = 0; i < t.size(); ++i) {
      const double p = (static_cast<double>(i) + 0.5) / 65536.0;
      double lo = -10, hi = 10;  // bisection on Phi(x) = erfc(-x / sqrt 2) / 2
      for (int it = 0; it < 60; ++it) {
        const double mid = 0.5 * (lo + hi);
        (0.5 * std::erfc(-mid / std::sqrt(2.0)) < p ? lo : hi) = mid;
      }
      t[i] = static_cast<float>(0.5 * (lo + hi));
    }
    return t;
  }();
  return table;
}

}  // namespace

SensorImages ApplySensorModel(const RenderedImages& exact, const SensorModel& s, bool noise,
                              uint64_t seed) {
  Rng rng(seed);
  const int H = exact.depth.rows, W = exact.depth.cols;
  SensorImages out;
  out.depth16.create(H, W, CV_16U);
  out.bgr = exact.rgb.clone();
  const float* z = exact.depth.ptr<float>(0);
  auto jump_at = [&](int y, int x) {
    const float c = z[y * W + x];
    float m = 0.f;
    const int dx[4] = {1, -1, 0, 0}, dy[4] = {0, 0, 1, -1};
    for (int k = 0; k < 4; ++k) {
      const int xx = x + dx[k], yy = y + dy[k];
      if (xx < 0 || yy < 0 || xx >= W || yy >= H) continue;
      const float o = z[yy * W + xx];
      m = std::max(m, o <= 0.f ? c : std::abs(o - c));  // background next to geometry is a jump too
    }
    return m;
  };
  for (int y = 0; y < H; ++y) {
    uint16_t* d = out.depth16.ptr<uint16_t>(y);
    for (int x = 0; x < W; ++x) {
      double Z = z[y * W + x];
      if (Z < s.depth_min_m || Z > s.depth_max_m) {
        d[x] = 0;
        continue;
      }
      if (noise) {
        const double sigma = s.depth_noise_scale * DepthSigma(Z);
        if (s.dropout_prob > 0 && jump_at(y, x) > std::max(s.dropout_jump_m, 4 * sigma) &&
            rng.Uniform() < s.dropout_prob) {
          d[x] = 0;
          continue;
        }
        Z += sigma * rng.Normal();
      }
      const double q = std::round(Z * s.depth_scale);
      d[x] = static_cast<uint16_t>(std::clamp(q, 1.0, 65535.0));
    }
  }
  if (noise && s.color_noise > 0) {
    const std::vector<float>& q = NormalQuantiles();
    const float sigma = static_cast<float>(s.color_noise);
    uint64_t bits = 0;
    int left = 0;
    for (int y = 0; y < H; ++y) {
      uint8_t* c = out.bgr.ptr<uint8_t>(y);
      for (int i = 0; i < W * 3; ++i) {
        if (left == 0) {
          bits = rng.NextU64();
          left = 4;
        }
        const float n = q[bits & 0xffff];
        bits >>= 16;
        --left;
        const float v = std::nearbyint(static_cast<float>(c[i]) + sigma * n);
        c[i] = static_cast<uint8_t>(std::clamp(v, 0.0f, 255.0f));
      }
    }
  }
  return out;
}

}  // namespace jr
