// jointrecon compare: the regression gate between two batch results (docs/batch.md).
#include <cstdio>

#include "cli/args.h"
#include "core/error.h"
#include "core/fs.h"
#include "eval/batch/compare.h"
#include "io/json.h"

namespace jr::cli {

const char* CmdCompareSummary() {
  return "compare two batch results; exit 1 on a regression beyond tolerance";
}

int CmdCompare(int argc, char** argv) {
  ArgParser p(
      "compare",
      "BASE NEW [--tolerances T.json] [--all] [--no-runtime] [--no-host-scaling] [--json FILE]",
      "Pairs the result rows of BASE and NEW (batch folders or results.jsonl files) by\n"
      "(sequence, overrides, seed), takes the median over repeated runs, and checks every metric\n"
      "that has a tolerance rule (default: results/tolerances.json of the source tree). Prints\n"
      "what got better, worse or stayed. Run times of rules marked host_scaled are compared\n"
      "after scaling NEW by the ratio of the two runs' host probes (runtime.host_probe_ms: how\n"
      "fast the host was around each run), when both have one. Exit 0: no regression; 1: a\n"
      "regression (named); 2: bad usage.");
  p.Positional("BASE", "baseline batch folder or results.jsonl");
  p.Positional("NEW", "new batch folder or results.jsonl");
  p.Option("tolerances", "T.json", "tolerance rules (docs/batch.md)");
  p.Flag("all", "list every metric, not only changes beyond tolerance");
  p.Flag("no-runtime", "do not gate timing metrics (results from different machines)");
  p.Flag("no-host-scaling", "compare host_scaled run times raw, not scaled by the host probes");
  p.Option("json", "FILE", "also write the comparison as JSON");
  if (!p.Parse(argc, argv)) return 0;
  if (p.positionals().size() != 2) throw UsageError("expected BASE and NEW");
  const std::string tol_path = p.GetOr("tolerances", batch::DefaultTolerancesPath().string());
  const batch::Tolerances tol = batch::Tolerances::Load(tol_path);
  const auto base = batch::ReadResults(p.positionals()[0]);
  const auto next = batch::ReadResults(p.positionals()[1]);
  batch::CompareOptions opt;
  opt.runtime = !p.Has("no-runtime");
  opt.host_scaling = !p.Has("no-host-scaling");
  const batch::CompareResult r = batch::CompareResults(base, next, tol, opt);
  std::printf("%s", batch::FormatCompare(r, p.Has("all")).c_str());
  if (p.Has("json")) {
    Json entries = Json::array();
    for (const auto& e : r.entries) {
      if (e.verdict == batch::Verdict::kSame && !e.regression) continue;
      Json entry = {{"run", e.pair}, {"metric", e.metric},         {"base", e.base},
                    {"new", e.next}, {"regression", e.regression}, {"why", e.why}};
      if (e.host_scale != 1.0) {
        entry["new_raw"] = e.next_raw;
        entry["host_scale"] = e.host_scale;
      }
      entries.push_back(entry);
    }
    WriteFileAtomic(*p.Get("json"), DumpJson({{"pairs", r.pairs},
                                              {"regressions", r.regressions},
                                              {"better", r.better},
                                              {"worse", r.worse},
                                              {"host_scaled_pairs", r.host_scaled_pairs},
                                              {"changes", entries}}));
  }
  if (r.regressions > 0) {
    for (const auto& e : r.entries) {
      if (e.regression) {
        std::fprintf(stderr, "jointrecon compare: regression: %s of %s: %s\n", e.metric.c_str(),
                     e.pair.c_str(), e.why.c_str());
      }
    }
    return 1;
  }
  return 0;
}

}  // namespace jr::cli
