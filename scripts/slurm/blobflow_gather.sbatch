#!/usr/bin/env bash
# The gather job: mesh, subdivide and export every frame the array wrote into DIR, giving
# DIR/NAME.glb and DIR/NAME.usda. Submitted by scripts/slurm/submit.sh with
# --dependency=afterok:ARRAY_JOB, so it starts when every array task has succeeded.
#   sbatch blobflow_gather.sbatch DIR [--frames A-B]
#SBATCH --job-name=blobflow-gather
#SBATCH --cpus-per-task=1
set -euo pipefail

if [ $# -lt 1 ]; then
  echo "usage: sbatch blobflow_gather.sbatch DIR [--frames A-B]" >&2
  exit 2
fi
dir=$1
shift
blobflow=${BLOBFLOW:-blobflow}
threads=()
[ -n "${SLURM_CPUS_PER_TASK:-}" ] && threads=(--threads "$SLURM_CPUS_PER_TASK")

for stage in mesh subdivide export; do
  echo "blobflow_gather: $stage $dir" >&2
  "$blobflow" "$stage" "$dir" "${threads[@]}" "$@"
done
