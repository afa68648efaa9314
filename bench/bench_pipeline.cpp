// End-to-end pipeline speed per shipped scene (issue 6, "Speed and memory"): frames per second
// at 640x480 with the default config and the fast preset, BA async, per-stage mean ms as
// counters. Each scene is rendered once (noise on) into $TMPDIR/jr_bench_pipeline/<scene> and its
// frames are loaded into memory before timing, so disk reads are not measured.
//   JR_BENCH_FRAMES=N limits the frames per scene (default 60).
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <map>

#include "io/sequence.h"
#include "pipeline/config.h"
#include "pipeline/pipeline.h"
#include "render/render_sequence.h"
#include "scene/scene.h"
#include "support/test_util.h"

namespace {

namespace fs = std::filesystem;

const char* kScenes[] = {"static_only",
                         "paper_scene1_desk_discrete",
                         "paper_scene2_robot_toy",
                         "paper_scene3_office_two_instances",
                         "two_objects_simultaneous",
                         "object_dominant_view"};

int BenchFrames() {
  const char* e = std::getenv("JR_BENCH_FRAMES");
  return e ? std::max(2, std::atoi(e)) : 60;
}

const std::vector<jr::RgbdFrame>& Frames(const std::string& scene, jr::Intrinsics* intr) {
  static std::map<std::string, std::pair<jr::Intrinsics, std::vector<jr::RgbdFrame>>> cache;
  auto it = cache.find(scene);
  if (it == cache.end()) {
    const fs::path dir = fs::temp_directory_path() / "jr_bench_pipeline" / scene;
    if (!fs::exists(dir / "sequence.json")) {
      jr::RenderOptions opt;
      opt.frames = BenchFrames();
      opt.overwrite = true;
      opt.progress = false;
      jr::RenderSequence(jr::LoadScene(jr::test::SourceDir() / "scenes" / (scene + ".json")), dir,
                         opt);
    }
    const jr::Sequence seq = jr::Sequence::Open(dir);
    std::vector<jr::RgbdFrame> frames;
    for (int i = 0; i < std::min(seq.NumFrames(), BenchFrames()); ++i)
      frames.push_back(seq.Load(i));
    it = cache.emplace(scene, std::make_pair(seq.info().intrinsics, std::move(frames))).first;
  }
  *intr = it->second.first;
  return it->second.second;
}

void BM_Pipeline(benchmark::State& state) {
  const std::string scene = kScenes[state.range(0)];
  const bool fast = state.range(1) != 0;
  jr::Intrinsics intr;
  const auto& frames = Frames(scene, &intr);
  std::vector<std::string> sets = {"ba.mode=async"};
  if (fast) sets.push_back("frontend.points.upsample=false");
  jr::ResolvedConfig rc = jr::ResolvePipelineConfig("", sets);
  const jr::Vocabulary vocab =
      jr::LoadVocabulary(jr::test::SourceDir() / "scenes/vocab/default_k64.vocab");
  std::map<std::string, double> stage_ms;
  int64_t processed = 0;
  for (auto _ : state) {
    jr::Pipeline pipe(rc.options, intr, &vocab, 0);
    for (size_t i = 0; i < frames.size(); ++i) {
      const jr::FrameOutput out =
          pipe.ProcessFrame(static_cast<int>(i), i / 30.0, frames[i].rgb, frames[i].depth);
      for (const auto& [name, ms] : out.timings_ms) stage_ms[name] += ms;
      ++processed;
    }
    pipe.Finish();
  }
  state.SetLabel(scene + (fast ? " fast" : " default"));
  state.counters["fps"] =
      benchmark::Counter(static_cast<double>(processed), benchmark::Counter::kIsRate);
  for (const auto& [name, ms] : stage_ms) {
    state.counters[name + "_ms"] = ms / static_cast<double>(std::max<int64_t>(1, processed));
  }
}
BENCHMARK(BM_Pipeline)
    ->ArgsProduct({{0, 1, 2, 3, 4, 5}, {0, 1}})
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
