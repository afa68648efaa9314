#!/usr/bin/env bash
# Peers side by side (issue 9 item 3, docs/peers.md): on every shipped scene (full length), this
# method with its default config (BA sync), its ablations and the four peers of jointrecon-peers,
# each scored by `jointrecon eval`; writes a markdown + JSON table.
# Usage: scripts/peers-table.sh [OUT_DIR]       (default: out/peers/<UTC date>)
# Environment:
#   JR_BIN_DIR     folder with jointrecon and jointrecon-peers (default build/bin)
#   JR_PEERS_JOBS  parallel runs (default 1; at most 2 on the 2-core machine)
#   JR_PEERS_SCENES  space-separated scene stems (default: every scenes/*.json)
#   JR_PEERS_FRAMES  render only the first N frames (default: each scene's full length)
#   JR_PEERS_METHODS space-separated subset of the method names below (default: all)
#   JR_PEERS_TIMEOUT per run + eval, seconds (default 3600)
#   JR_PEERS_TABLE_ONLY=1  only (re)write the table from the runs already in OUT_DIR
# The peers run with OMP_WAIT_POLICY=PASSIVE unless set (Open3D's OpenMP threads otherwise spin and
# double its CPU time on a loaded 2-core machine without making it faster).
# Renders go to OUT_DIR/../seqs/<scene>-<frames> (reused while the scene file is unchanged; delete
# the folder when the renderer changed; eval's checksum check keeps runs and sequences paired).
# Runs of earlier invocations into the same OUT_DIR (e.g. another JR_PEERS_METHODS subset) stay in
# the table. Results: OUT_DIR/table.md, OUT_DIR/table.json, OUT_DIR/provenance.txt,
# OUT_DIR/runs/<scene>/<method>/ (run folders with metrics.json), OUT_DIR/logs/.
# Exit 0 when every run was scored, 1 when any failed (the table marks it), 2 on setup errors.
set -uo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
out="${1:-out/peers/$(date -u +%Y-%m-%d)}"
bindir="${JR_BIN_DIR:-build/bin}"
jobs="${JR_PEERS_JOBS:-1}"
timeout_s="${JR_PEERS_TIMEOUT:-3600}"
jr="$root/$bindir/jointrecon"
[[ "$bindir" = /* ]] && jr="$bindir/jointrecon"
peers="${jr%/jointrecon}/jointrecon-peers"
[ -x "$jr" ] || { echo "peers-table: no $jr (build it: cmake --build BUILD --target jointrecon)" >&2; exit 2; }
[ -x "$peers" ] || { echo "peers-table: no $peers (build it: cmake --build BUILD --target jointrecon-peers)" >&2; exit 2; }

scenes="${JR_PEERS_SCENES:-$(for f in scenes/*.json; do basename "$f" .json; done | tr '\n' ' ')}"
# The paper's thresholds (docs/pipeline.md "Deviations"): inlier ratio 0.4 and at least 10
# matches for every registration, static and object maps alike.
paper=""
for r in registration.frame.ransac registration.object_frame.ransac \
         registration.segment.final_ransac registration.segment.segment_ransac; do
  paper+=" --set $r.min_inlier_ratio=0.4 --set $r.min_matches=10 --set $r.min_inliers=10"
done
paper+=" --set min_object_inliers=10"
declare -A cmd=(
  [jointrecon]="run --set ba.mode=sync"
  [no-objects]="run --set ba.mode=sync --set detection.enabled=false"
  [frame-only]="run --set ba.mode=sync --set registration.segment_based=false"
  [no-pruning]="run --set ba.mode=sync --set detection.move_static_landmarks=false --set detection.reclaim_on_relocalisation=false"
  [paper-thresholds]="run --set ba.mode=sync$paper"
  [open3d-hybrid]="peer open3d-hybrid"
  [opencv-rgbd]="peer opencv-rgbd"
  [opencv-icp]="peer opencv-icp"
  [opencv-rgbdicp]="peer opencv-rgbdicp"
)
all_methods="jointrecon no-objects frame-only no-pruning paper-thresholds open3d-hybrid opencv-rgbd opencv-icp opencv-rgbdicp"
methods="${JR_PEERS_METHODS:-$all_methods}"
for m in $methods; do
  [ -n "${cmd[$m]:-}" ] || { echo "peers-table: unknown method $m (known: $all_methods)" >&2; exit 2; }
done

mkdir -p "$out/runs" "$out/logs" || exit 2
seqroot="$(dirname "$out")/seqs"
mkdir -p "$seqroot" || exit 2
t_start=$(date +%s.%N)
{
  echo "--- invocation: methods $methods; scenes $scenes"
  echo "commit:  $(git rev-parse HEAD 2>/dev/null || echo unknown)$(git diff --quiet HEAD -- src eval bench scripts 2>/dev/null || echo ' (dirty tree)')"
  echo "date:    $(date -u +%Y-%m-%dT%H:%M:%SZ)"
  echo "binaries: $jr, $peers"
  echo "jobs:    $jobs"
  echo "load at start: $(cut -d' ' -f1-3 /proc/loadavg)"
  echo "uname -a: $(uname -a)"
  echo "lscpu | head:"
  lscpu | head | sed 's/^/  /'
} >> "$out/provenance.txt"

# 1. Render every scene (full length unless JR_PEERS_FRAMES), reused while unchanged.
declare -A seq
for s in $scenes; do
  f="scenes/$s.json"
  [ -f "$f" ] || { echo "peers-table: no scene $f" >&2; exit 2; }
  key="$(sha256sum < "$f" | cut -c1-16)-${JR_PEERS_FRAMES:-full}"
  dir="$seqroot/$s-${JR_PEERS_FRAMES:-full}"
  if [ "${JR_PEERS_TABLE_ONLY:-0}" != 1 ] && { [ ! -f "$dir/.peers-rendered" ] ||
      [ "$(cat "$dir/.peers-rendered")" != "$key" ]; }; then
    echo "[info] peers-table: rendering $s" >&2
    frames_arg=()
    [ -n "${JR_PEERS_FRAMES:-}" ] && frames_arg=(--frames "$JR_PEERS_FRAMES")
    "$jr" render "$f" --out "$dir" --force --quiet "${frames_arg[@]}" > "$out/logs/$s.render.log" 2>&1 \
      || { echo "peers-table: rendering $s failed (see $out/logs/$s.render.log)" >&2; exit 2; }
    echo "$key" > "$dir/.peers-rendered"
  fi
  seq[$s]="$dir"
done

# 2. One job per (scene, method): run (or peer) + eval, each timed; shortest scenes first.
jobfile="$out/jobs.txt"
: > "$jobfile"
for s in $(for s in $scenes; do echo "$(cat "${seq[$s]}/rgb.txt" 2>/dev/null | wc -l) $s"; done | sort -n | cut -d' ' -f2); do
  for m in $methods; do echo "$s $m ${seq[$s]} ${cmd[$m]}" >> "$jobfile"; done
done
export jr peers out timeout_s
one_job() {
  local s=$1 m=$2 sq=$3 kind=$4; shift 4
  local run="$out/runs/$s/$m" log="$out/logs/$s.$m"
  mkdir -p "$out/runs/$s"
  rm -rf "$run"
  local t0 t1 rc
  t0=$(date +%s.%N)
  if [ "$kind" = run ]; then
    timeout "$timeout_s" "$jr" run "$sq" --out "$run" --force --quiet "$@" > "$log.run.log" 2>&1
  else
    OMP_WAIT_POLICY="${OMP_WAIT_POLICY:-PASSIVE}" timeout "$timeout_s" "$peers" "$sq" --out "$run" --method "$1" --force --quiet > "$log.run.log" 2>&1
  fi
  rc=$?
  t1=$(date +%s.%N)
  if [ $rc -eq 0 ]; then
    "$jr" eval "$run" --gt "$sq" --quiet > "$log.eval.log" 2>&1
    rc=$?
    [ $rc -ne 0 ] && rc=$((100 + rc))
  fi
  echo "{\"wall_time_s\": $(awk "BEGIN{printf \"%.3f\", $t1 - $t0}"), \"rc\": $rc}" > "$out/runs/$s/$m.status.json"
  echo "[info] peers-table: $s $m rc=$rc $(awk "BEGIN{printf \"%.3f\", $t1 - $t0}") s" >&2
}
export -f one_job
if [ "${JR_PEERS_TABLE_ONLY:-0}" != 1 ]; then
  xargs -P "$jobs" -L 1 bash -c 'one_job "$@"' _ < "$jobfile"
  t_end=$(date +%s.%N)
  total=$(awk "BEGIN{printf \"%.1f\", $t_end - $t_start}")
  echo "load at end: $(cut -d' ' -f1-3 /proc/loadavg)" >> "$out/provenance.txt"
  echo "total wall time: $total s (methods: $methods)" >> "$out/provenance.txt"
else
  total=0
  echo "--- table rewritten from the runs present (JR_PEERS_TABLE_ONLY), $(date -u +%Y-%m-%dT%H:%M:%SZ)" >> "$out/provenance.txt"
fi

# 3. The table.
/usr/bin/python3 - "$out" "$total" "$all_methods" "$scenes" <<'PY'
import json, os, sys
out, total, methods, scenes = sys.argv[1], float(sys.argv[2]), sys.argv[3].split(), sys.argv[4].split()
# Every known method that has a result in OUT_DIR (this invocation's or an earlier one's).
methods = [m for m in methods if any(os.path.exists(os.path.join(out, "runs", s, m + ".status.json")) for s in scenes)]
rows, failed, notrun = [], 0, 0
for s in scenes:
    frames = None
    for m in methods:
        d = os.path.join(out, "runs", s, m)
        st = json.load(open(d + ".status.json")) if os.path.exists(d + ".status.json") else {"rc": None, "wall_time_s": None}
        row = {"scene": s, "method": m, "rc": st["rc"], "wall_time_s": st["wall_time_s"]}
        mf = os.path.join(d, "metrics.json")
        if st["rc"] == 0 and os.path.exists(mf):
            j = json.load(open(mf))
            c, r = j.get("camera") or {}, j.get("runtime") or {}
            n = sum(1 for l in open(os.path.join(d, "frames.csv")) if l.strip()) - 1
            row.update({
                "frames": n,
                "fps": r.get("fps"),
                "fps_wall": n / st["wall_time_s"] if st["wall_time_s"] else None,
                "ate_rmse_m": c.get("ate_rmse_m"),
                "rpe_trans_rmse_m": c.get("rpe_trans_rmse_m"),
                "rpe_rot_rmse_deg": c.get("rpe_rot_rmse_deg"),
                "rpe_delta_trans_rmse_m": c.get("rpe_delta_trans_rmse_m"),
                "coverage": c.get("coverage"),
                "lost_frames": c.get("lost_frames"),
                "peak_rss_mb": r.get("peak_rss_mb"),
            })
        elif st["rc"] is None:
            notrun += 1
        else:
            failed += 1
        rows.append(row)
prov = open(os.path.join(out, "provenance.txt")).read()
json.dump({"provenance": prov, "total_wall_time_s": total, "rows": rows},
          open(os.path.join(out, "table.json"), "w"), indent=1)

def cell(r):
    return "not run" if r["rc"] is None else f"failed ({r['rc']})"
def f(v, scale=1.0, nd=2):
    return "—" if v is None else f"{v * scale:.{nd}f}"
L = ["# Peers side by side: this method, its ablations and four RGB-D odometries", "",
     "Made by `scripts/peers-table.sh` (docs/peers.md). Every run scored by `jointrecon eval`",
     "(camera ATE after SE(3) alignment, RPE over consecutive frames, coverage = localised frames /",
     "frames). fps = frames / sum of per-frame processing time (timings.csv, image loading excluded);",
     "wall fps = frames / wall time of the whole process (start-up, loading, BA at the end included).", "",
     "```", prov.rstrip(), "```", ""]
L += ["## Camera ATE RMSE (cm)", "", "| scene | " + " | ".join(methods) + " |",
      "|---|" + "---:|" * len(methods)]
by = {(r["scene"], r["method"]): r for r in rows}
for s in scenes:
    L.append(f"| {s} | " + " | ".join(f(by[(s, m)].get("ate_rmse_m"), 100) if by[(s, m)]["rc"] == 0
                                      else cell(by[(s, m)]) for m in methods) + " |")
L += ["", "## fps (processing)", "", "| scene | " + " | ".join(methods) + " |",
      "|---|" + "---:|" * len(methods)]
for s in scenes:
    L.append(f"| {s} | " + " | ".join(f(by[(s, m)].get("fps"), 1, 1) for m in methods) + " |")
L += ["", "## All numbers", "",
      "| scene | method | frames | fps | wall fps | ATE RMSE cm | RPE cm/frame | RPE deg/frame | RPE 1 s cm | coverage | lost | peak RSS MB |",
      "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
for r in rows:
    if r["rc"] != 0:
        L.append(f"| {r['scene']} | {r['method']} | {cell(r)} (see logs/) ||||||||||")
        continue
    L.append(f"| {r['scene']} | {r['method']} | {r['frames']} | {f(r['fps'],1,1)} | {f(r['fps_wall'],1,1)} | "
             f"{f(r['ate_rmse_m'],100)} | {f(r['rpe_trans_rmse_m'],100,3)} | {f(r['rpe_rot_rmse_deg'],1,3)} | "
             f"{f(r['rpe_delta_trans_rmse_m'],100)} | {f(r['coverage'],1,3)} | {r['lost_frames']} | {f(r['peak_rss_mb'],1,0)} |")
L += ["", f"Total wall time of the last invocation: {total:.0f} s; failed runs: {failed}; not run: {notrun}.", ""]
open(os.path.join(out, "table.md"), "w").write("\n".join(L))
print("\n".join(L))
sys.exit(1 if failed or notrun else 0)
PY
