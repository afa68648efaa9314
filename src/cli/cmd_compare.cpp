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

// The batch host factor and its probes, null where none was found (--host-scaling run or off,
// or no pair with comparable probes).
static Json NullIfZero(double x) { return x > 0 ? Json(x) : Json(); }

int CmdCompare(int argc, char** argv) {
  ArgParser p(
      "compare",
      "BASE NEW [--tolerances T.json] [--all] [--no-runtime] [--host-scaling MODE] [--json FILE]",
      "Pairs the result rows of BASE and NEW (batch folders or results.jsonl files) by\n"
      "(sequence, overrides, seed), takes the median over repeated runs, and checks every metric\n"
      "that has a tolerance rule (default: results/tolerances.json of the source tree). Prints\n"
      "what got better, worse or stayed. Run times of rules marked host_scaled are compared\n"
      "after scaling NEW by how fast the host was (runtime.host_probe_ms, measured around each\n"
      "run): by default by the median probe of BASE's rows over NEW's, for pairs whose rows\n"
      "both have one. Exit 0: no regression; 1: a regression (named); 2: bad usage.");
  p.Positional("BASE", "baseline batch folder or results.jsonl");
  p.Positional("NEW", "new batch folder or results.jsonl");
  p.Option("tolerances", "T.json", "tolerance rules (docs/batch.md)");
  p.Flag("all", "list every metric, not only changes beyond tolerance");
  p.Flag("no-runtime", "do not gate timing metrics (results from different machines)");
  p.Option("host-scaling", "MODE",
           "batch (default): one factor for all pairs, the ratio of the median host probes; "
           "run: each pair by its own two probes (noisier: docs/batch.md, \"Host speed\"); "
           "off: raw run times");
  p.Flag("no-host-scaling", "the same as --host-scaling off");
  p.Option("json", "FILE", "also write the comparison as JSON");
  if (!p.Parse(argc, argv)) return 0;
  if (p.positionals().size() != 2) throw UsageError("expected BASE and NEW");
  if (p.Has("no-host-scaling") && p.Has("host-scaling") && p.GetOr("host-scaling", "") != "off") {
    throw UsageError("--no-host-scaling contradicts --host-scaling " + p.GetOr("host-scaling", ""));
  }
  batch::CompareOptions opt;
  opt.runtime = !p.Has("no-runtime");
  const std::string scaling = p.Has("no-host-scaling") ? "off" : p.GetOr("host-scaling", "batch");
  if (scaling == "batch") {
    opt.host_scaling = batch::HostScaling::kBatch;
  } else if (scaling == "run") {
    opt.host_scaling = batch::HostScaling::kPerRun;
  } else if (scaling == "off") {
    opt.host_scaling = batch::HostScaling::kOff;
  } else {
    throw UsageError("--host-scaling must be batch, run or off, got '" + scaling + "'");
  }
  const std::string tol_path = p.GetOr("tolerances", batch::DefaultTolerancesPath().string());
  const batch::Tolerances tol = batch::Tolerances::Load(tol_path);
  const auto base = batch::ReadResults(p.positionals()[0]);
  const auto next = batch::ReadResults(p.positionals()[1]);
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
                                              {"host_scaling", scaling},
                                              {"host_speed", NullIfZero(r.host_speed)},
                                              {"base_probe_ms", NullIfZero(r.base_probe_ms)},
                                              {"new_probe_ms", NullIfZero(r.new_probe_ms)},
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
