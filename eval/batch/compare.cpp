#include "eval/batch/compare.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>
#include <sstream>

#include "core/error.h"
#include "io/json.h"

namespace jr::batch {
namespace fs = std::filesystem;
namespace {

bool Matches(const std::string& pattern, const std::string& name) {
  size_t p = 0, n = 0;
  while (p < pattern.size()) {
    if (pattern[p] == '*') {
      const size_t dot = name.find('.', n);
      n = dot == std::string::npos ? name.size() : dot;
      ++p;
    } else {
      if (n >= name.size() || pattern[p] != name[n]) return false;
      ++p;
      ++n;
    }
  }
  return n == name.size();
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

std::string Text(double x) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6g", x);
  return buf;
}

// A pair's reduced row: each numeric metric the median over its repeats; any failed repeat
// makes the pair failed.
struct Reduced {
  bool ok = true;
  std::string reason;
  std::map<std::string, double> numbers;
  std::set<std::string> nulls;
};

std::map<std::string, Reduced> Reduce(const std::vector<ResultRow>& rows) {
  std::map<std::string, std::vector<const ResultRow*>> groups;
  for (const auto& r : rows) groups[r.PairKey()].push_back(&r);
  std::map<std::string, Reduced> out;
  for (const auto& [key, group] : groups) {
    Reduced red;
    std::map<std::string, std::vector<double>> values;
    for (const ResultRow* r : group) {
      if (!r->Ok()) {
        red.ok = false;
        red.reason = r->reason;
        continue;
      }
      values["wall_time_s"].push_back(r->wall_time_s);
      for (auto it = r->metrics.begin(); it != r->metrics.end(); ++it) {
        if (it->is_number()) {
          values[it.key()].push_back(it->get<double>());
        } else if (it->is_boolean()) {
          values[it.key()].push_back(it->get<bool>() ? 1 : 0);
        } else if (it->is_null()) {
          red.nulls.insert(it.key());
        }
      }
    }
    for (auto& [m, v] : values) {
      red.numbers[m] = Median(v);
      red.nulls.erase(m);
    }
    out[key] = std::move(red);
  }
  return out;
}

}  // namespace

Tolerances Tolerances::Load(const fs::path& file) {
  const Json j = LoadJsonFile(file);
  JsonFields f(j, file.string());
  Tolerances t;
  f.String("comment", "");
  JsonFields metrics = f.Object("metrics");
  const Json& m = f.Raw("metrics");
  for (auto it = m.begin(); it != m.end(); ++it) {
    JsonFields r = metrics.Object(it.key());
    ToleranceRule rule;
    rule.pattern = it.key();
    rule.abs = r.Number("abs", 0);
    rule.rel = r.Number("rel", 0);
    JR_CHECK(rule.abs >= 0 && rule.rel >= 0, r.where(), ": abs and rel must be >= 0");
    const std::string better = r.String("better");
    JR_CHECK(better == "lower" || better == "higher", r.Where("better"),
             ": expected \"lower\" or \"higher\"");
    rule.better = better == "lower" ? -1 : 1;
    rule.runtime = r.Bool("runtime", false);
    rule.host_scaled = r.Bool("host_scaled", false);
    JR_CHECK(!rule.host_scaled || rule.runtime, r.Where("host_scaled"),
             ": only a runtime metric can be host_scaled");
    r.String("comment", "");
    r.Finish();
    t.rules.push_back(rule);
  }
  f.Finish();
  return t;
}

const ToleranceRule* Tolerances::Find(const std::string& metric) const {
  const ToleranceRule* best = nullptr;
  size_t best_literal = 0;
  for (const auto& r : rules) {
    if (r.pattern == metric) return &r;
    if (!Matches(r.pattern, metric)) continue;
    const size_t literal = r.pattern.size() - std::count(r.pattern.begin(), r.pattern.end(), '*');
    if (!best || literal > best_literal) {
      best = &r;
      best_literal = literal;
    }
  }
  return best;
}

// An entry without a delta or host scaling (those are set where a number is compared).
static CompareEntry Entry(const std::string& pair, const std::string& metric, std::string base,
                          std::string next, Verdict verdict, bool regression, std::string why) {
  CompareEntry e;
  e.pair = pair;
  e.metric = metric;
  e.base = std::move(base);
  e.next = std::move(next);
  e.verdict = verdict;
  e.regression = regression;
  e.why = std::move(why);
  return e;
}

CompareResult CompareResults(const std::vector<ResultRow>& base, const std::vector<ResultRow>& next,
                             const Tolerances& tol, const CompareOptions& opt) {
  const auto b = Reduce(base), n = Reduce(next);
  CompareResult res;
  res.host_scaling = opt.host_scaling;
  // The probes (base, new) of each ok pair whose two rows can be compared by them.
  std::map<std::string, std::pair<double, double>> probes;
  if (opt.host_scaling != HostScaling::kOff) {
    const auto number = [](const Reduced& r, const char* key) {
      const auto it = r.numbers.find(key);
      return it == r.numbers.end() ? 0.0 : it->second;
    };
    for (const auto& [key, br] : b) {
      const auto it = n.find(key);
      if (it == n.end() || !br.ok || !it->second.ok) continue;
      const Reduced& nr = it->second;
      const double pb = number(br, "runtime.host_probe_ms");
      const double pn = number(nr, "runtime.host_probe_ms");
      if (pb > 0 && pn > 0 &&
          number(br, "runtime.host_probe_version") == number(nr, "runtime.host_probe_version")) {
        probes[key] = {pb, pn};
      }
    }
  }
  if (opt.host_scaling == HostScaling::kBatch && !probes.empty()) {
    std::vector<double> pbs, pns;
    for (const auto& [key, p] : probes) {
      pbs.push_back(p.first);
      pns.push_back(p.second);
    }
    res.base_probe_ms = Median(pbs);
    res.new_probe_ms = Median(pns);
    res.host_speed = res.base_probe_ms / res.new_probe_ms;
  }
  auto add = [&](CompareEntry e) {
    if (e.regression) ++res.regressions;
    if (e.verdict == Verdict::kBetter) ++res.better;
    if (e.verdict == Verdict::kWorse) ++res.worse;
    res.entries.push_back(std::move(e));
  };
  for (const auto& [key, br] : b) {
    auto it = n.find(key);
    if (it == n.end()) {
      add(Entry(key, "row", "present", "missing", Verdict::kOnlyBase, true,
                "the run is missing from NEW"));
      continue;
    }
    ++res.pairs;
    const Reduced& nr = it->second;
    if (br.ok && !nr.ok) {
      add(Entry(key, "status", "ok", "failed", Verdict::kWorse, true,
                "the run failed: " + nr.reason));
      continue;
    }
    if (!br.ok) {
      add(Entry(key, "status", "failed", nr.ok ? "ok" : "failed",
                nr.ok ? Verdict::kBetter : Verdict::kSame, false, ""));
      continue;
    }
    // NEW's host speed relative to BASE's (< 1: NEW ran on a slower host), from the host probes
    // (medians over repeats, as the metrics): this pair's or the batch's; 0 when this pair's
    // probes cannot be compared.
    double speed = 0.0;
    if (const auto p = probes.find(key); p != probes.end()) {
      speed = opt.host_scaling == HostScaling::kBatch ? res.host_speed
                                                      : p->second.first / p->second.second;
      ++res.host_scaled_pairs;
    }
    std::set<std::string> names;
    for (const auto& [m, v] : br.numbers) names.insert(m);
    for (const auto& [m, v] : nr.numbers) names.insert(m);
    for (const auto& m : names) {
      const ToleranceRule* rule = tol.Find(m);
      const bool gated = rule && (opt.runtime || !rule->runtime);
      auto bv = br.numbers.find(m), nv = nr.numbers.find(m);
      CompareEntry e = Entry(key, m, "", "", Verdict::kSame, false, "");
      if (bv == br.numbers.end()) {
        e.base = br.nulls.count(m) ? "null" : "-";
        e.next = Text(nv->second);
        e.verdict = Verdict::kOnlyNew;
        add(e);
        continue;
      }
      e.base = Text(bv->second);
      if (nv == nr.numbers.end()) {
        e.next = nr.nulls.count(m) ? "null" : "-";
        e.verdict = gated ? Verdict::kWorse : Verdict::kOnlyBase;
        e.regression = gated;
        e.why = "the metric is no longer computed";
        add(e);
        continue;
      }
      double next_value = nv->second;
      if (rule && rule->host_scaled && speed > 0) {
        // A time on a host `speed` times as fast takes `speed` times as long; a rate the inverse.
        e.host_scale = rule->better < 0 ? speed : 1.0 / speed;
        e.next_raw = Text(next_value);
        next_value *= e.host_scale;
      }
      e.next = Text(next_value);
      e.delta = next_value - bv->second;
      if (!rule) {
        e.verdict = e.delta == 0 ? Verdict::kSame : Verdict::kChanged;
        add(e);
        continue;
      }
      const double allowed = rule->abs + rule->rel * std::abs(bv->second);
      const double gain = e.delta * rule->better;  // > 0: improvement
      if (std::abs(e.delta) <= allowed) {
        e.verdict = Verdict::kSame;
        ++res.same;
      } else if (gain > 0) {
        e.verdict = Verdict::kBetter;
      } else {
        e.verdict = Verdict::kWorse;
        e.regression = gated;
        std::ostringstream why;
        why << (rule->better < 0 ? "rose" : "fell") << " by " << Text(std::abs(e.delta))
            << " > tolerance " << Text(allowed) << " (abs " << Text(rule->abs) << " + rel "
            << Text(rule->rel) << " x |base|, rule \"" << rule->pattern << "\")";
        if (e.host_scale != 1.0) {
          why << "; NEW is its raw " << e.next_raw << " x " << Text(e.host_scale)
              << " for the host probes";
        }
        e.why = why.str();
      }
      add(e);
    }
  }
  for (const auto& [key, nr] : n) {
    if (!b.count(key)) add(Entry(key, "row", "missing", "present", Verdict::kOnlyNew, false, ""));
  }
  return res;
}

fs::path DefaultTolerancesPath() {
  return fs::path(JR_BATCH_SOURCE_DIR) / "results" / "tolerances.json";
}

std::string FormatCompare(const CompareResult& r, bool all) {
  static const char* kNames[] = {"same",    "better",       "WORSE",
                                 "changed", "only in base", "only in new"};
  std::ostringstream os;
  char line[1024];
  std::snprintf(line, sizeof line, "%-9s %-40s %-14s %-14s %-12s %s\n", "verdict", "metric", "base",
                "new", "delta", "run (sequence overrides seed)");
  os << line;
  for (const auto& e : r.entries) {
    const bool show = all || e.regression || e.verdict == Verdict::kBetter ||
                      e.verdict == Verdict::kWorse || e.verdict == Verdict::kOnlyBase ||
                      (e.verdict == Verdict::kOnlyNew && e.metric == "row");
    if (!show) continue;
    std::snprintf(line, sizeof line, "%-9s %-40s %-14s %-14s %-12s %s\n",
                  e.regression ? "REGRESSED" : kNames[static_cast<int>(e.verdict)],
                  e.metric.c_str(), e.base.c_str(), e.next.c_str(),
                  e.base.empty() || e.next.empty() || e.delta == 0 ? "" : Text(e.delta).c_str(),
                  e.pair.c_str());
    os << line;
    if (e.regression) os << "          " << e.why << "\n";
  }
  if (r.host_scaled_pairs > 0 && r.host_scaling == HostScaling::kBatch) {
    os << "host_scaled run times of " << r.host_scaled_pairs << " of " << r.pairs
       << " pairs are scaled by " << Text(r.host_speed)
       << " for a time, its inverse for a rate: the median host probe of BASE, "
       << Text(r.base_probe_ms) << " ms, over NEW's, " << Text(r.new_probe_ms)
       << " ms (runtime.host_probe_ms)\n";
  } else if (r.host_scaled_pairs > 0) {
    os << "host_scaled run times of " << r.host_scaled_pairs << " of " << r.pairs
       << " pairs are scaled by the ratio of their own host probes (runtime.host_probe_ms)\n";
  }
  os << r.pairs << " paired runs: " << r.better << " better, " << r.worse << " worse, " << r.same
     << " same (gated metrics); " << r.regressions << " regression"
     << (r.regressions == 1 ? "" : "s") << "\n";
  return os.str();
}

}  // namespace jr::batch
