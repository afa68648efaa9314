// jointrecon batch: runs a manifest of (sequence, config, seed) runs and records one result row
// per run (docs/batch.md).
#include <cstdio>
#include <cstdlib>

#include "cli/args.h"
#include "core/error.h"
#include "core/log.h"
#include "eval/batch/process.h"
#include "eval/batch/runner.h"
#include "pipeline/config.h"
#include "render/render_sequence.h"

namespace jr::cli {

const char* CmdBatchSummary() {
  return "run + score a manifest of sequences x config grid x seeds (sweeps, Slurm)";
}

int CmdBatch(int argc, char** argv) {
  ArgParser p(
      "batch",
      "MANIFEST --out DIR [--jobs N] [--shard i/N] [--resume] [--timeout S] [--set k=v]...\n"
      "       jointrecon batch MANIFEST --out DIR --emit-slurm FILE [--slurm-tasks N]\n"
      "       jointrecon batch --merge DIR",
      "Runs `jointrecon run` and `jointrecon eval` for every (sequence, grid point, seed) of the\n"
      "manifest (docs/batch.md), each in its own process, and writes DIR/results.jsonl and\n"
      "DIR/results.csv (one row per run), DIR/job.log, the run folders in DIR/runs/ and their\n"
      "logs in DIR/logs/. Exit 0: every run ok; 1: a run failed (its row says why) or bad input\n"
      "(nothing is run); 2: bad usage. Inside a Slurm array (SLURM_ARRAY_TASK_ID/COUNT) it runs\n"
      "that task's shard. JR_BATCH_RUN_COMMAND replaces `jointrecon run` (tests, other systems).");
  p.Positional("MANIFEST", "manifest JSON (docs/batch.md)", false);
  p.Option("out", "DIR", "batch folder");
  p.Option("jobs", "N", "runs in parallel (default 1)");
  p.Option("shard", "i/N", "run only shard i of N (0-based); results in DIR/shards/i-of-N/");
  p.Flag("resume", "keep verified ok rows of DIR, rerun failed and missing runs");
  p.Option("timeout", "S", "seconds per run (run + eval); the group is killed after it");
  p.Option("set", "KEY=VALUE", "config override on top of the manifest", true);
  p.Option("cache", "DIR",
           "rendered-scene cache (default: the manifest's cache_dir, else DIR/cache)");
  p.Option("emit-slurm", "FILE", "write an sbatch array script instead of running");
  p.Option("slurm-tasks", "N", "array tasks of --emit-slurm (default: one per run)");
  p.Option("slurm-partition", "NAME", "sbatch --partition of --emit-slurm");
  p.Option("slurm-time", "LIMIT", "sbatch --time of --emit-slurm");
  p.Option("merge", "DIR", "gather DIR/shards/*/results.jsonl into DIR/results.{jsonl,csv}");
  p.Flag("quiet", "no progress lines");
  if (!p.Parse(argc, argv)) return 0;
  if (p.Has("quiet")) SetLogLevel(LogLevel::kWarn);

  if (p.Has("merge")) {
    if (!p.positionals().empty() || p.Has("out")) {
      throw UsageError("--merge DIR takes no manifest and no --out");
    }
    const auto rows = batch::MergeShards(*p.Get("merge"));
    int failed = 0;
    for (const auto& r : rows) failed += !r.Ok();
    std::printf("merged %zu rows into %s/results.jsonl (%d failed)\n", rows.size(),
                p.Get("merge")->c_str(), failed);
    return failed ? 1 : 0;
  }
  if (p.positionals().empty()) throw UsageError("MANIFEST is required");
  if (!p.Has("out")) throw UsageError("--out DIR is required");

  batch::BatchOptions opt;
  opt.manifest = p.positionals()[0];
  opt.out_dir = *p.Get("out");
  opt.jobs = static_cast<int>(p.GetInt("jobs", 1));
  opt.resume = p.Has("resume");
  opt.timeout_s = p.GetDouble("timeout", 0);
  opt.sets = p.GetAll("set");
  if (p.Has("cache")) opt.cache_dir = *p.Get("cache");
  opt.jointrecon = batch::SelfExecutable();
  if (const char* rc = std::getenv("JR_BATCH_RUN_COMMAND"); rc && *rc) {
    opt.run_command = batch::SplitCommand(rc);
  } else {
    // The default run command is this binary's `run`: its --print-config is computed here.
    opt.run_defaults = ResolvePipelineConfig("", {}).json;
  }
  opt.renderer_version = kRendererVersion;
  opt.progress = !p.Has("quiet");
  if (p.Has("shard")) {
    const std::string s = *p.Get("shard");
    int i = -1, n = -1;
    char tail = 0;
    if (std::sscanf(s.c_str(), "%d/%d%c", &i, &n, &tail) != 2 || n < 1 || i < 0 || i >= n) {
      throw UsageError("--shard " + s + ": expected i/N with 0 <= i < N");
    }
    opt.shard_index = i;
    opt.shard_count = n;
  } else if (batch::ShardFromSlurmEnvironment(&opt.shard_index, &opt.shard_count)) {
    LogInfo("batch: Slurm array task: shard ", opt.shard_index, "/", opt.shard_count);
  }
  try {
    opt.Check();
  } catch (const Error& e) {
    throw UsageError(e.what());
  }

  if (p.Has("emit-slurm")) {
    batch::SlurmOptions so;
    so.tasks = static_cast<int>(p.GetInt("slurm-tasks", 0));
    if (so.tasks < 0) throw UsageError("--slurm-tasks must be >= 1");
    so.partition = p.GetOr("slurm-partition", "");
    so.time_limit = p.GetOr("slurm-time", "");
    const int tasks = batch::EmitSlurmScript(opt, so, *p.Get("emit-slurm"));
    std::printf("wrote %s: %d array tasks; submit with: bash %s --submit\n",
                p.Get("emit-slurm")->c_str(), tasks, p.Get("emit-slurm")->c_str());
    return 0;
  }

  const batch::BatchResult r = batch::RunBatch(opt);
  std::printf("%d runs: %d ok, %d failed, %d kept from before; %.1f s (children %.1f s)\n",
              r.planned, r.ok, r.failed, r.skipped, r.wall_s, r.children_s);
  std::printf("results: %s/results.csv\n", r.results_dir.c_str());
  for (const auto& id : r.failed_ids) std::fprintf(stderr, "failed: %s\n", id.c_str());
  return r.failed ? 1 : 0;
}

}  // namespace jr::cli
