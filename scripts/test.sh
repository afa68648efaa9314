#!/usr/bin/env bash
# The whole test suite, from a fresh Debian 12 machine: installs missing dependencies, configures
# and builds (Release, -Werror) into build/, runs every GoogleTest through CTest, then the two
# system tests that need services or a browser: a one-node Slurm cluster running a sharded sweep
# (scripts/test-slurm.sh) and the HTML report in headless Chromium (scripts/test-report-browser.sh),
# then the reliability stages of docs/reliability.md: the mapping and BA-async pipeline tests
# under ThreadSanitizer (scripts/test-tsan.sh), the libFuzzer targets for a fixed number of
# executions from a fixed seed (scripts/test-fuzz.sh), and last the same CTest suite built with
# AddressSanitizer + UBSan (scripts/test-asan.sh).
# Each stage runs under its own timeout. Usage: scripts/test.sh [ctest args...]
set -euo pipefail
cd "$(dirname "$0")/.."
stage() {
  local name=$1 limit=$2
  shift 2
  echo "== stage: $name (timeout ${limit}s)" >&2
  local t0=$SECONDS
  timeout --kill-after=30 "$limit" "$@"
  echo "== stage: $name done in $((SECONDS - t0)) s" >&2
}
stage build 2400 bash scripts/build.sh
stage unit-tests 2700 bash -c "cd build && ctest --output-on-failure --timeout 900 -j${JR_TEST_JOBS:-2} $*"
stage slurm 900 env JR_BIN="$PWD/build/bin/jointrecon" bash scripts/test-slurm.sh
stage report-browser 600 bash scripts/test-report-browser.sh build
stage tsan 2400 bash scripts/test-tsan.sh
stage fuzz 1200 bash scripts/test-fuzz.sh
stage asan-ubsan 3000 bash scripts/test-asan.sh
echo "stages: 7 passed, 0 failed"
