#!/usr/bin/env bash
# Builds jointrecon with AddressSanitizer + UndefinedBehaviorSanitizer into build-asan/ (no
# benchmarks) and runs the CTest suite under it; any sanitizer report fails the run
# (docs/reliability.md). Warnings are not errors here: the main build enforces -Werror, and GCC's
# instrumentation adds false-positive -Wmaybe-uninitialized/-Wstringop warnings. Usage: scripts/test-asan.sh [ctest args...]
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup-deps.sh
launcher=()
if command -v ccache >/dev/null; then launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache); fi
if [[ ! -f build-asan/CMakeCache.txt ]]; then
  # -g1 (line tables: ASan reports keep file:line) instead of -g: a cold build of this tree took
  # 1247 s with -g; one heavy file compiles in 39 s instead of 55 s (2026-12-13).
  cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DJR_SANITIZE=address \
    -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O2 -g1 -DNDEBUG" -DJR_BUILD_BENCH=OFF "${launcher[@]}"
fi
cmake --build build-asan -j"${JR_JOBS:-2}"
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:strict_string_checks=1:detect_stack_use_after_return=1"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1"
export LSAN_OPTIONS="suppressions=$PWD/.ci/lsan.supp:print_suppressions=0"
cd build-asan
# Left out under ASan (CI time; each runs in the normal build's CTest stage): the rendered
# shipped-scene sweeps (registration pairs and 90-degree turns, mover textures, GT reprojection,
# front-end quality, render determinism) spend their time in Mesa's llvmpipe, not in our code;
# the fuzz-input replays run under ASan in the fuzz stage (scripts/test-fuzz.sh); the fault and
# determinism suites (BatchFaults, Reliability: kill/resume, disk full, 1 vs 2 threads) spend their
# time re-running whole batches and pipelines, whose code the other ASan tests already cover;
# EndToEndTwoObjects (a 66-frame render and two runs, about 5 min under ASan) covers the
# mixed-segment rule, which Classification.Mixed* runs under ASan; four of the
# EndToEndScene1Turns tests (a 50-frame render and two or three runs each) run the
# plane-hypothesis and whole-segment code that EndToEndScene1Turns.PlaneHypothesesFind* and
# .PlanePairs* (the plane pairs) run under ASan. JR_ASAN_ALL=1 runs everything.
exclude="RenderedPairs|RenderedObject|MoverTexture|ShippedSceneGt|FrontendQuality.Shipped|RenderDeterminism|FuzzRegression|BatchFaults|Reliability\\.|EndToEndTwoObjects|EndToEndScene1Turns\\.(PlaneHypothesesAlso|EveryView|AFace|Descriptor)"
if [[ "${JR_ASAN_ALL:-0}" == 1 ]]; then exclude="^$"; fi
ctest --output-on-failure --timeout 1200 -j"${JR_TEST_JOBS:-2}" -E "$exclude" "$@"
