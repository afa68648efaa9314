#!/bin/bash
# Issue 7's acceptance check with the real pipeline (tests/batch uses a fake run for speed):
# a 2-sequence x 3-value sweep with --jobs 2, killed with SIGKILL after its second row and resumed,
# must give the 6 rows of an uninterrupted batch with identical accuracy metrics.
# usage: scripts/sweep-kill-resume.sh [WORK_DIR]   (needs build/bin/jointrecon; ~3 min on 2 cores)
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD
bin=$root/build/bin/jointrecon
work=${1:-$(mktemp -d /tmp/jr-sweep.XXXXXX)}
mkdir -p "$work"
cat >"$work/m.json" <<JSON
{"name": "sweep-kill-resume",
 "sequences": [{"scene": "$root/scenes/static_only.json", "frames": 20},
               {"scene": "$root/scenes/paper_scene1_desk_discrete.json", "frames": 20}],
 "config": {"ba": {"mode": "sync"}},
 "grid": {"detection.min_outlier_ratio": [0.6, 0.7, 0.8]},
 "seeds": [0]}
JSON
cache=$root/out/cache
rm -rf "$work/full" "$work/killed"
"$bin" batch "$work/m.json" --out "$work/full" --jobs 2 --cache "$cache" --quiet
"$bin" batch "$work/m.json" --out "$work/killed" --jobs 2 --cache "$cache" --quiet &
pid=$!
while [[ $(cat "$work/killed/results.jsonl" 2>/dev/null | wc -l) -lt 2 ]]; do sleep 0.2; done
kill -9 "$pid"
wait "$pid" || true
echo "killed with $(wc -l <"$work/killed/results.jsonl") rows"
pkill -9 -f -- "--out $work/killed/work" || true  # the orphaned runs of the killed batch
"$bin" batch "$work/m.json" --out "$work/killed" --jobs 2 --cache "$cache" --resume --quiet
python3 - "$work" <<'PY'
import json, sys
def flat(d, p=""):
    o = {}
    for k, v in d.items():
        o.update(flat(v, p + k + ".") if isinstance(v, dict) else {p + k: v})
    return o
def rows(f):
    return [json.loads(l) for l in open(f)]
a, b = rows(sys.argv[1] + "/full/results.jsonl"), rows(sys.argv[1] + "/killed/results.jsonl")
ia, ib = {r["id"]: r for r in a}, {r["id"]: r for r in b}
print(f"rows: uninterrupted {len(a)}, killed+resumed {len(b)} ({len(ib)} distinct ids)")
diff, n = set(), 0
for i in ia:
    fa = {k: v for k, v in flat(ia[i]["metrics"]).items() if not k.startswith("runtime.")}
    fb = {k: v for k, v in flat(ib.get(i, {}).get("metrics", {})).items() if not k.startswith("runtime.")}
    n += len(fa)
    diff |= {k for k in set(fa) | set(fb) if fa.get(k) != fb.get(k)}
print(f"accuracy metric values compared: {n}; differing: {sorted(diff) or 'none'}")
ok = len(a) == len(b) == len(ib) == 6 and set(ia) == set(ib) and not diff
print("PASS" if ok else "FAIL")
sys.exit(0 if ok else 1)
PY
