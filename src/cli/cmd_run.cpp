// jointrecon run: the joint reconstruction pipeline over one sequence, writing the run folder of
// docs/run-folder.md (docs/pipeline.md describes the config).
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <iostream>

#include "cli/args.h"
#include "core/error.h"
#include "core/log.h"
#include "core/provenance.h"
#include "io/sequence.h"
#include "pipeline/config.h"
#include "pipeline/run.h"

namespace jr::cli {

namespace {

// A relative vocabulary path is looked up in the working directory, then in the source tree
// the binary was built in (build/bin/../..), so `jointrecon run` works from anywhere.
std::string ResolveVocabulary(const std::string& path) {
  namespace fs = std::filesystem;
  if (path.empty() || fs::path(path).is_absolute() || fs::exists(path)) return path;
  const fs::path exe = ExeDir();
  for (const fs::path& base : {exe / ".." / "..", exe / ".."}) {
    if (fs::exists(base / path)) return fs::weakly_canonical(base / path).string();
  }
  return path;  // LoadVocabulary names it in the error
}

}  // namespace

const char* CmdRunSummary() {
  return "run the joint reconstruction pipeline on a sequence and write a run folder";
}

int CmdRun(int argc, char** argv) {
  ArgParser p("run", "SEQ --out RUN [--config C] [--set k=v]... [--force] [--seed S]",
              "Runs the pipeline (static map + object maps, detection, multi-group registration,\n"
              "classification, map update, bundle adjustment) on SEQ and writes RUN\n"
              "(docs/run-folder.md). The config is the defaults of every option, then --config,\n"
              "then each --set in order; unknown keys are errors (docs/pipeline.md).\n"
              "--print-config prints the resolved config and exits. Never reads ground truth.");
  p.Positional("SEQ", "sequence folder");
  p.Option("out", "RUN", "output run folder (must not exist unless --force)");
  p.Option("config", "C", "JSON config merged over the defaults");
  p.Option("set", "k=v", "override one config value, e.g. ba.mode=off", true);
  p.Option("seed", "S", "random seed (default 0)");
  p.Option("frames", "N", "process only the first N frames");
  p.Option("init-object-mask", "PNG", "same as --set init.object_mask=PNG");
  p.Flag("fast",
         "the fast preset (docs/pipeline.md): SIFT without its upsampled octave, BA over the last "
         "10 keyframes");
  p.Flag("print-config", "print the resolved config JSON and exit");
  p.Flag("quiet", "no progress on stderr");
  p.Flag("verbose", "debug log on stderr (per-segment detection statistics)");
  p.Flag("force", "replace RUN if it exists");
  if (!p.Parse(argc, argv)) return 0;
  if (p.Has("verbose")) SetLogLevel(LogLevel::kDebug);

  std::vector<std::string> sets;
  if (p.Has("fast")) sets = FastPresetSets();
  for (const std::string& s : p.GetAll("set")) sets.push_back(s);
  if (auto m = p.Get("init-object-mask")) sets.push_back("init.object_mask=\"" + *m + "\"");
  ResolvedConfig rc = ResolvePipelineConfig(p.GetOr("config", ""), sets);
  rc.options.vocabulary = ResolveVocabulary(rc.options.vocabulary);
  if (p.Has("print-config")) {
    std::cout << DumpJson(rc.json);
    return 0;
  }
  const auto out = p.Get("out");
  if (!out) throw UsageError("--out RUN is required");
  const long long seed = p.GetInt("seed", 0);
  if (seed < 0) throw UsageError("--seed must be >= 0");
  const long long frames = p.GetInt("frames", 0);
  if (frames < 0) throw UsageError("--frames must be >= 0");

  const Sequence seq = Sequence::Open(p.positionals()[0]);
  RunOptions ro;
  ro.out_dir = *out;
  ro.overwrite = p.Has("force");
  ro.seed = static_cast<uint64_t>(seed);
  ro.config = rc.json;
  ro.pipeline = rc.options;
  ro.max_frames = static_cast<int>(frames);
  ro.progress = !p.Has("quiet");
  ro.git_commit = GitCommitOf(ExeDir());
  if (ro.git_commit.empty()) ro.git_commit = GitCommitOf(std::filesystem::current_path());
  const RunSummary sum = RunPipeline(seq, ro);
  std::cout << "run " << *out << ": " << sum.Format();
  return 0;
}

}  // namespace jr::cli
