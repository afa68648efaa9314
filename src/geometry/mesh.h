#pragma once
// Triangle meshes and point clouds (metres, in the frame their owner names).
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <vector>

namespace jr {

struct Mesh {
  std::vector<Eigen::Vector3f> vertices;
  std::vector<Eigen::Vector3i> faces;  // vertex indices, counter-clockwise seen from outside
  std::vector<std::array<uint8_t, 3>> colors;  // optional, per vertex RGB
  std::vector<Eigen::Vector2f> uvs;            // optional, per vertex texture coordinates

  Eigen::Vector3f BoundsMin() const;
  Eigen::Vector3f BoundsMax() const;
  // Translates the mesh so that its bounding-box centre is at the origin; returns that centre.
  Eigen::Vector3f Recentre();
  void Scale(float s);
};

}  // namespace jr
