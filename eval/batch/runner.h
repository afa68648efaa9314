#pragma once
// The batch runner (docs/batch.md): expands a manifest into runs, renders scene inputs into a
// cache, runs `run` + `eval` for each run as child processes, and records one row per run.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "eval/batch/manifest.h"
#include "eval/batch/results.h"

namespace jr::batch {

struct BatchOptions {
  std::filesystem::path manifest;    // the manifest file
  std::filesystem::path out_dir;     // the batch folder
  int jobs = 1;                      // runs in parallel, [1, 256]
  int shard_index = 0;               // this process runs the plan entries k with k % count == index
  int shard_count = 1;               // 1: unsharded; >1: results go to DIR/shards/<i>-of-<N>/
  bool resume = false;               // keep verified ok rows, rerun the rest
  double timeout_s = 0;              // s per run (run + eval); 0: the manifest's (0 there: none)
  std::vector<std::string> sets;     // --set key=value on top of the manifest
  std::filesystem::path cache_dir;   // rendered scenes; empty: the manifest's, else DIR/cache
  std::filesystem::path jointrecon;  // the binary for render, eval and (by default) run
  // Replaces "<jointrecon> run"; it gets "SEQ --out RUN --config C [--seed S]" and must answer
  // "SEQ --print-config" with the default config JSON on stdout (without reading SEQ). Empty:
  // {jointrecon, "run"}.
  std::vector<std::string> run_command;
  // The run command's --print-config output when the caller has it in-process (the batch is the
  // same binary as the default run command); saves one process start per batch. Unset: asked.
  std::optional<Json> run_defaults;
  std::string renderer_version;  // part of the scene cache key
  bool progress = true;          // one line per finished run on stderr
  void Check() const;
};

// One (sequence, grid point, seed, repeat) of the plan.
struct PlannedRun {
  std::string id;
  int index = 0;
  const SequenceSpec* sequence = nullptr;
  std::filesystem::path sequence_dir;  // the folder the run reads (rendered into the cache)
  std::string sequence_checksum;
  Json overrides;
  std::optional<int64_t> seed;
  int repeat = 0;
  Json config;  // fully resolved
};

struct BatchPlan {
  Manifest manifest;
  Json defaults;                 // the run command's --print-config
  std::vector<PlannedRun> runs;  // every run of the manifest, in plan order
  std::string fingerprint;       // of the manifest content, --set and the run ids
};

// Loads the manifest, asks the run command for its defaults, resolves every config (all bad
// input is rejected here, before any run), renders missing scenes into the cache and computes
// the run ids. Throws jr::Error naming the file and field at fault.
BatchPlan PrepareBatchPlan(const BatchOptions& options);

struct BatchResult {
  int planned = 0;                    // runs of this shard
  int skipped = 0;                    // verified ok rows kept by --resume
  int ok = 0, failed = 0;             // rows of this shard at the end
  double wall_s = 0;                  // s, the whole batch call
  double children_s = 0;              // s, sum of run + eval child wall times of the runs made now
  std::filesystem::path results_dir;  // where results.jsonl/csv are
  std::vector<std::string> failed_ids;
};

BatchResult RunBatch(const BatchOptions& options);

// Gathers DIR/shards/*/results.jsonl into DIR/results.{jsonl,csv}; every planned run must have
// exactly one row. Returns the merged rows.
std::vector<ResultRow> MergeShards(const std::filesystem::path& out_dir);

struct SlurmOptions {
  int tasks = 0;           // array size; 0: one per run (at most 1000)
  std::string partition;   // empty: the cluster's default
  std::string time_limit;  // sbatch --time, empty: none
  int cpus_per_task = 1;
};

// Prepares the plan (renders scenes, writes DIR/batch.json) and writes an sbatch array script:
// task i runs shard i of N with --resume; `bash FILE --submit` submits it and a merge job that
// depends on it. Returns the number of tasks.
int EmitSlurmScript(const BatchOptions& options, const SlurmOptions& slurm,
                    const std::filesystem::path& script);

// Reads SLURM_ARRAY_TASK_ID / SLURM_ARRAY_TASK_COUNT (and _MIN); false when not in an array.
bool ShardFromSlurmEnvironment(int* index, int* count);

}  // namespace jr::batch
