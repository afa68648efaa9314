#!/bin/bash
# Issue 6's accuracy lines on every shipped scene at full length: renders each scene (noise on,
# the scene's seed), runs the pipeline with BA sync (paper_scene3_office_two_instances with
# init.object_mask made from its frame-0 ground-truth mask of box instance 1, the paper's set-up),
# scores each run with `jointrecon eval`, and prints the acceptance table
# (scripts/pipeline_acceptance.py), also written to OUT/acceptance.md and OUT/acceptance.json.
# usage: scripts/pipeline-acceptance.sh [OUT_DIR] [--set k=v]...   (default OUT_DIR: out/acceptance)
# Extra --set assignments go to every run (e.g. to measure an ablation).
set -euo pipefail
cd "$(dirname "$0")/.."
bin=build/bin/jointrecon
[[ -x $bin ]] || { echo "pipeline-acceptance: $bin missing: run scripts/build.sh first" >&2; exit 1; }
out=${1:-out/acceptance}
shift || true
extra=("$@")
scenes=(paper_scene1_desk_discrete paper_scene2_robot_toy paper_scene3_office_two_instances
        two_objects_simultaneous static_only object_dominant_view)
mkdir -p "$out"
for s in "${scenes[@]}"; do
  seq=$out/seq/$s
  if [[ ! -f $seq/.rendered ]]; then
    echo "pipeline-acceptance: rendering $s" >&2
    "$bin" render "scenes/$s.json" --out "$seq" --force >"$out/$s.render.log" 2>&1
    touch "$seq/.rendered"
  fi
  args=(--set ba.mode=sync)
  if [[ $s == paper_scene3_office_two_instances ]]; then
    python3 scripts/pipeline_acceptance.py mask "$seq" 1 "$out/$s.init_mask.png"
    args+=(--init-object-mask "$out/$s.init_mask.png")
  fi
  for e in "${extra[@]}"; do args+=("$e"); done
  echo "pipeline-acceptance: run + eval $s" >&2
  "$bin" run "$seq" --out "$out/run/$s" --force --quiet "${args[@]}" 2>"$out/$s.run.log"
  "$bin" eval "$out/run/$s" --gt "$seq" >"$out/$s.eval.log" 2>&1
done
python3 scripts/pipeline_acceptance.py table "$out" "${scenes[@]}"
