#pragma once
// Seeded procedural images: random ellipses, rectangles, polygons and strokes over a smooth
// noise background. They give SIFT the blobs and corners of real textures and are used to train
// the default VLAD vocabulary from data that shares nothing with the evaluation scenes, and by the
// front-end tests and benchmarks as surface textures. Same seed, same image.
#include <cstdint>
#include <opencv2/core/mat.hpp>

namespace jr {

// CV_8UC3 (BGR), width x height, both >= 8.
cv::Mat MakeProceduralImage(int width, int height, uint64_t seed);

}  // namespace jr
