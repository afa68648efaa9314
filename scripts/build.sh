#!/usr/bin/env bash
# Configures and builds jointrecon into build/ (Release, -Werror). Usage: scripts/build.sh [cmake args...]
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup-deps.sh
launcher=()
if command -v ccache >/dev/null; then launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache); fi
if [[ ! -f build/CMakeCache.txt ]]; then
  cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DJR_WERROR=ON "${launcher[@]}" "$@"
fi
cmake --build build -j"${JR_JOBS:-2}"
