#!/usr/bin/env bash
# Slurm end to end (docs/batch.md): installs Debian's slurm-wlm + munge if missing, starts a
# one-node cluster on this machine (munged, slurmctld, slurmd on non-default ports, all state in a
# temporary folder), emits the sbatch array of a 4-run sweep with `jointrecon batch --emit-slurm`,
# submits it with its merge job, waits (bounded), checks that every array task and the merge
# ended COMPLETED, and that the merged results equal a local `--jobs 2` run of the same manifest
# (timing fields aside). The daemons it started are always stopped, also on failure.
# Needs root (the daemons run as root, as on a throw-away CI machine).
# Usage: scripts/test-slurm.sh   Environment: JR_BIN (default build/bin/jointrecon),
# JR_SLURM_PIPELINE=real|fake (default: real when `jointrecon run` exists; fake uses
# JR_TEST_BATCH, default build/bin/test_batch, as the pipeline), JR_SLURM_TIMEOUT (s, default 600).
set -euo pipefail
cd "$(dirname "$0")/.."
repo=$(pwd)
bin=$(realpath "${JR_BIN:-build/bin/jointrecon}")
timeout_s="${JR_SLURM_TIMEOUT:-600}"
[ -x "$bin" ] || { echo "test-slurm: no $bin (build first)" >&2; exit 2; }
[ "$(id -u)" = 0 ] || { echo "test-slurm: must run as root" >&2; exit 2; }

if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
  echo "test-slurm: installing slurm-wlm and munge"
  export DEBIAN_FRONTEND=noninteractive
  timeout 900 apt-get update -qq
  timeout 900 apt-get install -y -qq slurm-wlm munge >/dev/null
fi

work=$(mktemp -d /tmp/jr-slurm.XXXXXX)
started_munge=0
cleanup() {
  local rc=$?
  set +e
  for pidf in "$work/slurmd.pid" "$work/slurmctld.pid"; do
    [ -f "$pidf" ] || continue
    pid=$(cat "$pidf")
    kill "$pid" 2>/dev/null
    for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    kill -9 "$pid" 2>/dev/null
  done
  if [ "$started_munge" = 1 ] && [ -f "$work/munged.pid" ]; then
    pid=$(cat "$work/munged.pid")
    kill "$pid" 2>/dev/null
    for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    kill -9 "$pid" 2>/dev/null
  fi
  if [ $rc -ne 0 ]; then
    echo "test-slurm: FAILED (exit $rc); logs:" >&2
    for f in "$work"/slurmctld.log "$work"/slurmd.log "$work"/out/slurm/*.out; do
      [ -f "$f" ] && { echo "--- $f" >&2; tail -n 20 "$f" >&2; }
    done
  fi
  rm -rf "$work"
  exit $rc
}
trap cleanup EXIT
trap 'exit 130' INT TERM

# --- munge: reuse a running munged, else start one (the package created its key) ---
if ! munge -n </dev/null >/dev/null 2>&1; then
  mkdir -p /run/munge /var/log/munge /var/lib/munge
  chown munge:munge /run/munge /var/log/munge /var/lib/munge 2>/dev/null || true
  chmod 0755 /run/munge
  [ -f /etc/munge/munge.key ] || { mungekey --create 2>/dev/null || /usr/sbin/create-munge-key -f; }
  chown munge:munge /etc/munge/munge.key 2>/dev/null || true
  munged --pid-file="$work/munged.pid" --force 2>>"$work/munged.err" ||
    runuser -u munge -- munged --force
  started_munge=1
  [ -f "$work/munged.pid" ] || pgrep -n -x munged > "$work/munged.pid"
  for _ in $(seq 50); do munge -n </dev/null >/dev/null 2>&1 && break; sleep 0.1; done
  munge -n </dev/null >/dev/null || { echo "test-slurm: munged did not start" >&2; exit 1; }
fi

# --- a one-node cluster on non-default ports, all state under $work ---
host=$(hostname -s)
mkdir -p "$work/state" "$work/spool"
cat > "$work/slurm.conf" <<CONF
ClusterName=jrtest
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
SlurmctldPort=16817
SlurmdPort=16818
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/slurmctld.log
SlurmdLogFile=$work/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
MpiDefault=none
ReturnToService=2
MinJobAge=3600
SlurmctldTimeout=30
SlurmdTimeout=30
NodeName=$host CPUs=$(nproc) State=UNKNOWN
PartitionName=debug Nodes=ALL Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF="$work/slurm.conf"
slurmctld -f "$SLURM_CONF"
slurmd -f "$SLURM_CONF"
ok=0
for _ in $(seq 100); do
  if sinfo -h -o '%T' 2>/dev/null | grep -qE '^(idle|mixed|allocated)'; then ok=1; break; fi
  sleep 0.2
done
[ $ok = 1 ] || { echo "test-slurm: the node did not come up: $(sinfo 2>&1)" >&2; exit 1; }
echo "test-slurm: cluster up: $(sinfo -h -o '%N %T %c CPUs')"

# --- a 4-run sweep (2 values x 2 seeds) on a short rendered sequence ---
pipeline="${JR_SLURM_PIPELINE:-}"
if [ -z "$pipeline" ]; then
  if "$bin" --help | grep -q '^  run '; then pipeline=real; else pipeline=fake; fi
fi
if [ "$pipeline" = fake ]; then
  tb=$(realpath "${JR_TEST_BATCH:-build/bin/test_batch}")
  [ -x "$tb" ] || { echo "test-slurm: no $tb for the fake pipeline" >&2; exit 2; }
  export JR_BATCH_RUN_COMMAND="$tb --fake-run"
  key=registration.inlier_ratio
else
  unset JR_BATCH_RUN_COMMAND
  key=detection.min_outlier_ratio
fi
cat > "$work/sweep.json" <<JSON
{"name": "slurm-sweep",
 "sequences": [{"scene": "$repo/scenes/static_only.json", "frames": 6}],
 "config": $([ "$pipeline" = real ] && echo '{"ba": {"mode": "sync"}}' || echo '{}'),
 "grid": {"$key": [0.4, 0.6]},
 "seeds": [1, 2],
 "cache_dir": "$work/cache",
 "timeout_s": 600}
JSON
echo "test-slurm: pipeline: $pipeline"
"$bin" batch "$work/sweep.json" --out "$work/out" --emit-slurm "$work/sweep.sbatch" --slurm-tasks 4
submitted=$(bash "$work/sweep.sbatch" --submit)
echo "test-slurm: $submitted"
array_job=$(sed -E 's/.*array_job=([0-9]+).*/\1/' <<<"$submitted")
merge_job=$(sed -E 's/.*merge_job=([0-9]+).*/\1/' <<<"$submitted")

deadline=$(( $(date +%s) + timeout_s ))
while [ -n "$(squeue -h -j "$array_job,$merge_job" 2>/dev/null)" ]; do
  [ "$(date +%s)" -lt "$deadline" ] || { echo "test-slurm: jobs still queued after ${timeout_s} s" >&2; squeue >&2; exit 1; }
  sleep 1
done

states=$(scontrol -o show job "$array_job" | grep -o 'JobState=[A-Z_]*' | sort | uniq -c)
tasks=$(scontrol -o show job "$array_job" | grep -c 'ArrayTaskId=')
completed=$(scontrol -o show job "$array_job" | grep -c 'JobState=COMPLETED')
merge_state=$(scontrol -o show job "$merge_job" | grep -o 'JobState=[A-Z_]*')
echo "test-slurm: array tasks: $tasks; states: $(echo $states); merge: $merge_state"
[ "$tasks" = 4 ] && [ "$completed" = 4 ] || { echo "test-slurm: not every array task COMPLETED" >&2; exit 1; }
[ "$merge_state" = JobState=COMPLETED ] || { echo "test-slurm: the merge job did not complete" >&2; exit 1; }

# --- the same manifest locally with --jobs 2: the rows must be equal ---
"$bin" batch "$work/sweep.json" --out "$work/local" --jobs 2 --quiet
/usr/bin/python3 - "$work/out/results.jsonl" "$work/local/results.jsonl" <<'PY'
import json, sys
def load(p):
    rows = [json.loads(l) for l in open(p) if l.strip()]
    out = {}
    for r in rows:
        for k in ("wall_time_s", "run_time_s", "eval_time_s", "metrics_hash"):
            r.pop(k, None)
        r["metrics"] = {k: v for k, v in r["metrics"].items() if not k.startswith("runtime.")}
        out[r["id"]] = r
    return out, len(rows)
a, na = load(sys.argv[1]); b, nb = load(sys.argv[2])
assert na == 4 and nb == 4, f"expected 4 rows each, got {na} and {nb}"
assert all(r["status"] == "ok" for r in a.values()), [r["reason"] for r in a.values()]
for k in sorted(set(a) | set(b)):
    assert k in a and k in b, f"run {k} only on one side"
    if a[k] != b[k]:
        diff = [m for m in set(a[k]["metrics"]) | set(b[k]["metrics"]) if a[k]["metrics"].get(m) != b[k]["metrics"].get(m)]
        raise SystemExit(f"run {k} differs between Slurm and local: {sorted(diff)[:10]}")
print(f"test-slurm: merged Slurm results == local --jobs 2 results ({na} rows)")
PY
echo "test-slurm: PASS"
