#!/usr/bin/env bash
# Nightly regression gate (docs/batch.md): builds, renders every shipped scene (cached across
# nights by scene content + seed + renderer version), runs the default manifest, compares the
# results with the committed baseline and writes a report folder. Exit 0: no failed run and no
# regression; 1: a run failed or a metric regressed beyond results/tolerances.json; 2: setup error.
# Usage: scripts/nightly.sh [REPORT_DIR]   (default: out/nightly/<UTC date>)
# Environment: JR_NIGHTLY_MANIFEST (default manifests/default.json), JR_NIGHTLY_BASELINE
# (default results/baseline), JR_NIGHTLY_JOBS (default 2), JR_NIGHTLY_CACHE (default out/cache),
# JR_NIGHTLY_NO_BUILD=1 to use an existing build/, JR_BIN (default build/bin/jointrecon),
# JR_NIGHTLY_COMPARE_ARGS (e.g. --no-runtime when the baseline came from another machine),
# JR_NIGHTLY_PERF=0 to skip the end-to-end benchmark (build/bin/bench_pipeline, about 6 min idle)
# and its gate against results/perf/bench_pipeline.json (scripts/perf-gate.py, fps within
# JR_NIGHTLY_PERF_TOL, default 0.3 relative, after scaling for the host probes; Debian's
# compare.py table beside it when installed). Both gates scale run times by the host probes
# (docs/batch.md, "Host speed"): compare by the batch's median probe against the baseline's,
# perf-gate.py by each benchmark's own.
set -uo pipefail
cd "$(dirname "$0")/.."
report="${1:-out/nightly/$(date -u +%Y-%m-%d)}"
manifest="${JR_NIGHTLY_MANIFEST:-manifests/default.json}"
baseline="${JR_NIGHTLY_BASELINE:-results/baseline}"
jobs="${JR_NIGHTLY_JOBS:-2}"
cache="${JR_NIGHTLY_CACHE:-out/cache}"
bin="${JR_BIN:-build/bin/jointrecon}"

if [ "${JR_NIGHTLY_NO_BUILD:-0}" != 1 ]; then
  bash scripts/build.sh || { echo "nightly: build failed" >&2; exit 2; }
fi
[ -x "$bin" ] || { echo "nightly: no $bin" >&2; exit 2; }
mkdir -p "$report"
{
  echo "commit:  $(git rev-parse HEAD 2>/dev/null || echo unknown)$(git diff --quiet 2>/dev/null || echo ' (dirty)')"
  echo "machine: $(hostname) $(nproc) cores, $(uname -sr)"
  echo "date:    $(date -u +%Y-%m-%dT%H:%M:%SZ)"
  echo "manifest: $manifest  baseline: $baseline"
} > "$report/provenance.txt"

# Physical plausibility of the shipped scenes (`jointrecon lint`, docs/scene-format.md): reported in
# scene_lint.txt, not gated here (SceneCheck.ShippedScenesHaveNoInterpenetration gates it).
"$bin" lint scenes/*.json > "$report/scene_lint.txt" 2>&1 ||
  echo "nightly: scene lint found interpenetrations (see $report/scene_lint.txt)" >&2

# A fresh batch folder each night; the scene cache is shared between nights.
rm -rf "$report/batch"
"$bin" batch "$manifest" --out "$report/batch" --jobs "$jobs" --cache "$cache" \
  2> >(tee "$report/batch.stderr" >&2)
batch_rc=$?
[ -f "$report/batch/results.jsonl" ] || { echo "nightly: the batch wrote no results" >&2; exit 2; }
cp "$report/batch/results.csv" "$report/results.csv"

compare_rc=0
if [ -f "$baseline/results.jsonl" ]; then
  # shellcheck disable=SC2086
  "$bin" compare "$baseline" "$report/batch" --json "$report/compare.json" \
    ${JR_NIGHTLY_COMPARE_ARGS:-} > "$report/compare.txt" 2>&1
  compare_rc=$?
  cat "$report/compare.txt"
else
  echo "nightly: no baseline at $baseline (make one: docs/batch.md)" | tee "$report/compare.txt"
fi

perf_rc=0
if [ "${JR_NIGHTLY_PERF:-1}" != 0 ]; then
  bench_bin="$(dirname "$bin")/bench_pipeline"
  if [ -x "$bench_bin" ] && [ -f results/perf/bench_pipeline.json ]; then
    "$bench_bin" --benchmark_out="$report/bench_pipeline.json" --benchmark_out_format=json \
      > "$report/bench_pipeline.txt" 2>&1
    perf_rc=$?
    if [ "$perf_rc" -eq 0 ]; then
      /usr/bin/python3 scripts/perf-gate.py results/perf/bench_pipeline.json \
        "$report/bench_pipeline.json" --tolerance "${JR_NIGHTLY_PERF_TOL:-0.3}" \
        > "$report/perf_gate.txt" 2>&1
      perf_rc=$?
      cat "$report/perf_gate.txt"
      if [ -f /usr/share/benchmark/compare.py ]; then
        /usr/bin/python3 /usr/share/benchmark/compare.py --no-color benchmarks \
          results/perf/bench_pipeline.json "$report/bench_pipeline.json" \
          > "$report/perf_compare.txt" 2>&1 || true
      fi
    else
      echo "nightly: bench_pipeline failed (see $report/bench_pipeline.txt)" >&2
    fi
  else
    echo "nightly: no $bench_bin or results/perf/bench_pipeline.json; performance not gated" |
      tee "$report/perf_gate.txt"
  fi
fi

# The HTML page (jointrecon report): the runs' table coloured against the baseline, box plots,
# and the end-to-end benchmark's table when it ran.
report_args=(--out "$report/html" --force)
[ -f "$baseline/results.jsonl" ] && report_args+=(--baseline "$baseline")
[ -f "$report/bench_pipeline.json" ] && report_args+=(--bench "$report/bench_pipeline.json")
"$bin" report "$report/batch" "${report_args[@]}" > "$report/report.log" 2>&1 ||
  echo "nightly: the HTML report failed (see $report/report.log)" >&2

status=0
[ "$batch_rc" -ne 0 ] && status=1
[ "$compare_rc" -ne 0 ] && status=1
[ "$perf_rc" -ne 0 ] && status=1
{
  echo "# Nightly $(date -u +%Y-%m-%d)"
  cat "$report/provenance.txt"
  echo
  echo "batch exit code: $batch_rc (non-zero: a run failed, see batch/job.log)"
  echo "compare exit code: $compare_rc (1: regression beyond tolerance)"
  echo "perf gate exit code: $perf_rc (1: an end-to-end benchmark slower than results/perf beyond tolerance)"
  echo "verdict: $([ $status -eq 0 ] && echo PASS || echo FAIL)"
} > "$report/summary.txt"
cat "$report/summary.txt"
exit $status
