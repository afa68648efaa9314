#pragma once
// The RGB-D sensor model applied to exact renders: range cut-off, Kinect v1 axial depth noise
// sigma_Z = 1.425e-3 Z^2 m (Khoshelham & Elberink 2012), quantisation to depth_scale units,
// dropout at depth discontinuities, additive colour noise. Seeded: same seed, same bytes.
#include <cstdint>
#include <opencv2/core/mat.hpp>

#include "render/renderer.h"
#include "scene/scene.h"

namespace jr {

struct SensorImages {
  cv::Mat bgr;      // CV_8UC3
  cv::Mat depth16;  // CV_16U, value / depth_scale = metres, 0 invalid
};

// noise == false gives the exact depth quantised to the nearest depth_scale unit.
SensorImages ApplySensorModel(const RenderedImages& exact, const SensorModel& sensor, bool noise,
                              uint64_t seed);

}  // namespace jr
