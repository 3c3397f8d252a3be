#!/usr/bin/env bash
# One tracking shard of one project per Slurm array task: task K of N writes SHARD_DIR/shard_K_of_N.json and only
# reads the project; a job that depends on the array merges the files. See docs/cluster.md.
# Submit:  id=$(sbatch --parsable --array=1-N scripts/slurm_shards.sbatch PROJECT N SHARD_DIR)
#          sbatch --dependency=afterok:$id --wrap "twinlabel poses merge PROJECT SHARD_DIR/shard_*_of_N.json"
#SBATCH --job-name=twinlabel-shard
#SBATCH --cpus-per-task=2
#SBATCH --output=twinlabel-shard-%A_%a.log
set -euo pipefail
[[ $# -eq 3 ]] || { echo "usage: sbatch --array=1-N $0 PROJECT N SHARD_DIR" >&2; exit 2; }
: "${SLURM_ARRAY_TASK_ID:?run it as a job array: sbatch --array=1-N ...}"
PROJECT=$(realpath "$1")
N=$2
mkdir -p "$3"
exec "${TWINLABEL:-twinlabel}" track "$PROJECT" --shard "$SLURM_ARRAY_TASK_ID/$N" \
  --threads "${SLURM_CPUS_PER_TASK:-1}" --out-poses "$3/shard_${SLURM_ARRAY_TASK_ID}_of_$N.json" --json
