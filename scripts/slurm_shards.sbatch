#!/usr/bin/env bash
# One tracking shard of one project per Slurm array task: task K of N writes SHARD_DIR/shard_K_of_N.json and only
# reads the project; a job that depends on the array merges the files. See docs/cluster.md.
# Submit:  id=$(sbatch --parsable --array=1-N scripts/slurm_shards.sbatch PROJECT N SHARD_DIR)
#          sbatch --dependency=afterok:$id --wrap "twinlabel poses merge PROJECT SHARD_DIR/shard_*_of_N.json"
# With a fourth argument MODEL (an ONNX pose network) each task writes `register learned --shard K/N` predictions
# instead (every $TWINLABEL_STRIDE-th frame, default 1); merge them with `poses merge ... --model MODEL`.
#SBATCH --job-name=twinlabel-shard
#SBATCH --cpus-per-task=2
#SBATCH --output=twinlabel-shard-%A_%a.log
set -euo pipefail
[[ $# -eq 3 || $# -eq 4 ]] || { echo "usage: sbatch --array=1-N $0 PROJECT N SHARD_DIR [MODEL]" >&2; exit 2; }
: "${SLURM_ARRAY_TASK_ID:?run it as a job array: sbatch --array=1-N ...}"
PROJECT=$(realpath "$1")
N=$2
mkdir -p "$3"
if [[ $# -eq 4 ]]; then
  exec "${TWINLABEL:-twinlabel}" register learned "$PROJECT" --model "$(realpath "$4")" --stride "${TWINLABEL_STRIDE:-1}" \
    --shard "$SLURM_ARRAY_TASK_ID/$N" --out-poses "$3/shard_${SLURM_ARRAY_TASK_ID}_of_$N.json" --json
fi
exec "${TWINLABEL:-twinlabel}" track "$PROJECT" --shard "$SLURM_ARRAY_TASK_ID/$N" \
  --threads "${SLURM_CPUS_PER_TASK:-1}" --out-poses "$3/shard_${SLURM_ARRAY_TASK_ID}_of_$N.json" --json
