#!/usr/bin/env bash
# Runs one step (track, check, export or render) over every project of a manifest with GNU parallel: one project per
# job, up to --jobs at once, locally or on other hosts (--sshlogin; they need the same paths and twinlabel). GNU
# parallel's job log makes the run resumable: a rerun with the same --joblog skips the projects that finished, and
# `twinlabel track` itself skips the intervals that are up to date. See docs/cluster.md.
# The manifest: one project path per line, relative to the manifest's folder or absolute; '#' starts a comment.
# Usage: parallel_batch.sh MANIFEST STEP [--jobs N] [--sshlogin LOGINS] [--out DIR] [--joblog FILE] [--twinlabel EXE]
set -euo pipefail
usage() {
  echo "usage: $0 MANIFEST track|check|export|render [--jobs N] [--sshlogin LOGINS] [--out DIR] [--joblog FILE]" \
       "[--twinlabel EXE]" >&2
  exit 2
}
[[ $# -ge 2 ]] || usage
MANIFEST=$(realpath "$1")
STEP=$2
shift 2
case "$STEP" in track|check|export|render) ;; *) usage ;; esac
JOBS=1
SSH=()
OUT=""
JOBLOG="$MANIFEST.$STEP.joblog"
TWINLABEL=${TWINLABEL:-twinlabel}
while [[ $# -gt 0 ]]; do
  case "$1" in
    --jobs) JOBS=$2; shift 2 ;;
    --sshlogin) SSH=(--sshlogin "$2"); shift 2 ;;
    --out) OUT=$(realpath -m "$2"); shift 2 ;;
    --joblog) JOBLOG=$(realpath -m "$2"); shift 2 ;;
    --twinlabel) TWINLABEL=$2; shift 2 ;;
    *) usage ;;
  esac
done
command -v parallel >/dev/null || { echo "parallel_batch: GNU parallel is not installed (apt install parallel)" >&2; exit 77; }
if [[ "$STEP" == export || "$STEP" == render ]]; then
  [[ -n "$OUT" ]] || { echo "parallel_batch: --step $STEP needs --out DIR" >&2; exit 2; }
  mkdir -p "$OUT"
fi
BASE=$(dirname "$MANIFEST")
# Absolute project paths, comments and blank lines dropped.
LIST=$(mktemp)
trap 'rm -f "$LIST"' EXIT
sed -e 's/#.*//' -e 's/^[[:space:]]*//' -e 's/[[:space:]]*$//' "$MANIFEST" | grep -v '^$' |
  while IFS= read -r line; do
    if [[ "$line" == /* ]]; then echo "$line"; else echo "$BASE/$line"; fi
  done > "$LIST"
# Outputs are named after the project's folder and file (p01/project.twinlabel -> p01_project).
NAME='{= s:.*/([^/]+)/([^/]+?)(\.twinlabel)?$:$1_$2: =}'
case "$STEP" in
  track)  CMD=("$TWINLABEL" track {} --json) ;;
  check)  CMD=("$TWINLABEL" check {} --json) ;;
  export) CMD=("$TWINLABEL" export {} --out "$OUT/$NAME" --json) ;;
  render) CMD=("$TWINLABEL" render {} --out "$OUT/$NAME.mp4" --json) ;;
esac
# --resume skips the jobs the job log records as finished (--resume-failed would also retry failed ones); --results
# keeps each job's stdout and stderr.
parallel --will-cite -q --jobs "$JOBS" --joblog "$JOBLOG" --resume --results "$JOBLOG.results" "${SSH[@]}" \
  "${CMD[@]}" :::: "$LIST"
