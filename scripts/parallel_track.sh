#!/usr/bin/env bash
# Tracks one project in N shards run by GNU parallel (locally, or on other hosts with --sshlogin), each shard writing
# its own file (`twinlabel track --shard K/N --out-poses`), then merges the files into the project in one transaction
# (`twinlabel poses merge`). The shards only read the project, so it may sit on a network file system; the merge is
# the only write. Remote hosts need the same paths (a shared file system) and twinlabel installed. See docs/cluster.md.
# With --learned MODEL the shards are `register learned --shard K/N --out-poses` predictions of that ONNX model
# (every --stride-th frame) instead of tracking, merged with `poses merge --model MODEL`.
# Usage: parallel_track.sh PROJECT N [--sshlogin LOGINS] [--shard-dir DIR] [--threads T] [--twinlabel EXE]
#                          [--learned MODEL [--card CARD] [--stride S]]
set -euo pipefail
usage() {
  echo "usage: $0 PROJECT N [--sshlogin LOGINS] [--shard-dir DIR] [--threads T] [--twinlabel EXE]" \
    "[--learned MODEL [--card CARD] [--stride S]]" >&2
  exit 2
}
[[ $# -ge 2 ]] || usage
PROJECT=$(realpath "$1")
N=$2
shift 2
[[ "$N" =~ ^[1-9][0-9]*$ ]] || usage
SSH=()
SHARDS="$PROJECT.shards"
THREADS=1
TWINLABEL=${TWINLABEL:-twinlabel}
MODEL=""
CARD=()
STRIDE=1
while [[ $# -gt 0 ]]; do
  case "$1" in
    --sshlogin) SSH=(--sshlogin "$2"); shift 2 ;;
    --shard-dir) SHARDS=$(realpath -m "$2"); shift 2 ;;
    --threads) THREADS=$2; shift 2 ;;
    --twinlabel) TWINLABEL=$2; shift 2 ;;
    --learned) MODEL=$(realpath "$2"); shift 2 ;;
    --card) CARD=(--card "$(realpath "$2")"); shift 2 ;;
    --stride) STRIDE=$2; shift 2 ;;
    *) usage ;;
  esac
done
command -v parallel >/dev/null || { echo "parallel_track: GNU parallel is not installed (apt install parallel)" >&2; exit 77; }
[[ -z "$MODEL" || -f "$MODEL" ]] || { echo "parallel_track: no model file $MODEL" >&2; exit 2; }
[[ ${#CARD[@]} -eq 0 || -n "$MODEL" ]] || usage
mkdir -p "$SHARDS"
rm -f "$SHARDS"/shard_*_of_"$N".json
if [[ -n "$MODEL" ]]; then
  STEP=(register learned "$PROJECT" --model "$MODEL" "${CARD[@]}" --stride "$STRIDE")
  MERGE=(--model "$MODEL" "${CARD[@]}")
else
  STEP=(track "$PROJECT" --threads "$THREADS")
  MERGE=()
fi
# --halt soon,fail=1: a failed shard stops new ones; the merge then does not run (exit non-zero).
parallel --will-cite --halt soon,fail=1 "${SSH[@]}" \
  "$TWINLABEL" "${STEP[@]}" --shard {}/"$N" --out-poses "$SHARDS"/shard_{}_of_"$N".json \
  '>' "$SHARDS"/shard_{}_of_"$N".log '2>&1' ::: $(seq 1 "$N")
"$TWINLABEL" poses merge "$PROJECT" "$SHARDS"/shard_*_of_"$N".json "${MERGE[@]}"
