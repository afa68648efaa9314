#pragma once
// Rasterises a scene into exact colour, metric depth and instance-id images (no antialiasing).
// Projection follows camera.h exactly: the pixel at integer index (u, v) samples the ray through
// image coordinates (u, v) (OpenGL samples pixel centres at window coordinates +0.5; the projection
// matrix adds that half pixel), row 0 is the top image row, depth is camera z (not range).
#include <memory>
#include <opencv2/core/mat.hpp>
#include <vector>

#include "geometry/camera.h"
#include "geometry/rigid3.h"
#include "scene/render_mesh.h"

namespace jr {

class GlContext;

struct RenderedImages {
  cv::Mat rgb;    // CV_8UC3, BGR (OpenCV order), noise-free shading
  cv::Mat depth;  // CV_32F, camera z in metres, 0 where nothing was hit
  cv::Mat ids;    // CV_16U, instance id per pixel (0 = static scene or background)
};

struct DrawItem {
  int mesh = 0;  // index into the uploaded meshes
  Rigid3 world_from_item;
  uint16_t instance_id = 0;  // 0 static, k object k
};

class Renderer {
 public:
  Renderer(const Intrinsics& intrinsics, double near_m = 0.05, double far_m = 50.0);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  // Uploads a mesh (textures included); returns its index for DrawItem::mesh.
  int AddMesh(const RenderMesh& mesh);
  // light_dir_world points towards the light; colour = texture * (ambient + (1-ambient) max(0,
  // n.l)).
  RenderedImages Render(const Rigid3& world_from_camera, const std::vector<DrawItem>& items,
                        const Eigen::Vector3d& light_dir_world, double ambient);
  const std::string& gl_renderer() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace jr
