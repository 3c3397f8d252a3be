#!/usr/bin/env bash
# The GNU parallel path of docs/cluster.md, end to end on this machine: a project tracked in 3 shards by
# parallel_track.sh (through --sshlogin 2/:, GNU parallel's name for two job slots on the local host) must export
# exactly the poses of a single-process run; parallel_batch.sh must track every project of a manifest, skip them all
# on a rerun (--resume), and exit non-zero when a project fails. Usage: parallel_test.sh TWINLABEL_EXE [WORK_DIR].
# Exit 77 = GNU parallel or python3 is not installed (ctest SKIP).
set -euo pipefail
EXE=$(realpath "$1")
SCRIPTS=$(cd "$(dirname "$0")" && pwd)
WORK=${2:-$(mktemp -d /tmp/twinlabel_parallel.XXXXXX)}
for tool in parallel python3; do command -v $tool >/dev/null || { echo "SKIP: $tool not installed"; exit 77; }; done
fail() { echo "FAIL: $*"; exit 1; }
rm -rf "$WORK"
mkdir -p "$WORK"
cd "$WORK"
export TWINLABEL="$EXE"

# Shards through GNU parallel, merged, against one process.
"$EXE" synth --out scene --frames 60 --size 256x192 --keyframe-every 15 --seed 3 >/dev/null 2>&1
cp scene/project.twinlabel scene/sharded.twinlabel
"$EXE" track scene/project.twinlabel >/dev/null 2>&1
"$SCRIPTS/parallel_track.sh" scene/sharded.twinlabel 3 --sshlogin 2/: --shard-dir shards >merge.txt ||
  fail "parallel_track.sh failed: $(cat merge.txt shards/*.log)"
[[ $(ls shards/shard_*_of_3.json | wc -l) -eq 3 ]] || fail "expected 3 shard files"
grep -q "tasks_missing: 0" merge.txt || fail "the merge left tasks out: $(cat merge.txt)"
"$EXE" poses export scene/project.twinlabel --out single.json >/dev/null
"$EXE" poses export scene/sharded.twinlabel --out sharded.json >/dev/null
cmp -s single.json sharded.json || fail "the merged shards differ from the single-process run"

# Learned shards (register learned --shard) through the same script, against one process.
MODEL="$SCRIPTS/../tools/train/model/pose_net.onnx"
cp scene/project.twinlabel scene/learned_single.twinlabel
cp scene/project.twinlabel scene/learned_sharded.twinlabel
"$EXE" register learned scene/learned_single.twinlabel --model "$MODEL" --stride 4 --write >/dev/null 2>&1 ||
  fail "register learned --write failed"
"$SCRIPTS/parallel_track.sh" scene/learned_sharded.twinlabel 2 --sshlogin 2/: --shard-dir learned_shards \
  --learned "$MODEL" --stride 4 >learned_merge.txt || fail "parallel_track.sh --learned failed: $(cat learned_merge.txt learned_shards/*.log)"
[[ $(ls learned_shards/shard_*_of_2.json | wc -l) -eq 2 ]] || fail "expected 2 learned shard files"
"$EXE" poses export scene/learned_single.twinlabel --out learned_single.json >/dev/null
"$EXE" poses export scene/learned_sharded.twinlabel --out learned_sharded.json >/dev/null
cmp -s learned_single.json learned_sharded.json || fail "the merged learned shards differ from the single-process run"
cmp -s single.json learned_sharded.json && fail "the learned merge changed nothing"

# A manifest of projects, one GNU parallel job each, resumable through the job log.
for i in 1 2; do "$EXE" synth --out "archive/p$i" --frames 30 --size 256x192 --keyframe-every 15 --seed $i >/dev/null 2>&1; done
printf '# two projects\narchive/p1/project.twinlabel\n\narchive/p2/project.twinlabel\n' > manifest.txt
"$SCRIPTS/parallel_batch.sh" manifest.txt track --jobs 2 >/dev/null || fail "parallel_batch.sh track failed"
for i in 1 2; do
  "$EXE" track "archive/p$i/project.twinlabel" --json | python3 -c '
import json, sys
d = json.load(sys.stdin)
sys.exit(0 if d["tasks_up_to_date"] == d["tasks"] and d["tasks"] > 0 else 1)' || fail "archive/p$i is not fully tracked"
done
[[ $(wc -l < manifest.txt.track.joblog) -eq 3 ]] || fail "job log should hold a header and 2 jobs"
"$SCRIPTS/parallel_batch.sh" manifest.txt track --jobs 2 >/dev/null || fail "the resumed run failed"
[[ $(wc -l < manifest.txt.track.joblog) -eq 3 ]] || fail "the resumed run ran finished projects again"
"$SCRIPTS/parallel_batch.sh" manifest.txt export --out exports --jobs 2 >/dev/null || fail "parallel_batch.sh export failed"
[[ -f exports/p1_project/manifest.json || -n "$(ls exports/p1_project)" ]] || fail "no export for p1"

# A failing project makes the run fail.
printf 'archive/p1/project.twinlabel\narchive/none/project.twinlabel\n' > bad.txt
if "$SCRIPTS/parallel_batch.sh" bad.txt check >/dev/null 2>&1; then fail "a missing project did not fail the run"; fi
echo "parallel_test: OK"
