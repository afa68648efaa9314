// jointrecon eval: scores a run folder against a sequence's ground truth (docs/run-folder.md).
#include <algorithm>
#include <cstdio>

#include "cli/args.h"
#include "core/error.h"
#include "eval/evaluate.h"
#include "eval/run_folder.h"
#include "io/groundtruth.h"
#include "io/sequence.h"

namespace jr::cli {

const char* CmdEvalSummary() {
  return "score a run folder against ground truth (writes RUN/metrics.json)";
}

int CmdEval(int argc, char** argv) {
  ArgParser p(
      "eval", "RUN --gt SEQ [--out FILE] [--alignment se3|sim3|origin|none]",
      "Scores the run folder RUN (docs/run-folder.md) against the ground truth of the sequence "
      "SEQ:\n"
      "camera ATE/RPE/coverage, object pose errors, detection latency, mask IoU, point\n"
      "classification, map contamination and runtime. Writes metrics.json (and per-frame CSV side\n"
      "files next to it) and prints a table. Exit 0: scored; 1: nothing scorable or contradictory\n"
      "inputs (e.g. a run made on another sequence); 2: bad usage.");
  p.Positional("RUN", "run folder");
  p.Option("gt", "SEQ", "sequence folder with the ground truth (required)");
  p.Option("out", "FILE", "metrics file (default RUN/metrics.json)");
  p.Option("alignment", "MODE", "camera ATE alignment: se3 (default), sim3, origin, none");
  p.Option("rpe-delta", "FRAMES", "fixed RPE delta in frames (default: 1 s of frames)");
  p.Option("max-dt", "SECONDS", "timestamp tolerance for recorded sequences (default 0.02)");
  p.Flag("no-iou", "skip the mask IoU of labels/*.png");
  p.Flag("no-checksum", "do not compare the sequence checksum recorded in config.json");
  p.Flag("quiet", "do not print the table");
  if (!p.Parse(argc, argv)) return 0;
  if (!p.Has("gt")) throw UsageError("--gt SEQ is required");
  const std::filesystem::path run_dir = p.positionals()[0];
  eval::EvalOptions opt;
  try {
    opt.alignment = eval::ParseAlignmentMode(p.GetOr("alignment", "se3"));
  } catch (const Error& e) {
    throw UsageError(std::string("--") + e.what());
  }
  opt.rpe_delta_frames = static_cast<int>(p.GetInt("rpe-delta", 0));
  opt.max_dt_s = p.GetDouble("max-dt", opt.max_dt_s);
  opt.synthetic_dt_s = std::min(opt.synthetic_dt_s, opt.max_dt_s);
  opt.mask_iou = !p.Has("no-iou");
  opt.verify_checksum = !p.Has("no-checksum");
  try {
    opt.Check();
  } catch (const Error& e) {
    throw UsageError(e.what());
  }

  const eval::RunFolder run = eval::LoadRunFolder(run_dir);
  const Sequence seq = Sequence::Open(*p.Get("gt"));
  const GroundTruth gt = LoadGroundTruth(seq);
  const eval::EvalResult res = eval::Evaluate(run, seq, gt, opt);
  const std::filesystem::path out = p.GetOr("out", (run_dir / "metrics.json").string());
  eval::WriteEvalResult(res, out);
  for (const auto& w : res.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
  if (!p.Has("quiet")) std::printf("%s", eval::FormatSummaryTable(res.metrics).c_str());
  std::printf("wrote %s\n", out.c_str());
  if (!res.scorable) {
    std::fprintf(stderr, "jointrecon eval: error: nothing in %s could be scored against %s\n",
                 run_dir.c_str(), seq.dir().c_str());
    return 1;
  }
  return 0;
}

}  // namespace jr::cli
