#!/usr/bin/env bash
# A simulated archive through the batch chain (docs/cluster.md): PROJECTS synthetic projects (`twinlabel synth`,
# FRAMES frames at SIZE, a keyframe every KEY_EVERY frames) tracked, checked and exported by `twinlabel batch` with
# 1, 2 and 4 jobs, each on a fresh copy of the archive; wall time, CPU time (the children's user + system) and frames
# per wall second per step. Then the cost of shard files: one project of MERGE_FRAMES frames tracked in 4 shards with
# --out-poses, merged, the merge's microseconds per frame, and the merged export compared byte for byte with a
# single-process run. Usage: bench_archive.sh TWINLABEL_EXE [WORK_DIR]; environment PROJECTS (12), FRAMES (240),
# SIZE (256x192), KEY_EVERY (60), MERGE_FRAMES (1200), JOBS ("1 2 4").
set -euo pipefail
EXE=$(realpath "$1")
WORK=$(realpath -m "${2:-/tmp/twinlabel_bench_archive}")
PROJECTS=${PROJECTS:-12}
FRAMES=${FRAMES:-240}
SIZE=${SIZE:-256x192}
KEY_EVERY=${KEY_EVERY:-60}
MERGE_FRAMES=${MERGE_FRAMES:-1200}
JOBS=${JOBS:-1 2 4}
rm -rf "$WORK"
mkdir -p "$WORK/pristine"
cd "$WORK"
echo "machine: $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg)"
for i in $(seq -w 1 "$PROJECTS"); do
  "$EXE" synth --out "pristine/p$i" --frames "$FRAMES" --size "$SIZE" --keyframe-every "$KEY_EVERY" --seed "$((10#$i))" \
    >/dev/null 2>&1
done
TOTAL=$((PROJECTS * FRAMES))
echo "archive: $PROJECTS projects x $FRAMES frames at $SIZE (keyframe every $KEY_EVERY) = $TOTAL frames"
echo
echo "| jobs | step | wall s | CPU s | frames / wall s | done | failed |"
echo "|---:|---|---:|---:|---:|---:|---:|"
for j in $JOBS; do
  rm -rf "archive_$j"
  cp -r pristine "archive_$j"
  for step in track check export; do
    extra=()
    [[ $step == export ]] && extra=(--format csv --out "exports_$j")
    "$EXE" batch "archive_$j" --step $step --jobs "$j" --json "${extra[@]}" > "batch_${j}_$step.json" 2>/dev/null || true
    python3 - "batch_${j}_$step.json" "$j" "$step" "$TOTAL" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
total = int(sys.argv[4])
print(f"| {sys.argv[2]} | {sys.argv[3]} | {d['seconds']:.2f} | {d['cpu_seconds']:.2f} | {total / d['seconds']:.0f} |"
      f" {d['done']} | {d['failed']} |")
PY
  done
done

echo
"$EXE" synth --out merge --frames "$MERGE_FRAMES" --size "$SIZE" --keyframe-every "$KEY_EVERY" --seed 99 >/dev/null 2>&1
cp merge/project.twinlabel merge/sharded.twinlabel
start=$(date +%s.%N)
"$EXE" track merge/project.twinlabel >/dev/null 2>&1
single=$(echo "$(date +%s.%N) - $start" | bc)
start=$(date +%s.%N)
for k in 1 2 3 4; do
  "$EXE" track merge/sharded.twinlabel --shard $k/4 --out-poses "merge/shard_$k.json" >/dev/null 2>&1 &
done
wait
shards=$(echo "$(date +%s.%N) - $start" | bc)
"$EXE" poses merge merge/sharded.twinlabel merge/shard_*.json --json > merge.json
"$EXE" poses export merge/project.twinlabel --out merge/single.json >/dev/null
"$EXE" poses export merge/sharded.twinlabel --out merge/merged.json >/dev/null
same=no
cmp -s merge/single.json merge/merged.json && same=yes
bytes=$(cat merge/shard_*.json | wc -c)
python3 - merge.json "$single" "$shards" "$same" "$bytes" "$MERGE_FRAMES" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
f = d["frames_read"]
print(f"shards: one project of {sys.argv[6]} frames: single process {float(sys.argv[2]):.2f} s, 4 shards at once "
      f"{float(sys.argv[3]):.2f} s; {int(sys.argv[5]) / max(f, 1):.0f} bytes of shard file per frame")
print(f"merge: {f} frames from {d['files']} files: read+check {d['read_seconds'] * 1e3:.1f} ms, "
      f"transaction {d['write_seconds'] * 1e3:.1f} ms, {d['us_per_frame']:.1f} us per frame; "
      f"merged export identical to the single-process run: {sys.argv[4]}")
PY
