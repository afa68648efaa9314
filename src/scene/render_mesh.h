#pragma once
// Triangle soups ready to draw: per-vertex position, normal and texture coordinate in the shape's
// own frame (metres), grouped in parts that share one texture (RGB, 8 bit) or flat colour.
#include <filesystem>
#include <opencv2/core/mat.hpp>
#include <vector>

#include "geometry/mesh.h"
#include "scene/scene.h"

namespace jr {

struct RenderPart {
  std::vector<Eigen::Vector3f> positions;  // 3 per triangle
  std::vector<Eigen::Vector3f> normals;
  std::vector<Eigen::Vector2f> uvs;
  cv::Mat texture;  // CV_8UC3 RGB, or empty for a flat colour
  Eigen::Vector3f color = Eigen::Vector3f::Constant(0.7f);
};

struct RenderMesh {
  std::vector<RenderPart> parts;
  size_t NumTriangles() const;
  // The triangles as an indexed mesh (for ground-truth model files), vertex colours from textures.
  Mesh ToMesh() const;
};

// Builds the drawable mesh of a shape in its own frame (origin at the bounding-box centre for
// meshes), with its material's texture. texture_seed makes procedural textures deterministic.
RenderMesh BuildRenderMesh(const Shape& shape, uint64_t texture_seed);

// Seeded procedural texture (CV_8UC3 RGB, size x size) rich in corners and blobs for SIFT.
// tiles > 1: a texture spanning tiles x tiles tiles of the material (size / tiles pixels each)
// whose pattern does not repeat; size is rounded down to a multiple of tiles.
cv::Mat ProceduralTexture(const Material& m, uint64_t seed, int size = 512, int tiles = 1);

// Loads an OBJ (with MTL textures/colours) or PLY as render parts in the file's coordinates.
RenderMesh LoadMeshFile(const std::filesystem::path& path);

}  // namespace jr
