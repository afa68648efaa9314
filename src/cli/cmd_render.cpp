#include <cstdio>

#include "cli/args.h"
#include "core/log.h"
#include "render/render_sequence.h"
#include "scene/scene.h"

namespace jr::cli {

const char* CmdRenderSummary() {
  return "render a scene description into an RGB-D sequence with ground truth";
}

int CmdRender(int argc, char** argv) {
  ArgParser p(
      "render", "SCENE.json --out SEQ [--seed S] [--frames N] [--no-noise] [--force]",
      "Renders a scene (scenes/*.json, docs/scene-format.md) with OSMesa into a sequence folder:\n"
      "rgb/depth/mask PNGs, TUM lists, ground-truth camera and object trajectories, object "
      "models.");
  p.Positional("SCENE.json", "scene description");
  p.Option("out", "SEQ", "output sequence folder (must not exist unless --force)");
  p.Option("seed", "S", "noise and texture seed (default: the scene's seed)");
  p.Option("frames", "N", "render only the first N frames");
  p.Option("step", "K", "render every K-th frame only (quick previews)");
  p.Flag("no-noise", "exact depth and colour: no sensor noise, no dropout");
  p.Flag("force", "replace the output folder if it exists");
  p.Flag("quiet", "no progress output");
  if (!p.Parse(argc, argv)) return 0;
  if (!p.Has("out")) throw UsageError("render: --out SEQ is required");
  if (p.Has("quiet")) SetLogLevel(LogLevel::kWarn);
  const Scene scene = LoadScene(p.positionals()[0]);
  RenderOptions opt;
  if (p.Has("seed")) {
    const long long s = p.GetInt("seed", 0);
    if (s < 0) throw UsageError("render: --seed must be >= 0");
    opt.seed = static_cast<uint64_t>(s);
  }
  if (p.Has("frames")) {
    const long long n = p.GetInt("frames", 0);
    if (n < 1 || n > 100000) throw UsageError("render: --frames must be in [1, 100000]");
    opt.frames = static_cast<int>(n);
  }
  opt.step = static_cast<int>(p.GetInt("step", 1));
  if (opt.step < 1) throw UsageError("render: --step must be >= 1");
  opt.noise = !p.Has("no-noise");
  opt.overwrite = p.Has("force");
  opt.progress = !p.Has("quiet");
  const RenderResult r = RenderSequence(scene, *p.Get("out"), opt);
  std::printf(
      "rendered %d frames of %s into %s\n  %.1f s, per frame %.1f ms (raster %.1f, sensor %.1f, "
      "write %.1f); GL_RENDERER %s\n",
      r.frames, scene.name.c_str(), p.Get("out")->c_str(), r.total_ms / 1000, r.total_ms / r.frames,
      r.render_ms / r.frames, r.sensor_ms / r.frames, r.write_ms / r.frames, r.gl_renderer.c_str());
  return 0;
}

}  // namespace jr::cli
