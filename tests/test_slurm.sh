#!/usr/bin/env bash
# scripts/sweep-slurm on a real Slurm: a single-node cluster on this machine (Debian's slurmctld
# and slurmd, munged with a fresh key, slurm.conf generated in a temporary folder, no systemd,
# one stand-in GPU) runs PLAN as 3 shards on lavapipe. The merged file must equal a single-machine sweep in every
# count and error (times, images and devices aside), and a task cancelled in the middle of its
# shard must be resubmitted and go on from its resume point (its finished runs kept as they were).
#   tests/test_slurm.sh SLCBENCH PLAN PYTHON
# Exit 77 (skipped) only when slurm-wlm or munge is not installed; needs root (slurmd does).
# The daemons, their jobs and the temporary folder go whatever happens.
set -euo pipefail
slcbench=$(realpath "$1") plan=$(realpath "$2") python=$3
root=$(cd "$(dirname "$0")/.." && pwd)
export PATH=$PATH:/usr/sbin
for tool in slurmctld slurmd sbatch squeue scancel sinfo munged mungekey; do
  command -v "$tool" >/dev/null || { echo "test_slurm: $tool not installed (slurm-wlm, munge): skipped"; exit 77; }
done
[ "$(id -u)" -eq 0 ] || { echo "test_slurm: slurmd needs root" >&2; exit 1; }

tmp=$(mktemp -d /tmp/slc-slurm.XXXXXX)
daemons=() sweeper=""
cleanup() {
  set +e
  [ -n "$sweeper" ] && kill "$sweeper" 2>/dev/null && wait "$sweeper"  # it cancels its job
  if [ -f "$tmp/slurm.conf" ] && ((${#daemons[@]} == 3)); then
    scancel --quiet --user root  # jobs of this private cluster only (SLURM_CONF)
    for ((i = 0; i < 60 && $(squeue -h 2>/dev/null | wc -l) > 0; i++)); do sleep 0.5; done
  fi
  for ((i = ${#daemons[@]} - 1; i >= 0; i--)); do  # slurmd, slurmctld, then munged
    kill "${daemons[i]}" 2>/dev/null && wait "${daemons[i]}" 2>/dev/null
  done
  rm -rf "$tmp"
}
trap cleanup EXIT
trap 'exit 1' INT TERM

fail() { echo "test_slurm: FAIL: $*" >&2; exit 1; }
t0=$(date +%s)

# The same plan on this machine, no Slurm: what the merged shards must equal.
"$slcbench" sweep "$plan" --device llvmpipe --out "$tmp/single/results.json" 2>"$tmp/single.log" ||
  { cat "$tmp/single.log"; fail "single-machine sweep"; }
t1=$(date +%s)

# The cluster: munged, slurmctld, slurmd, on ports nobody uses.
read -r ctld_port slurmd_port < <("$python" -c '
import socket
s = [socket.socket() for _ in range(2)]
for x in s: x.bind(("127.0.0.1", 0))
print(*[x.getsockname()[1] for x in s])')
node=$(hostname -s)
mkdir -p "$tmp/state" "$tmp/spool"
mungekey --create --keyfile="$tmp/munge.key"
munged -F --force --socket="$tmp/munge.socket" --key-file="$tmp/munge.key" --pid-file="$tmp/munged.pid" \
  --seed-file="$tmp/munged.seed" --log-file="$tmp/munged.log" >"$tmp/munged.out" 2>&1 &
daemons+=($!)
cat >"$tmp/slurm.conf" <<EOF
ClusterName=slctest
SlurmctldHost=$node(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$tmp/munge.socket
StateSaveLocation=$tmp/state
SlurmdSpoolDir=$tmp/spool
SlurmctldPidFile=$tmp/slurmctld.pid
SlurmdPidFile=$tmp/slurmd.pid
SlurmctldLogFile=$tmp/slurmctld.log
SlurmdLogFile=$tmp/slurmd.log
MailProg=/bin/true
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
MpiDefault=none
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
GresTypes=gpu
NodeName=$node NodeAddr=127.0.0.1 CPUs=$(nproc) Gres=gpu:1 State=UNKNOWN
PartitionName=slc Nodes=$node Default=YES MaxTime=INFINITE State=UP
EOF
# One stand-in GPU (a gres backed by /dev/null), so that sweep-slurm takes a GPU cluster's path
# (--gres gpu:1 per task); slcbench measures on lavapipe all the same.
echo "NodeName=$node Name=gpu File=/dev/null" >"$tmp/gres.conf"
export SLURM_CONF=$tmp/slurm.conf
for ((i = 0; i < 50; i++)); do [ -S "$tmp/munge.socket" ] && break; sleep 0.1; done
slurmctld -D -i >"$tmp/slurmctld.out" 2>&1 &
daemons+=($!)
slurmd -D -N "$node" >"$tmp/slurmd.out" 2>&1 &
daemons+=($!)
for ((i = 0; i < 60; i++)); do
  [ "$(sinfo -h -o %t 2>/dev/null)" = idle ] && break
  sleep 0.5
done
[ "$(sinfo -h -o %t 2>/dev/null)" = idle ] || { tail -n 20 "$tmp"/slurm*.log; fail "the node did not come up"; }

# The plan through Slurm as 3 shards; shard 1 (the costliest) is cancelled after its first run.
out=$tmp/slurm
"$root/scripts/sweep-slurm" "$plan" --out "$out" --shards 3 --retries 1 --slcbench "$slcbench" \
  -- --device llvmpipe >"$tmp/sweep-slurm.log" 2>&1 &
sweeper=$!
runs() { local n; n=$(grep -c '"config_id":' "$1" 2>/dev/null); echo "${n:-0}"; }  # records in a results file
shard=$out/shards/1-of-3.json
for ((i = 0; i < 600 && $(runs "$shard") < 1; i++)); do sleep 0.2; done
# A known state before the cancel: shard 1's slcbench (found by its own output file, which only
# this test's task writes) is stopped, so it cannot finish its shard while the test looks; it
# must then be a RUNNING task with a run recorded and no exit status. scancel resumes and ends it.
pid=$(pgrep -f -- "--out $shard --images" || true)
[ -n "$pid" ] || fail "shard 1's slcbench is not running after its first run"
kill -STOP $pid
task=$(squeue -h -t RUNNING -o '%i' | grep '_1$' || true)
[ -n "$task" ] || fail "shard 1 has no running task to cancel"
[ ! -f "$out/shards/1-of-3.status" ] || fail "shard 1 ended before it was stopped: $(cat "$out/shards/1-of-3.status")"
(($(runs "$shard") >= 1)) || fail "shard 1 stopped with no run recorded"
scancel "$task"
kill -CONT $pid 2>/dev/null || true  # in case Slurm's signals wait for it
for ((i = 0; i < 100 && $(squeue -h -o '%i' | grep -c "^$task\$") > 0; i++)); do sleep 0.2; done
cp "$shard" "$tmp/cancelled.json"
[ ! -f "$out/shards/1-of-3.status" ] || fail "shard 1 ended before it was cancelled: $(cat "$out/shards/1-of-3.status")"
rc=0
wait "$sweeper" || rc=$?
sweeper=""
cat "$tmp/sweep-slurm.log"
((rc == 0)) || fail "sweep-slurm exited $rc"
grep -q "resubmitting shard(s) 1 " "$tmp/sweep-slurm.log" || fail "the cancelled shard was not resubmitted"
grep -q "shard(s) 1,2,3 of 3, --gres gpu:1" "$tmp/sweep-slurm.log" || fail "the tasks did not ask for a GPU each"
t2=$(date +%s)

"$python" - "$tmp/single/results.json" "$out/results.json" "$tmp/cancelled.json" "$shard" <<'EOF'
import json, sys
single, merged, cancelled, final = (json.load(open(p)) for p in sys.argv[1:])

def deterministic(run):  # everything but timings, image paths and the device
    r = {k: v for k, v in run.items() if k not in ("times_ms", "frame_times_ms", "repeats_started_s", "images", "device")}
    r["frames"] = [{k: v for k, v in f.items() if k != "times_ms"} for f in run.get("frames", [])]
    return r

a, b = [deterministic(r) for r in single["runs"]], [deterministic(r) for r in merged["runs"]]
assert len(a) == len(b) == len(set(r["config_id"] for r in b)), (len(a), len(b))
for x, y in zip(a, b):
    assert x == y, f"{x['config_id']} differs from the single-machine sweep: " + \
        ", ".join(k for k in x.keys() | y.keys() if x.get(k) != y.get(k))
assert merged["missing"] == [] and len(merged["merged"]) == 3, (merged["missing"], merged["merged"])
assert all(r["device"] == single["device"] for r in merged["runs"])
# Resumed, not rerun: the runs the cancelled task had finished are in the final shard as they were.
kept = cancelled["runs"]
assert 1 <= len(kept) < len(final["runs"]), (len(kept), len(final["runs"]))
assert final["runs"][:len(kept)] == kept, "the resubmitted task rendered finished runs again"
print(f"test_slurm: {len(b)} runs equal the single-machine sweep; {len(kept)} of shard 1's "
      f"{len(final['runs'])} runs kept across its cancellation")
EOF
"$python" "$root/tests/validate_results.py" "$out/results.json" "$root/results/schema.json"
"$root/scripts/perf-check" "$out/results.json" "$tmp/single/results.json" --ratio-factor 1000 >"$tmp/perf-check.log" ||
  { cat "$tmp/perf-check.log"; fail "perf-check on the merged file"; }
[ -s "$out/report/report.html" ] || fail "no report"
echo "test_slurm: single-machine sweep $((t1 - t0)) s, through Slurm (3 shards, one cancelled) $((t2 - t1)) s"
