#!/usr/bin/env bash
# Submit a pgrad sweep to Slurm as a job array, one shard per task, and a job that tabulates the
# shared sweep folder once every task has succeeded.
#
#   scripts/cluster/slurm/submit.sh SHARDS SWEEP_DIR [pgrad sweep flags...]
#   e.g. scripts/cluster/slurm/submit.sh 8 /shared/sweeps/acrobot --env acrobot --algo actor-critic \
#          --alpha-theta 1e-3,3e-3 --alpha-w 1e-3,3e-3 --fourier-order 5,10 --seeds 0..10
#
# SWEEP_DIR must be on a filesystem every node sees. Environment: PGRAD (the pgrad binary on the
# nodes, default `pgrad`), SBATCH_FLAGS (extra sbatch flags: partition, account, time).
set -euo pipefail
if [ $# -lt 2 ]; then
  echo "usage: $0 SHARDS SWEEP_DIR [pgrad sweep flags...]" >&2
  exit 2
fi
shards=$1
out=$2
shift 2
case $shards in '' | *[!0-9]* | 0) echo "SHARDS must be a positive integer, got $shards" >&2; exit 2 ;; esac
here=$(cd "$(dirname "$0")" && pwd)
mkdir -p "$out"
# One task per shard: task i runs shard i + 1 of SHARDS (pgrad reads the array's own variables).
# shellcheck disable=SC2086  # SBATCH_FLAGS is a list of flags
array=$(sbatch --parsable ${SBATCH_FLAGS:-} --array="0-$((shards - 1))" --output="$out/slurm-%A_%a.out" \
  "$here/shard.sbatch" "$out" "$@")
array=${array%%;*}
# shellcheck disable=SC2086
table=$(sbatch --parsable ${SBATCH_FLAGS:-} --dependency="afterok:$array" --output="$out/slurm-%j-table.out" \
  "$here/table.sbatch" "$out")
echo "submitted array $array ($shards shards) and table job ${table%%;*}; results in $out/table.md"
