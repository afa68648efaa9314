// jointrecon fescore: scores the frame front end on shipped scenes (issue 4, "Acceptance"; scorer
// in eval/frontend_quality.h). Renders each scene twice (with sensor noise: what the front end
// sees; without: the truth for 3D points), runs the front end on every rendered frame and compares
// it with the scene's true planes, the instance masks and the noise-free depth.
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <string>

#include "cli/args.h"
#include "core/error.h"
#include "core/fs.h"
#include "core/log.h"
#include "eval/frontend_quality.h"
#include "frontend/frontend.h"
#include "io/sequence.h"
#include "pipeline/config.h"
#include "render/render_sequence.h"
#include "scene/scene.h"

namespace jr::cli {
namespace {

namespace fs = std::filesystem;

void PrintHeader() {
  std::printf("%-34s %4s %5s %7s %7s %8s %8s %7s %6s %7s %7s %14s %6s %5s\n", "scene", "frm",
              "plan", "nrm_mx", "nrm_av", "off_mx", "off_av", "pur_mn", "objfr", "cov_mn", "pt_3s",
              "vlad r@1/3/5", "map", "plms");
  std::printf("%-34s %4s %5s %7s %7s %8s %8s %7s %6s %7s %7s %14s %6s %5s\n", "", "", ">=1%", "deg",
              "deg", "mm", "mm", "", "", "", "frac", "", "segs", "mean");
}

void PrintRow(const eval::SequenceQuality& q) {
  const eval::QualitySummary& s = q.summary;
  char vlad[64];
  if (s.vlad_queries > 0) {
    std::snprintf(vlad, sizeof(vlad), "%.2f/%.2f/%.2f", s.recall1, s.recall3, s.recall5);
  } else {
    std::snprintf(vlad, sizeof(vlad), "-");
  }
  std::printf(
      "%-34s %4d %2d/%-2d %6.2f%s %7.2f %7.1f%s %8.1f %6.3f%s %6d %6.3f%s %6.4f%s %14s %6.1f "
      "%5.1f\n",
      q.name.c_str(), s.frames, s.big_planes_matched, s.big_planes, s.normal_error_max_deg,
      s.pass_normal ? " " : "!", s.normal_error_mean_deg, 1000 * s.offset_error_max_m,
      s.pass_offset ? " " : "!", 1000 * s.offset_error_mean_m, s.purity_min,
      s.pass_purity ? " " : "!", s.object_frames, s.object_frames ? s.coverage_min : 1.0,
      s.pass_coverage ? " " : "!", s.point_fraction, s.pass_points ? " " : "!", vlad,
      s.vlad_mean_db, s.plane_ms_mean);
}

}  // namespace

const char* CmdFescoreSummary() {
  return "score the front end on scenes: true planes, purity, object coverage, 3D points, VLAD";
}

int CmdFescore(int argc, char** argv) {
  ArgParser p("fescore",
              "--scene SCENE.json [--scene ...] --out FILE.json [--vocab FILE] [--frames N] "
              "[--step K] [--work DIR]",
              "Renders each scene with and without sensor noise (the first N frames, every K-th),\n"
              "runs the front end on the noisy frames and scores it (docs/frontend.md, "
              "\"Scoring\"):\nplanes covering >= 1% of the image against the scene's true planes "
              "(normal and offset\nerror), plane purity, coverage of each moving object by pure "
              "segments, 3D points against\nthe noise-free depth, VLAD recall@1/3/5 of object "
              "segments among the earlier frames'\nsegments. Prints a table ('!' marks a missed "
              "criterion) and writes JSON.");
  p.Option("scene", "SCENE.json", "scene description", true);
  p.Option("out", "FILE.json", "JSON report");
  p.Option("vocab", "FILE", "VLAD vocabulary (default: none, no VLAD recall)");
  p.Option("frames", "N", "render only the first N frames (default: all)");
  p.Option("step", "K", "render every K-th frame (default 10)");
  p.Option("work", "DIR", "keep the rendered sequences here (default: a temporary folder)");
  p.Option("threads", "N", "front-end threads (default 1)");
  p.Flag("fast", "fast SIFT preset (points.upsample = false)");
  p.Option("set", "k=v", "override a front-end option, e.g. frontend.planes.refine=false", true);
  p.Flag("quiet", "no progress output");
  if (!p.Parse(argc, argv)) return 0;
  if (!p.Has("scene")) throw UsageError("fescore: at least one --scene is required");
  if (!p.Has("out")) throw UsageError("fescore: --out FILE.json is required");
  if (p.Has("quiet")) SetLogLevel(LogLevel::kWarn);
  RenderOptions render;
  if (p.Has("frames")) {
    const long long n = p.GetInt("frames", 0);
    if (n < 1 || n > 100000) throw UsageError("fescore: --frames must be in [1, 100000]");
    render.frames = static_cast<int>(n);
  }
  render.step = static_cast<int>(p.GetInt("step", 10));
  if (render.step < 1) throw UsageError("fescore: --step must be >= 1");
  render.overwrite = true;
  render.progress = false;
  FrontendOptions options = ResolveFrontendOptions(p.GetAll("set"), p.Has("fast"));
  options.num_threads = static_cast<int>(p.GetInt("threads", 1));
  options.Check();
  Vocabulary vocab;
  if (p.Has("vocab")) vocab = LoadVocabulary(*p.Get("vocab"));

  const bool keep = p.Has("work");
  const fs::path work =
      keep ? fs::path(*p.Get("work"))
           : fs::temp_directory_path() / ("jointrecon-fescore-" + std::to_string(::getpid()));
  fs::create_directories(work);
  const eval::FrontendQualityOptions qopt;
  Json report;
  report["format"] = "jointrecon-fescore/1";
  report["step"] = render.step;
  report["vocab"] = p.GetOr("vocab", "");
  report["scenes"] = Json::array();
  PrintHeader();
  bool all_pass = true;
  for (const std::string& file : p.GetAll("scene")) {
    const Scene scene = LoadScene(file);
    const fs::path noisy_dir = work / scene.name, clean_dir = work / (scene.name + "_clean");
    render.noise = true;
    RenderSequence(scene, noisy_dir, render);
    render.noise = false;
    RenderSequence(scene, clean_dir, render);
    const Sequence noisy = Sequence::Open(noisy_dir), clean = Sequence::Open(clean_dir);
    const Intrinsics intr = noisy.info().intrinsics;
    const eval::FrontendFn frontend = [&](const RgbdFrame& f, double* plane_ms) {
      FrontendResult r =
          ExtractFrameFeatures(f.rgb, f.depth, intr, options, vocab.k() > 0 ? &vocab : nullptr);
      if (plane_ms) *plane_ms = r.timings.planes_ms;
      return std::move(r.features);
    };
    const eval::SequenceQuality q = eval::ScoreSequence(scene, noisy, clean, frontend, qopt);
    PrintRow(q);
    std::fflush(stdout);
    const eval::QualitySummary& s = q.summary;
    all_pass = all_pass && s.pass_normal && s.pass_offset && s.pass_purity && s.pass_coverage &&
               s.pass_points;
    Json j = eval::ToJson(q);
    j["scene_file"] = file;
    report["scenes"].push_back(j);
  }
  report["all_pass"] = all_pass;
  WriteFileAtomic(*p.Get("out"), report.dump(1) + "\n");
  if (!keep) fs::remove_all(work);
  std::printf("wrote %s (%s)\n", p.Get("out")->c_str(),
              all_pass ? "all criteria met" : "some criteria missed: '!'");
  return 0;
}

}  // namespace jr::cli
