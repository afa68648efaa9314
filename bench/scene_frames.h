#pragma once
// The shipped scenes' rendered frames for the benchmarks (bench_pipeline, bench_frontend). Each
// scene is rendered once (noise on, the scene's seed) into $TMPDIR/jr_bench_pipeline/<scene>,
// again only when its renderer version or scene file changed or it has too few frames, and its
// frames are loaded into memory before timing, so neither rendering nor disk reads are measured.
//   JR_BENCH_FRAMES=N limits the frames per scene (default 60).
#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "core/fs.h"
#include "io/hash.h"
#include "io/json.h"
#include "io/sequence.h"
#include "render/render_sequence.h"
#include "scene/scene.h"
#include "support/test_util.h"

namespace jr::bench {

// Benchmark argument i is kScenes[i].
inline constexpr const char* kScenes[] = {"static_only",
                                          "paper_scene1_desk_discrete",
                                          "paper_scene2_robot_toy",
                                          "paper_scene3_office_two_instances",
                                          "two_objects_simultaneous",
                                          "object_dominant_view"};
inline constexpr int kNumScenes = static_cast<int>(sizeof(kScenes) / sizeof(kScenes[0]));

inline int BenchFrames() {
  const char* e = std::getenv("JR_BENCH_FRAMES");
  return e ? std::max(2, std::atoi(e)) : 60;
}

// The first BenchFrames() frames of `scene` and, in *intr, its intrinsics.
inline const std::vector<RgbdFrame>& SceneFrames(const std::string& scene, Intrinsics* intr) {
  namespace fs = std::filesystem;
  static std::map<std::string, std::pair<Intrinsics, std::vector<RgbdFrame>>> cache;
  auto it = cache.find(scene);
  if (it == cache.end()) {
    const fs::path dir = fs::temp_directory_path() / "jr_bench_pipeline" / scene;
    const fs::path scene_file = test::SourceDir() / "scenes" / (scene + ".json");
    bool current = false;
    if (fs::exists(dir / "sequence.json")) {
      const Json j = LoadJsonFile(dir / "sequence.json");
      current = j.contains("source") && j["source"].value("renderer", "") == kRendererVersion &&
                j["source"].value("scene_hash", "") == HashHex(ReadFileToString(scene_file)) &&
                Sequence::Open(dir).NumFrames() >= BenchFrames();
    }
    if (!current) {
      RenderOptions opt;
      opt.frames = BenchFrames();
      opt.overwrite = true;
      opt.progress = false;
      RenderSequence(LoadScene(scene_file), dir, opt);
    }
    const Sequence seq = Sequence::Open(dir);
    std::vector<RgbdFrame> frames;
    for (int i = 0; i < std::min(seq.NumFrames(), BenchFrames()); ++i)
      frames.push_back(seq.Load(i));
    it = cache.emplace(scene, std::make_pair(seq.info().intrinsics, std::move(frames))).first;
  }
  *intr = it->second.first;
  return it->second.second;
}

}  // namespace jr::bench
