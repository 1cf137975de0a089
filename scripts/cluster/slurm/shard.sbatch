#!/usr/bin/env bash
# One shard of a pgrad sweep (submitted by submit.sh as an array task). --requeue: a preempted or
# failed node's task starts again, and the sweep resumes its killed runs from their checkpoints.
#SBATCH --job-name=pgrad-sweep
#SBATCH --cpus-per-task=2
#SBATCH --mem=4G
#SBATCH --time=04:00:00
#SBATCH --requeue
set -euo pipefail
out=$1
shift
exec "${PGRAD:-pgrad}" sweep --shard auto --jobs "${SLURM_CPUS_PER_TASK:-1}" --vectorise auto --quiet \
  --out "$out" "$@"
