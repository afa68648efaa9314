#include "render/render_sequence.h"

#include <future>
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

SceneRenderer::SceneRenderer(const Scene& scene, uint64_t seed)
    : scene_(scene),
      renderer_(std::make_unique<Renderer>(scene.sensor.intrinsics, 0.05,
                                           std::max(50.0, 4 * scene.sensor.depth_max_m))) {
  for (size_t i = 0; i < scene.statics.size(); ++i) {
    const Shape& shape = scene.statics[i].shape;
    const RenderMesh rm = BuildRenderMesh(shape, DeriveSeed(seed, 1000 + i) ^ shape.material.seed);
    statics_.push_back({renderer_->AddMesh(rm), scene.statics[i].world_from_item, 0});
  }
  uint64_t k = 0;
  for (const auto& [name, shape] : scene.models) {
    const RenderMesh rm = BuildRenderMesh(shape, DeriveSeed(seed, 500 + k++) ^ shape.material.seed);
    model_mesh_[name] = renderer_->AddMesh(rm);
    model_gt_[name] = rm.ToMesh();
  }
}

SceneRenderer::~SceneRenderer() = default;

const std::string& SceneRenderer::gl_renderer() const { return renderer_->gl_renderer(); }

SceneRenderer::Frame SceneRenderer::Render(int frame) const {
  Frame out;
  out.world_from_camera = scene_.camera.At(frame);
  std::vector<DrawItem> items = statics_;
  for (const auto& o : scene_.objects) {
    const Rigid3 world_from_object = o.trajectory.At(frame);
    out.world_from_object[o.id] = world_from_object;
    items.push_back({model_mesh_.at(o.model), world_from_object, static_cast<uint16_t>(o.id)});
  }
  out.images = renderer_->Render(out.world_from_camera, items, scene_.light_dir, scene_.ambient);
  return out;
}

RenderResult RenderSequence(const Scene& scene, const fs::path& out_dir, const RenderOptions& opt) {
  Timer total;
  RenderResult res;
  const uint64_t seed = opt.seed.value_or(scene.seed);
  const int frames = opt.frames ? std::min(*opt.frames, scene.frames) : scene.frames;
  JR_CHECK(frames >= 1, "--frames must be at least 1");
  JR_CHECK(opt.step >= 1, "--step must be at least 1");
  // Build everything that can fail on bad assets before creating any output.
  const SceneRenderer renderer(scene, seed);
  res.gl_renderer = renderer.gl_renderer();
  LogInfo("render: GL_RENDERER = ", res.gl_renderer);

  StagedDir staged(out_dir, opt.overwrite);
  SequenceInfo info;
  info.intrinsics = scene.sensor.intrinsics;
  info.depth_scale = scene.sensor.depth_scale;
  info.fps = scene.fps;
  info.source = {{"scene", scene.name},
                 {"scene_file", scene.file.filename().string()},
                 {"scene_hash", HashHex(ReadFileToString(scene.file))},
                 {"seed", seed},
                 {"noise", opt.noise},
                 {"step", opt.step},
                 {"renderer", kRendererVersion},
                 {"gl_renderer", res.gl_renderer}};
  for (const auto& o : scene.objects) {
    info.objects.push_back({o.id, o.name, o.model, FirstMovingFrame(o, scene.frames)});
  }
  SequenceWriter writer(staged.path(), info);
  // The fully resolved options of this command, as every output folder gets them.
  const Json config = {{"command", "render"},
                       {"scene_file", scene.file.string()},
                       {"scene_hash", info.source["scene_hash"]},
                       {"seed", seed},
                       {"frames", frames},
                       {"step", opt.step},
                       {"noise", opt.noise},
                       {"renderer", kRendererVersion},
                       {"sensor",
                        {{"depth_min_m", scene.sensor.depth_min_m},
                         {"depth_max_m", scene.sensor.depth_max_m},
                         {"depth_scale", scene.sensor.depth_scale},
                         {"depth_noise_scale", scene.sensor.depth_noise_scale},
                         {"dropout_prob", scene.sensor.dropout_prob},
                         {"dropout_jump_m", scene.sensor.dropout_jump_m},
                         {"color_noise", scene.sensor.color_noise}}}};
  WriteFileAtomic(staged.path() / "config.json", DumpJson(config));
  for (const auto& [name, mesh] : renderer.models()) {
    WritePly(staged.path() / "models" / (name + ".ply"), mesh);
  }
  const int n_out = (frames + opt.step - 1) / opt.step;
  Progress progress("render " + scene.name, n_out, opt.progress);
  // Rasterising needs the GL thread; the sensor model and PNG encoding of frame k run on a worker
  // while frame k+1 is rasterised (frames are still written strictly in order).
  std::future<void> pending;
  for (int k = 0; k < n_out; ++k) {
    const int f = k * opt.step;
    Timer t;
    SceneRenderer::Frame fr = renderer.Render(f);
    res.render_ms += t.ElapsedMs();
    if (pending.valid()) pending.get();
    pending = std::async(std::launch::async, [&, f, fr = std::move(fr)]() {
      Timer tw;
      const SensorImages img = ApplySensorModel(fr.images, scene.sensor, opt.noise,
                                                DeriveSeed(seed, static_cast<uint64_t>(f)));
      res.sensor_ms += tw.ElapsedMs();
      tw.Reset();
      writer.AddFrame(f / scene.fps, img.bgr, img.depth16, fr.images.ids, fr.world_from_camera,
                      fr.world_from_object);
      res.write_ms += tw.ElapsedMs();
    });
    progress.Update(k + 1);
  }
  if (pending.valid()) pending.get();
  progress.Finish();
  writer.Finish();
  staged.Commit();
  res.frames = n_out;
  res.total_ms = total.ElapsedMs();
  return res;
}

}  // namespace jr
