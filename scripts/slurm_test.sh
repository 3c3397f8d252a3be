#!/usr/bin/env bash
# The Slurm scripts of docs/cluster.md on a private single-node Slurm started here and stopped at exit: its own munge
# key and socket, its own slurm.conf (SLURM_CONF), ports and spool folders under WORK_DIR, so that it touches no
# system configuration and two runs do not meet. slurm_batch.sbatch tracks a manifest of 2 projects as a job array;
# slurm_shards.sbatch tracks a project in 3 shards and a dependent job merges them, which must export exactly the
# poses of a single-process run. Usage: slurm_test.sh TWINLABEL_EXE [WORK_DIR].
# Exit 77 (ctest SKIP): not root (munged and slurmd run as root here), or slurm-wlm / munge not installed.
set -euo pipefail
EXE=$(realpath "$1")
SCRIPTS=$(cd "$(dirname "$0")" && pwd)
WORK=$(realpath -m "${2:-$(mktemp -d /tmp/twinlabel_slurm.XXXXXX)}")
[[ $(id -u) -eq 0 ]] || { echo "SKIP: the private Slurm needs root"; exit 77; }
for tool in munged slurmctld slurmd sbatch scontrol python3; do
  command -v $tool >/dev/null || [[ -x /usr/sbin/$tool ]] || { echo "SKIP: $tool not installed"; exit 77; }
done
PATH=$PATH:/usr/sbin
fail() { echo "FAIL: $*"; for f in "$WORK"/slurm/*.log; do echo "== $f"; tail -20 "$f"; done; exit 1; }
rm -rf "$WORK"
mkdir -p "$WORK/slurm/spool" "$WORK/slurm/state" "$WORK/munge"
cd "$WORK"
PIDS=()
# Stops the daemons and waits until they are gone (slurmctld saves its state first).
cleanup() {
  local pids=()
  for p in "${PIDS[@]}"; do [[ -f "$p" ]] && pids+=("$(cat "$p")"); done
  for pid in "${pids[@]}"; do kill "$pid" 2>/dev/null || true; done
  for _ in $(seq 1 50); do
    local alive=0
    for pid in "${pids[@]}"; do kill -0 "$pid" 2>/dev/null && alive=1; done
    [[ $alive -eq 0 ]] && return 0
    sleep 0.2
  done
  for pid in "${pids[@]}"; do kill -9 "$pid" 2>/dev/null || true; done
}
# Waits for job $1 (all its array tasks) to leave the queue, then succeeds when every task COMPLETED with exit 0.
# (sbatch --wait polls at growing intervals, up to half a minute here.)
wait_job() {
  for _ in $(seq 1 600); do
    [[ -z "$(squeue -h -j "$1" 2>/dev/null)" ]] && break
    sleep 0.2
  done
  local states
  states=$(scontrol show job "$1" 2>/dev/null | grep -o 'JobState=[A-Z_]*' | sort -u)
  [[ "$states" == "JobState=COMPLETED" ]]
}
trap cleanup EXIT

dd if=/dev/urandom of=munge/munge.key bs=1024 count=1 status=none
chmod 400 munge/munge.key
munged --force --socket="$WORK/munge/munge.sock" --key-file="$WORK/munge/munge.key" \
  --pid-file="$WORK/munge/munged.pid" --log-file="$WORK/slurm/munged.log" --seed-file="$WORK/munge/seed"
PIDS+=("$WORK/munge/munged.pid")
HOST=$(hostname -s)
PORT=$((20000 + RANDOM % 20000))
cat > slurm/slurm.conf <<CONF
ClusterName=twinlabel-test
SlurmctldHost=$HOST
SlurmUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$WORK/munge/munge.sock
SlurmctldPort=$PORT
SlurmdPort=$((PORT + 1))
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
ReturnToService=2
SlurmctldPidFile=$WORK/slurm/slurmctld.pid
SlurmdPidFile=$WORK/slurm/slurmd.pid
SlurmdSpoolDir=$WORK/slurm/spool
StateSaveLocation=$WORK/slurm/state
SlurmctldLogFile=$WORK/slurm/slurmctld.log
SlurmdLogFile=$WORK/slurm/slurmd.log
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
JobCompType=jobcomp/none
JobAcctGatherType=jobacct_gather/none
MpiDefault=none
NodeName=$HOST CPUs=$(nproc) RealMemory=1000 State=UNKNOWN
PartitionName=test Nodes=$HOST Default=YES MaxTime=10 State=UP
CONF
export SLURM_CONF=$WORK/slurm/slurm.conf
slurmctld -f "$SLURM_CONF"
PIDS+=("$WORK/slurm/slurmctld.pid")
slurmd -f "$SLURM_CONF"
PIDS+=("$WORK/slurm/slurmd.pid")
for _ in $(seq 1 60); do
  scontrol show node "$HOST" 2>/dev/null | grep -q "State=IDLE" && break
  sleep 0.5
done
scontrol show node "$HOST" 2>/dev/null | grep -q "State=IDLE" || fail "the Slurm node did not come up"

export TWINLABEL="$EXE"
# A manifest as a job array, one project per task.
for i in 1 2; do "$EXE" synth --out "archive/p$i" --frames 30 --size 256x192 --keyframe-every 15 --seed $i >/dev/null 2>&1; done
printf '# two projects\narchive/p1/project.twinlabel\n\narchive/p2/project.twinlabel\n' > manifest.txt
N=$(sed -e 's/#.*//' manifest.txt | grep -c '[^[:space:]]')
id=$(sbatch --parsable --time=5 --array=1-"$N" --output="$WORK/array-%a.log" "$SCRIPTS/slurm_batch.sbatch" \
  manifest.txt track)
wait_job "$id" || fail "the job array failed: $(cat array-*.log)"
for i in 1 2; do
  "$EXE" track "archive/p$i/project.twinlabel" --json | python3 -c '
import json, sys
d = json.load(sys.stdin)
sys.exit(0 if d["tasks_up_to_date"] == d["tasks"] and d["tasks"] > 0 else 1)' || fail "archive/p$i is not fully tracked"
done

# Shards as a job array and a merge job that waits for it.
"$EXE" synth --out scene --frames 60 --size 256x192 --keyframe-every 15 --seed 3 >/dev/null 2>&1
cp scene/project.twinlabel scene/sharded.twinlabel
"$EXE" track scene/project.twinlabel >/dev/null 2>&1
id=$(sbatch --parsable --time=5 --array=1-3 --output="$WORK/shard-%a.log" "$SCRIPTS/slurm_shards.sbatch" \
  scene/sharded.twinlabel 3 "$WORK/shards")
merge=$(sbatch --parsable --time=5 --dependency=afterok:"$id" --output="$WORK/merge.log" \
  --wrap "'$EXE' poses merge '$WORK/scene/sharded.twinlabel' '$WORK'/shards/shard_*_of_3.json")
wait_job "$merge" || fail "the merge job failed: $(cat merge.log shard-*.log)"
grep -q "tasks_written: 4" merge.log || fail "the merge did not write the 4 tasks: $(cat merge.log)"
"$EXE" poses export scene/project.twinlabel --out single.json >/dev/null
"$EXE" poses export scene/sharded.twinlabel --out sharded.json >/dev/null
cmp -s single.json sharded.json || fail "the merged Slurm shards differ from the single-process run"
echo "slurm_test: OK"
