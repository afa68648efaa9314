#!/bin/bash
# Issue 6's accuracy lines on every shipped scene at full length: renders each scene (noise on,
# the scene's seed), runs the pipeline with BA sync (paper_scene3_office_two_instances with
# init.object_mask made from its frame-0 ground-truth mask of box instance 1, the paper's set-up),
# scores each run with `jointrecon eval`, and prints the acceptance table
# (scripts/pipeline_acceptance.py), also written to OUT/acceptance.md and OUT/acceptance.json.
# usage: scripts/pipeline-acceptance.sh [OUT_DIR] [--render-seed S] [RUN_ARG]...
#   (default OUT_DIR: out/acceptance)
# --render-seed S renders every scene with noise and texture seed S instead of the scene's own
# (`jointrecon render --seed`): another realisation of the same scenes, to see whether a result
# holds beyond the renders it was measured on. The renders are kept in OUT_DIR/seq; a folder
# rendered with another seed is rendered again.
# Other arguments go to every `jointrecon run` (e.g. --fast, --seed S, --set k=v for an ablation).
# JR_BIN=PATH runs another build's jointrecon (default build/bin/jointrecon), e.g. to compare two
# builds side by side without relinking the one a test is using.
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${JR_BIN:-build/bin/jointrecon}  # JR_BIN: another build's binary (as scripts/nightly.sh)
[[ -x $bin ]] || { echo "pipeline-acceptance: $bin missing: run scripts/build.sh first" >&2; exit 1; }
out=${1:-out/acceptance}
shift || true
render_seed=""
extra=()
while [[ $# -gt 0 ]]; do
  if [[ $1 == --render-seed ]]; then
    [[ $# -ge 2 && $2 =~ ^[0-9]+$ ]] || { echo "pipeline-acceptance: --render-seed needs a non-negative integer" >&2; exit 1; }
    render_seed=$2
    shift 2
  else
    extra+=("$1")
    shift
  fi
done
scenes=(paper_scene1_desk_discrete paper_scene2_robot_toy paper_scene3_office_two_instances
        two_objects_simultaneous static_only object_dominant_view)
mkdir -p "$out"
for s in "${scenes[@]}"; do
  seq=$out/seq/$s
  # .rendered holds the seed the folder was rendered with ("scene" for the scene's own; empty in
  # folders rendered before the option existed, which used the scene's own).
  want=${render_seed:-scene}
  have=""
  [[ -f $seq/.rendered ]] && have=$(cat "$seq/.rendered")
  [[ -f $seq/.rendered && -z $have ]] && have=scene
  if [[ $have != "$want" ]]; then
    echo "pipeline-acceptance: rendering $s (seed $want)" >&2
    seed_args=()
    [[ -n $render_seed ]] && seed_args=(--seed "$render_seed")
    "$bin" render "scenes/$s.json" --out "$seq" --force "${seed_args[@]}" >"$out/$s.render.log" 2>&1
    echo "$want" >"$seq/.rendered"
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
