#!/usr/bin/env bash
# Fuzz stage (docs/reliability.md): builds the libFuzzer targets of tests/fuzz with clang-14,
# ASan + UBSan and coverage instrumentation into build-fuzz/ (only the modules the parsers live
# in), then runs each target for a FIXED number of executions from a FIXED seed on a fresh copy
# of its seed corpus (tests/fuzz/corpus/<target>), so a green run is reproducible. Any crash,
# sanitizer report, leak, timeout (>10 s per input) or out-of-memory (>2 GB) fails the stage and
# leaves the input in build-fuzz/findings/<target>/: fix the parser and keep the input in
# tests/fuzz/regressions/<target>/ (replayed by tests/io/fuzz_regression_test.cpp).
# Usage: scripts/test-fuzz.sh [target...]     JR_FUZZ_SCALE=n multiplies the executions;
#        JR_FUZZ_SECONDS=s runs each target for s seconds instead (scripts/fuzz-nightly.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup-deps.sh
cc=${JR_FUZZ_CC:-clang-14} cxx=${JR_FUZZ_CXX:-clang++-14}
launcher=()
if command -v ccache >/dev/null; then launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache); fi
if [[ ! -f build-fuzz/CMakeCache.txt ]]; then
  cmake -S . -B build-fuzz -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_C_COMPILER="$cc" \
    -DCMAKE_CXX_COMPILER="$cxx" -DJR_SANITIZE=address -DCMAKE_CXX_FLAGS=-fsanitize=fuzzer-no-link \
    -DJR_BUILD_FUZZ=ON -DJR_BUILD_TESTS=OFF -DJR_BUILD_BENCH=OFF "${launcher[@]}"
fi
t0=$SECONDS
cmake --build build-fuzz -j"${JR_JOBS:-2}" --target fuzzers
echo "fuzz: build $((SECONDS - t0)) s" >&2

# Executions per target in CI: about a minute each measured on a loaded 2-core machine
# (docs/reliability.md has the rates).
declare -A runs=([scene]=15000 [config]=10000 [tum]=50000 [sequence]=3000 [manifest]=10000)
targets=("$@")
[[ ${#targets[@]} -gt 0 ]] || targets=(scene config tum sequence manifest)
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:allocator_may_return_null=1"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1"
export LSAN_OPTIONS="suppressions=$PWD/.ci/lsan.supp:print_suppressions=0"
scale=${JR_FUZZ_SCALE:-1}
work=build-fuzz/work
summary=()
for t in "${targets[@]}"; do
  [[ -n ${runs[$t]:-} ]] || { echo "unknown fuzz target $t" >&2; exit 2; }
  rm -rf "$work/$t" && mkdir -p "$work/$t" "build-fuzz/findings/$t"
  cp tests/fuzz/corpus/"$t"/* "$work/$t"/ 2>/dev/null || true
  rm -f "$work/$t/README.md"
  # Regression inputs are seeds too: a fixed crash must stay fixed under fuzzing.
  cp tests/fuzz/regressions/"$t"/* "$work/$t"/ 2>/dev/null || true
  limit=(-runs=$((runs[$t] * scale)))
  if [[ -n ${JR_FUZZ_SECONDS:-} ]]; then limit=(-max_total_time="$JR_FUZZ_SECONDS"); fi
  ts=$SECONDS
  log="build-fuzz/findings/$t/fuzz.log"
  if ! (cd build-fuzz/work && TMPDIR="$PWD/$t.tmp" && mkdir -p "$TMPDIR" && export TMPDIR &&
        ../bin/fuzz_"$t" -seed="${JR_FUZZ_SEED:-1}" "${limit[@]}" -max_len=8192 -timeout=10 \
          -rss_limit_mb=2048 -print_final_stats=1 -artifact_prefix="../findings/$t/" "$t") \
       >"$log" 2>&1; then
    tail -n 60 "$log" >&2
    echo "fuzz: $t FAILED, input(s) in build-fuzz/findings/$t/" >&2
    exit 1
  fi
  n=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo "?")
  summary+=("$t: $n executions in $((SECONDS - ts)) s, no finding")
  echo "fuzz: ${summary[-1]}" >&2
done
printf 'fuzz summary (seed %s):\n' "${JR_FUZZ_SEED:-1}" >&2
printf '  %s\n' "${summary[@]}" >&2
