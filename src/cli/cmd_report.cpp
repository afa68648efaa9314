// jointrecon report: HTML report of a run folder or of a batch folder (docs/report.md).
#include <cstdio>
#include <filesystem>

#include "cli/args.h"
#include "core/error.h"
#include "eval/report/report.h"

namespace jr::cli {

const char* CmdReportSummary() {
  return "HTML report (renderings, overlays, charts) of a run or a batch folder";
}

int CmdReport(int argc, char** argv) {
  ArgParser p(
      "report", "RUN|BATCH_DIR --out DIR [--gt SEQ] [--baseline BATCH] [--force]",
      "Writes DIR/index.html with PNG images: for a run folder (docs/run-folder.md) the maps\n"
      "fused from keyframes rendered with OSMesa, each object model from 4 viewpoints next\n"
      "to the ground-truth model, trajectories, keyframe overlays, charts and the metrics\n"
      "(with --gt SEQ also objects[].model_accuracy_m / model_completeness, written into\n"
      "RUN/metrics.json). For a batch folder (results.jsonl/results.csv) a sortable table of\n"
      "runs, coloured against --baseline, and per-metric box plots. The page is\n"
      "self-contained (relative links, no network). Missing inputs are listed in the\n"
      "report instead of failing. Exit 0: written; 1: not a run or batch folder; 2: usage.");
  p.Positional("FOLDER", "run folder or batch folder");
  p.Option("out", "DIR", "report folder (required)");
  p.Option("gt", "SEQ", "sequence with ground truth (run reports)");
  p.Option("baseline", "BATCH", "baseline batch folder or results file (batch reports)");
  p.Option("bench", "FILE",
           "end-to-end benchmark JSON (bench_pipeline --benchmark_out) shown in batch reports "
           "(default: BATCH_DIR/bench_pipeline.json if present)");
  p.Option("tolerance", "REL", "relative change coloured as better/worse (default 0.05)");
  p.Option("overlays", "N", "keyframes with overlays (default 6)");
  p.Option("python", "PATH", "Python with matplotlib for the charts (default /usr/bin/python3)");
  p.Flag("force", "replace DIR if it exists");
  p.Flag("read-only", "do not write model quality into RUN/metrics.json");
  if (!p.Parse(argc, argv)) return 0;
  if (!p.Has("out")) throw UsageError("--out DIR is required");
  const std::filesystem::path in = p.positionals()[0], out = *p.Get("out");
  report::ReportResult res;
  if (report::IsBatchFolder(in)) {
    report::BatchReportOptions o;
    o.baseline = p.GetOr("baseline", "");
    o.tolerance = p.GetDouble("tolerance", o.tolerance);
    o.bench = p.GetOr("bench", "");
    o.force = p.Has("force");
    o.python = p.GetOr("python", o.python);
    try {
      o.Check();
    } catch (const Error& e) {
      throw UsageError(e.what());
    }
    res = report::WriteBatchReport(in, out, o);
  } else {
    report::ReportOptions o;
    o.gt_sequence = p.GetOr("gt", "");
    o.force = p.Has("force");
    o.update_run_metrics = !p.Has("read-only");
    o.overlay_frames = static_cast<int>(p.GetInt("overlays", o.overlay_frames));
    o.python = p.GetOr("python", o.python);
    try {
      o.Check();
    } catch (const Error& e) {
      throw UsageError(e.what());
    }
    res = report::WriteRunReport(in, out, o);
  }
  for (const auto& m : res.missing) std::fprintf(stderr, "missing: %s\n", m.c_str());
  std::printf("wrote %s (%zu images, %.2f s)\n", res.index_html.c_str(), res.images.size(),
              res.seconds);
  return 0;
}

}  // namespace jr::cli
