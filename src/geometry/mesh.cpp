#include "geometry/mesh.h"

namespace jr {

Eigen::Vector3f Mesh::BoundsMin() const {
  Eigen::Vector3f m = Eigen::Vector3f::Constant(vertices.empty() ? 0.f : 1e30f);
  for (const auto& v : vertices) m = m.cwiseMin(v);
  return m;
}
Eigen::Vector3f Mesh::BoundsMax() const {
  Eigen::Vector3f m = Eigen::Vector3f::Constant(vertices.empty() ? 0.f : -1e30f);
  for (const auto& v : vertices) m = m.cwiseMax(v);
  return m;
}
Eigen::Vector3f Mesh::Recentre() {
  const Eigen::Vector3f c = 0.5f * (BoundsMin() + BoundsMax());
  for (auto& v : vertices) v -= c;
  return c;
}
void Mesh::Scale(float s) {
  for (auto& v : vertices) v *= s;
}

}  // namespace jr
