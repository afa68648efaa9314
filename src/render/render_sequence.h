#pragma once
// Renders a scene into a sequence folder (docs/sequence-format.md) with exact ground truth.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>

#include "geometry/mesh.h"
#include "render/renderer.h"
#include "scene/scene.h"

namespace jr {

inline constexpr const char* kRendererVersion = "jointrecon-render/2";

struct RenderOptions {
  std::optional<uint64_t> seed;  // overrides the scene's seed
  std::optional<int> frames;     // renders only the first N frames
  bool noise = true;             // false: --no-noise (exact depth, no colour noise, no dropout)
  bool overwrite = false;        // replace an existing output folder
  bool progress = true;          // progress on stderr
  int step = 1;                  // render every step-th frame (previews, tests); 1 = all
};

// A scene with its meshes uploaded, rendering any frame on demand (exact images, no sensor model).
class SceneRenderer {
 public:
  SceneRenderer(const Scene& scene, uint64_t seed);
  ~SceneRenderer();
  struct Frame {
    RenderedImages images;
    Rigid3 world_from_camera;
    std::map<int, Rigid3> world_from_object;  // by instance id
  };
  Frame Render(int frame) const;
  const std::string& gl_renderer() const;
  // Ground-truth model meshes (object frame, metres) by model name.
  const std::map<std::string, Mesh>& models() const { return model_gt_; }

 private:
  const Scene& scene_;
  std::unique_ptr<Renderer> renderer_;
  std::vector<DrawItem> statics_;
  std::map<std::string, int> model_mesh_;
  std::map<std::string, Mesh> model_gt_;
};

struct RenderResult {
  int frames = 0;
  std::string gl_renderer;
  double total_ms = 0;
  double render_ms = 0, sensor_ms = 0, write_ms = 0;  // totals per phase
};

// Writes into a temporary sibling folder and renames it to out_dir at the end, so a failure
// leaves no half-written sequence. Throws jr::Error on bad input or I/O failure.
RenderResult RenderSequence(const Scene& scene, const std::filesystem::path& out_dir,
                            const RenderOptions& options);

}  // namespace jr
