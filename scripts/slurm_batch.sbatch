#!/usr/bin/env bash
# One project of a manifest per Slurm array task: line SLURM_ARRAY_TASK_ID of the manifest (comments and blank lines
# not counted) runs one step. Resumable: resubmit the array (or only the failed indices, --array=3,7); `track` skips
# the intervals that are up to date, `export` reuses the images it already wrote. See docs/cluster.md.
# Submit:  sbatch --array=1-$(sed -e 's/#.*//' MANIFEST | grep -c '[^[:space:]]') scripts/slurm_batch.sbatch \
#            MANIFEST track|check|export|render [OUT_DIR]
#SBATCH --job-name=twinlabel
#SBATCH --cpus-per-task=2
#SBATCH --output=twinlabel-%A_%a.log
set -euo pipefail
[[ $# -ge 2 ]] || { echo "usage: sbatch --array=1-N $0 MANIFEST STEP [OUT_DIR]" >&2; exit 2; }
: "${SLURM_ARRAY_TASK_ID:?run it as a job array: sbatch --array=1-N ...}"
MANIFEST=$(realpath "$1")
STEP=$2
OUT=${3:-}
TWINLABEL=${TWINLABEL:-twinlabel}
line=$(sed -e 's/#.*//' -e 's/^[[:space:]]*//' -e 's/[[:space:]]*$//' "$MANIFEST" | grep -v '^$' |
       sed -n "${SLURM_ARRAY_TASK_ID}p")
[[ -n "$line" ]] || { echo "manifest $MANIFEST has no project number $SLURM_ARRAY_TASK_ID" >&2; exit 1; }
[[ "$line" == /* ]] || line="$(dirname "$MANIFEST")/$line"
# Outputs are named after the project's folder and file (p01/project.twinlabel -> p01_project), as parallel_batch.sh.
name="$(basename "$(dirname "$line")")_$(basename "$line" .twinlabel)"
case "$STEP" in
  track) exec "$TWINLABEL" track "$line" --threads "${SLURM_CPUS_PER_TASK:-1}" --json ;;
  check) exec "$TWINLABEL" check "$line" --json ;;
  export) [[ -n "$OUT" ]] || { echo "export needs OUT_DIR" >&2; exit 2; }
          mkdir -p "$OUT"; exec "$TWINLABEL" export "$line" --out "$OUT/$name" --json ;;
  render) [[ -n "$OUT" ]] || { echo "render needs OUT_DIR" >&2; exit 2; }
          mkdir -p "$OUT"; exec "$TWINLABEL" render "$line" --out "$OUT/$name.mp4" --json ;;
  *) echo "unknown step $STEP (track, check, export or render)" >&2; exit 2 ;;
esac
