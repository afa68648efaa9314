#pragma once
// Renders a scene into a sequence folder (docs/sequence-format.md) with exact ground truth.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>

#include "scene/scene.h"

namespace jr {

inline constexpr const char* kRendererVersion = "jointrecon-render/1";

struct RenderOptions {
  std::optional<uint64_t> seed;  // overrides the scene's seed
  std::optional<int> frames;     // renders only the first N frames
  bool noise = true;             // false: --no-noise (exact depth, no colour noise, no dropout)
  bool overwrite = false;        // replace an existing output folder
  bool progress = true;          // progress on stderr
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
