#pragma once
// Draws point clouds, polylines and flat-shaded meshes with OSMesa for reports and previews (not
// for the exact sequence renderer, see renderer.h). Same camera convention as renderer.h: the
// projection follows camera.h exactly (pixel (u, v) samples the ray through image coordinates
// (u, v)), row 0 is the top image row, the camera is optical (x right, y down, z forward).
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <memory>
#include <opencv2/core/mat.hpp>
#include <vector>

#include "geometry/camera.h"
#include "geometry/mesh.h"
#include "geometry/rigid3.h"

namespace jr {

struct PointDrawItem {
  int geometry = 0;           // index returned by PointRenderer::Add*
  Rigid3 world_from_item;     // places the geometry (given in its own frame) in the world
  float point_size_px = 2.f;  // px, >= 1: for point clouds
  float line_width_px = 2.f;  // px, >= 1: for polylines
};

class PointRenderer {
 public:
  // Creates its own headless OpenGL context (render/gl_context.h) on this thread.
  explicit PointRenderer(const Intrinsics& intrinsics, double near_m = 0.01, double far_m = 200.0);
  ~PointRenderer();
  PointRenderer(const PointRenderer&) = delete;
  PointRenderer& operator=(const PointRenderer&) = delete;

  // rgb: one colour per point, or a single colour for all (8-bit RGB). Returns the geometry index.
  int AddPoints(const std::vector<Eigen::Vector3f>& points,
                const std::vector<std::array<uint8_t, 3>>& rgb);
  // A connected polyline through the points, one colour.
  int AddPolyline(const std::vector<Eigen::Vector3f>& points, const std::array<uint8_t, 3>& rgb);
  // Triangles with per-face normals and head-light shading; vertex colours when the mesh has
  // them, else `rgb`.
  int AddMesh(const Mesh& mesh, const std::array<uint8_t, 3>& rgb);

  // BGR CV_8UC3 image of the items seen from world_from_camera on a uniform background.
  cv::Mat Render(const Rigid3& world_from_camera, const std::vector<PointDrawItem>& items,
                 const std::array<uint8_t, 3>& background_rgb = {255, 255, 255});

  const Intrinsics& intrinsics() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// A viewpoint looking at `target` from `distance_m`, at azimuth/elevation (degrees) about the
// `up` axis, with `forward` giving azimuth 0 (the direction the camera looks at azimuth 0).
Rigid3 OrbitView(const Eigen::Vector3d& target, double distance_m, double azimuth_deg,
                 double elevation_deg, const Eigen::Vector3d& up, const Eigen::Vector3d& forward);

}  // namespace jr
