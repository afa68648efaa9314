#pragma once
// Compares two batch results (docs/batch.md): rows are paired by (sequence, overrides, seed);
// repeated rows of a pair are reduced to their median; every metric with a tolerance rule is
// gated: worse by more than abs + rel * |base| is a regression.
#include <filesystem>
#include <string>
#include <vector>

#include "eval/batch/results.h"

namespace jr::batch {

struct ToleranceRule {
  std::string pattern;   // metric name; "*" matches one dotted component ("objects.*.f1")
  double abs = 0;        // allowed change in the metric's unit
  double rel = 0;        // allowed change as a fraction of |base|
  int better = 0;        // -1: lower is better, +1: higher is better
  bool runtime = false;  // a timing metric (skipped by --no-runtime)
  // A time (better lower) or rate (better higher) that scales with the host's speed: compared
  // after scaling NEW by the host's speed relative to BASE's, from the host probes of the rows
  // (runtime.host_probe_ms, core/host_probe.h; CompareOptions::host_scaling).
  bool host_scaled = false;
};

struct Tolerances {
  std::vector<ToleranceRule> rules;
  // Loads results/tolerances.json-style files; strict (unknown keys, bad types are errors).
  static Tolerances Load(const std::filesystem::path& file);
  // The rule for a metric: an exact name first, else the matching pattern with most literal
  // characters; nullptr when none matches (the metric is reported, never gated).
  const ToleranceRule* Find(const std::string& metric) const;
};

enum class Verdict { kSame, kBetter, kWorse, kChanged, kOnlyBase, kOnlyNew };

struct CompareEntry {
  std::string pair;        // ResultRow::PairKey()
  std::string metric;      // flattened metric name, or "status" / "row"
  std::string base, next;  // values as text
  double delta = 0;        // next - base (numbers only)
  Verdict verdict = Verdict::kSame;
  bool regression = false;
  std::string why;  // for regressions: the tolerance that was exceeded
  // next / its raw value: the host scaling of a host_scaled metric (1 = not scaled), and the
  // value before scaling.
  double host_scale = 1.0;
  std::string next_raw;
};

// How the host's speed of NEW relative to BASE is found for host_scaled rules. Only rows whose
// probes can be compared count: both rows of an ok pair have runtime.host_probe_ms of the same
// runtime.host_probe_version.
enum class HostScaling {
  kOff,     // raw values
  kPerRun,  // each pair by its own two probes (base_probe / new_probe)
  // Every pair by one factor, the median probe of BASE's rows over the median probe of NEW's
  // (docs/batch.md, "Host speed"): a run's own probes, taken before and after its frames, read
  // up to 2x apart in one run of a 2-job batch (the sibling job busy or not), which a batch-wide
  // median does not.
  kBatch,
};

struct CompareOptions {
  bool runtime = true;  // false: timing rules are not gated (different machines)
  HostScaling host_scaling = HostScaling::kBatch;
};

struct CompareResult {
  std::vector<CompareEntry> entries;
  int pairs = 0, regressions = 0, better = 0, worse = 0, same = 0;
  int host_scaled_pairs = 0;  // pairs whose run times were scaled by their host probes
  HostScaling host_scaling = HostScaling::kOff;  // as used
  // kBatch: the median probes (ms) of the scaled pairs' BASE and NEW rows, and NEW's host speed
  // relative to BASE's (base / new; 0 when no pair could be scaled).
  double base_probe_ms = 0, new_probe_ms = 0, host_speed = 0;
};

CompareResult CompareResults(const std::vector<ResultRow>& base, const std::vector<ResultRow>& next,
                             const Tolerances& tolerances, const CompareOptions& options = {});

// results/tolerances.json of the source tree this binary was built from.
std::filesystem::path DefaultTolerancesPath();

// A text table: every regression and improvement (all entries with all = true), then a summary.
std::string FormatCompare(const CompareResult& result, bool all);

}  // namespace jr::batch
