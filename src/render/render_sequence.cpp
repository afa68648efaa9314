#include "render/render_sequence.h"

#include <map>

#include "core/error.h"
#include "core/fs.h"
#include "core/log.h"
#include "core/progress.h"
#include "core/rng.h"
#include "core/timer.h"
#include "io/groundtruth.h"
#include "io/hash.h"
#include "io/ply.h"
#include "render/renderer.h"
#include "render/sensor.h"
#include "scene/render_mesh.h"

namespace jr {
namespace fs = std::filesystem;

RenderResult RenderSequence(const Scene& scene, const fs::path& out_dir, const RenderOptions& opt) {
  Timer total;
  RenderResult res;
  const uint64_t seed = opt.seed.value_or(scene.seed);
  const int frames = opt.frames ? std::min(*opt.frames, scene.frames) : scene.frames;
  JR_CHECK(frames >= 1, "--frames must be at least 1");
  const SensorModel& sensor = scene.sensor;

  // Build everything that can fail on bad assets before creating any output.
  Renderer renderer(sensor.intrinsics, 0.05, std::max(50.0, 4 * sensor.depth_max_m));
  res.gl_renderer = renderer.gl_renderer();
  LogInfo("render: GL_RENDERER = ", res.gl_renderer);
  std::vector<DrawItem> statics;
  for (size_t i = 0; i < scene.statics.size(); ++i) {
    const RenderMesh rm = BuildRenderMesh(
        scene.statics[i].shape, DeriveSeed(seed, 1000 + i) ^ scene.statics[i].shape.material.seed);
    statics.push_back({renderer.AddMesh(rm), scene.statics[i].world_from_item, 0});
  }
  std::map<std::string, int> model_mesh;
  std::map<std::string, Mesh> model_gt;
  for (const auto& [name, shape] : scene.models) {
    const RenderMesh rm = BuildRenderMesh(
        shape, DeriveSeed(seed, std::hash<std::string>{}(name)&0xffff) ^ shape.material.seed);
    model_mesh[name] = renderer.AddMesh(rm);
    model_gt[name] = rm.ToMesh();
  }

  StagedDir staged(out_dir, opt.overwrite);
  SequenceInfo info;
  info.intrinsics = sensor.intrinsics;
  info.depth_scale = sensor.depth_scale;
  info.fps = scene.fps;
  info.source = {{"scene", scene.name},
                 {"scene_file", scene.file.filename().string()},
                 {"scene_hash", HashHex(ReadFileToString(scene.file))},
                 {"seed", seed},
                 {"noise", opt.noise},
                 {"renderer", kRendererVersion},
                 {"gl_renderer", res.gl_renderer}};
  for (const auto& o : scene.objects) {
    info.objects.push_back({o.id, o.name, o.model, FirstMovingFrame(o, scene.frames)});
  }
  SequenceWriter writer(staged.path(), info);
  for (const auto& [name, mesh] : model_gt)
    WritePly(staged.path() / "models" / (name + ".ply"), mesh);

  Progress progress("render " + scene.name, frames, opt.progress);
  for (int f = 0; f < frames; ++f) {
    Timer t;
    const Rigid3 world_from_camera = scene.camera.At(f);
    std::vector<DrawItem> items = statics;
    std::map<int, Rigid3> object_poses;
    for (const auto& o : scene.objects) {
      const Rigid3 world_from_object = o.trajectory.At(f);
      object_poses[o.id] = world_from_object;
      items.push_back({model_mesh.at(o.model), world_from_object, static_cast<uint16_t>(o.id)});
    }
    const RenderedImages exact =
        renderer.Render(world_from_camera, items, scene.light_dir, scene.ambient);
    res.render_ms += t.ElapsedMs();
    t.Reset();
    const SensorImages img =
        ApplySensorModel(exact, sensor, opt.noise, DeriveSeed(seed, static_cast<uint64_t>(f)));
    res.sensor_ms += t.ElapsedMs();
    t.Reset();
    writer.AddFrame(f / scene.fps, img.bgr, img.depth16, exact.ids, world_from_camera,
                    object_poses);
    res.write_ms += t.ElapsedMs();
    progress.Update(f + 1);
  }
  progress.Finish();
  writer.Finish();
  staged.Commit();
  res.frames = frames;
  res.total_ms = total.ElapsedMs();
  return res;
}

}  // namespace jr
