#!/usr/bin/env bash
# The whole test suite, from a fresh Debian 12 machine: installs missing dependencies, configures
# and builds (Release, -Werror) into build/, then runs every GoogleTest through CTest.
# Usage: scripts/test.sh [ctest args...]
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
cd build
ctest --output-on-failure --timeout 900 -j"${JR_TEST_JOBS:-2}" "$@"
