#!/usr/bin/env bash
# Tracks one project in N shards run by GNU parallel (locally, or on other hosts with --sshlogin), each shard writing
# its own file (`twinlabel track --shard K/N --out-poses`), then merges the files into the project in one transaction
# (`twinlabel poses merge`). The shards only read the project, so it may sit on a network file system; the merge is
# the only write. Remote hosts need the same paths (a shared file system) and twinlabel installed. See docs/cluster.md.
# Usage: parallel_track.sh PROJECT N [--sshlogin LOGINS] [--shard-dir DIR] [--threads T] [--twinlabel EXE]
set -euo pipefail
usage() { echo "usage: $0 PROJECT N [--sshlogin LOGINS] [--shard-dir DIR] [--threads T] [--twinlabel EXE]" >&2; exit 2; }
[[ $# -ge 2 ]] || usage
PROJECT=$(realpath "$1")
N=$2
shift 2
[[ "$N" =~ ^[1-9][0-9]*$ ]] || usage
SSH=()
SHARDS="$PROJECT.shards"
THREADS=1
TWINLABEL=${TWINLABEL:-twinlabel}
while [[ $# -gt 0 ]]; do
  case "$1" in
    --sshlogin) SSH=(--sshlogin "$2"); shift 2 ;;
    --shard-dir) SHARDS=$(realpath -m "$2"); shift 2 ;;
    --threads) THREADS=$2; shift 2 ;;
    --twinlabel) TWINLABEL=$2; shift 2 ;;
    *) usage ;;
  esac
done
command -v parallel >/dev/null || { echo "parallel_track: GNU parallel is not installed (apt install parallel)" >&2; exit 77; }
mkdir -p "$SHARDS"
rm -f "$SHARDS"/shard_*_of_"$N".json
# --halt soon,fail=1: a failed shard stops new ones; the merge then does not run (exit non-zero).
parallel --will-cite --halt soon,fail=1 "${SSH[@]}" \
  "$TWINLABEL" track "$PROJECT" --shard {}/"$N" --threads "$THREADS" --out-poses "$SHARDS"/shard_{}_of_"$N".json \
  '>' "$SHARDS"/shard_{}_of_"$N".log '2>&1' ::: $(seq 1 "$N")
"$TWINLABEL" poses merge "$PROJECT" "$SHARDS"/shard_*_of_"$N".json
