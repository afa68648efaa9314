#!/usr/bin/env bash
# The main job on the embedded default scene, from a fresh Debian 12 machine: installs missing
# dependencies, builds, renders scenes/paper_scene1_desk_discrete.json, runs the pipeline on it,
# scores the run against the ground truth and prints where everything went.
# Usage: scripts/run-default.sh [OUT_DIR]   (default: out/default)
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
out="${1:-out/default}"
bin=build/bin/jointrecon
scene=scenes/paper_scene1_desk_discrete.json
mkdir -p "$out"
"$bin" render "$scene" --out "$out/seq" --force
if "$bin" --help | grep -q '^  run '; then
  "$bin" run "$out/seq" --out "$out/run" --force
  "$bin" eval "$out/run" --gt "$out/seq"
  if "$bin" --help | grep -q '^  report '; then
    "$bin" report "$out/run" --gt "$out/seq" --out "$out/report" --force
    echo "report: $out/report/index.html"
  fi
  echo "run folder: $out/run (metrics: $out/run/metrics.json)"
else
  echo "this build has no 'run' command yet: the rendered sequence is in $out/seq"
fi
