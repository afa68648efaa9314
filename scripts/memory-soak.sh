#!/bin/bash
# Peak memory on a 300-frame sequence (issue 9: <= 1 GiB). No shipped scene is that long, so this
# stretches paper_scene2_robot_toy to 300 frames (the camera sweeps out and back twice, the toy is
# pushed four times with still spells between), renders it, runs the pipeline with the default
# config (BA async) and reports the run's peak resident set (runtime.json, getrusage) and GNU
# time's maximum RSS, then scores it.
# usage: scripts/memory-soak.sh [WORK_DIR] [FRAMES]   (default: a temp folder, 300 frames)
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD
bin=$root/build/bin/jointrecon
work=${1:-$(mktemp -d /tmp/jr-soak.XXXXXX)}
frames=${2:-300}
mkdir -p "$work/scene"
cp -r scenes/assets "$work/scene/"
python3 - "$root/scenes/paper_scene2_robot_toy.json" "$work/scene/soak.json" "$frames" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
n = int(sys.argv[3])
d["name"] = f"soak_robot_toy_{n}"
d["frames"] = n
f = lambda x: int(round(x * (n - 1)))  # key frames as fractions of the length
d["camera"] = {"keys": [
    {"frame": 0, "eye": [-0.5, -1.35, 1.15], "target": [0, 0.1, 0.8]},
    {"frame": f(0.25), "eye": [-0.15, -1.45, 1.12], "target": [0, 0.1, 0.8], "interp": "smooth"},
    {"frame": f(0.5), "eye": [0.25, -1.4, 1.15], "target": [0.05, 0.1, 0.8], "interp": "smooth"},
    {"frame": f(0.75), "eye": [-0.1, -1.5, 1.2], "target": [0, 0.1, 0.8], "interp": "smooth"},
    {"frame": n - 1, "eye": [-0.45, -1.35, 1.15], "target": [0, 0.1, 0.8], "interp": "smooth"}]}
d["objects"][0]["keys"] = [
    {"frame": 0, "position": [0.05, 0.0, 0.88], "rpy_deg": [0, 0, -30]},
    {"frame": f(0.07), "hold": True},
    {"frame": f(0.17), "position": [0.22, -0.08, 0.88], "rpy_deg": [0, 0, 20], "interp": "smooth"},
    {"frame": f(0.30), "hold": True},
    {"frame": f(0.43), "position": [0.05, -0.15, 0.88], "rpy_deg": [0, 0, 75], "interp": "smooth"},
    {"frame": f(0.57), "hold": True},
    {"frame": f(0.70), "position": [-0.1, -0.05, 0.88], "rpy_deg": [0, 0, 10], "interp": "smooth"},
    {"frame": f(0.83), "hold": True},
    {"frame": n - 1, "position": [0.05, 0.0, 0.88], "rpy_deg": [0, 0, -30], "interp": "smooth"}]
json.dump(d, open(sys.argv[2], "w"), indent=1)
PY
if [[ ! -f $work/seq/sequence.json ]]; then
  "$bin" render "$work/scene/soak.json" --out "$work/seq" --quiet
fi
rm -rf "$work/run"
/usr/bin/time -v "$bin" run "$work/seq" --out "$work/run" --quiet 2>"$work/time.txt"
"$bin" eval "$work/run" --gt "$work/seq" --quiet --no-iou >/dev/null
python3 - "$work" <<'PY'
import json, re, sys
w = sys.argv[1]
rt = json.load(open(w + "/run/runtime.json"))
m = json.load(open(w + "/run/metrics.json"))
t = open(w + "/time.txt").read()
maxrss = int(re.search(r"Maximum resident set size \(kbytes\): (\d+)", t).group(1)) / 1024
wall = re.search(r"Elapsed \(wall clock\) time \(h:mm:ss or m:ss\): (\S+)", t).group(1)
frames = m["runtime"]["frames"]
print(f"frames {frames}, wall {wall}, fps {m['runtime']['fps']:.2f}")
print(f"peak RSS: runtime.json {rt['peak_rss_mb']:.0f} MB, GNU time {maxrss:.0f} MB (limit 1024 MB)")
print(f"camera ATE {100 * m['camera']['ate_rmse_m']:.2f} cm, coverage {m['camera']['coverage']:.2f}, "
      f"maps {len(m.get('maps', []))}")
sys.exit(0 if maxrss <= 1024 else 1)
PY
