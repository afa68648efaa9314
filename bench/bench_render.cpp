// Renderer speed: one rendered frame (raster + read-back), the sensor model, and a whole
// 300-frame 640x480 sequence rendered and written to disk (issue target: under 30 s on 2 cores).
#include <benchmark/benchmark.h>

#include <filesystem>

#include "bench/tuned_main.h"
#include "render/render_sequence.h"
#include "render/sensor.h"
#include "scene/scene.h"
#include "support/test_util.h"

namespace {

jr::Scene LoadShipped(const std::string& name) {
  return jr::LoadScene(jr::test::SourceDir() / "scenes" / (name + ".json"));
}

void BM_RasterFrame(benchmark::State& state) {
  const jr::Scene scene = LoadShipped("paper_scene1_desk_discrete");
  const jr::SceneRenderer r(scene, scene.seed);
  int f = 0;
  for (auto _ : state) benchmark::DoNotOptimize(r.Render(f++ % scene.frames));
}
BENCHMARK(BM_RasterFrame)->Unit(benchmark::kMillisecond);

void BM_SensorModel(benchmark::State& state) {
  const jr::Scene scene = LoadShipped("paper_scene1_desk_discrete");
  const jr::SceneRenderer r(scene, scene.seed);
  const auto fr = r.Render(0);
  uint64_t seed = 0;
  for (auto _ : state)
    benchmark::DoNotOptimize(jr::ApplySensorModel(fr.images, scene.sensor, true, seed++));
}
BENCHMARK(BM_SensorModel)->Unit(benchmark::kMillisecond);

// The 300-frame sequence: scene 1's geometry with the camera path stretched over 300 frames.
void BM_RenderSequence300(benchmark::State& state) {
  jr::Scene scene = LoadShipped("paper_scene1_desk_discrete");
  const int factor = 5;
  scene.frames *= factor;
  for (auto& k : scene.camera.keys) k.frame *= factor;
  for (auto& o : scene.objects)
    for (auto& k : o.trajectory.keys) k.frame *= factor;
  jr::test::TempDir tmp;
  for (auto _ : state) {
    jr::RenderOptions opt;
    opt.progress = false;
    opt.overwrite = true;
    const auto res = jr::RenderSequence(scene, tmp / "seq", opt);
    state.counters["frames"] = res.frames;
    state.counters["ms_per_frame"] = res.total_ms / res.frames;
  }
}
BENCHMARK(BM_RenderSequence300)
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->Repetitions(3)
    ->ReportAggregatesOnly(false)
    ->UseRealTime();

}  // namespace

JR_BENCHMARK_MAIN()
