#!/bin/bash
# Measures what `jointrecon batch` adds to the runs it starts (issue 7: at most 5% of a 60-frame
# run): the wall time of a one-run batch minus the wall time of its run + eval children (from the
# row's wall_time_s). "cold" removes the checksum cache first, "warm" keeps it.
#
# usage: scripts/batch-overhead.sh [REPEATS] [SCENE]   (defaults: 5, scenes/static_only.json)
# Needs build/bin/jointrecon. The scene is rendered into out/cache once if it is not there yet.
set -euo pipefail
cd "$(dirname "$0")/.."
repeats=${1:-5}
scene=$(realpath "${2:-scenes/static_only.json}")
bin=$PWD/build/bin/jointrecon
cache=$PWD/out/cache
work=$(mktemp -d /tmp/jr-overhead.XXXXXX)
trap 'rm -rf "$work"' EXIT
[[ -x $bin ]] || { echo "batch-overhead: $bin missing; build first (scripts/build.sh)" >&2; exit 1; }
cat >"$work/m.json" <<EOF
{"name":"overhead","sequences":[{"scene":"$scene","frames":60}],"config":{"ba":{"mode":"sync"}},"seeds":[0]}
EOF
# Render (or find) the sequence first so that rendering is not counted.
"$bin" batch "$work/m.json" --out "$work/prime" --cache "$cache" --quiet >/dev/null

for mode in cold warm; do
  for ((i = 0; i < repeats; i++)); do
    [[ $mode == cold ]] && rm -rf "$cache/checksums"
    out=$work/$mode-$i
    t0=$(date +%s.%N)
    "$bin" batch "$work/m.json" --out "$out" --cache "$cache" --quiet >/dev/null
    t1=$(date +%s.%N)
    child=$(python3 -c 'import json,sys; print(json.loads(open(sys.argv[1]).readline())["wall_time_s"])' "$out/results.jsonl")
    python3 -c 'import sys; e=float(sys.argv[2])-float(sys.argv[1]); c=float(sys.argv[3]); print(f"{sys.argv[4]} elapsed {e:.2f} s  run+eval {c:.2f} s  overhead {e-c:.2f} s = {100*(e-c)/c:.1f} %")' "$t0" "$t1" "$child" "$mode"
  done
done | tee "$work/lines"
python3 - "$work/lines" <<'PY'
import statistics, sys
rows = {}
for line in open(sys.argv[1]):
    f = line.split()
    rows.setdefault(f[0], []).append(float(f[-2]))
for mode, v in rows.items():
    print(f"median {mode}: overhead {statistics.median(v):.1f} % of a 60-frame run ({len(v)} batches)")
PY
