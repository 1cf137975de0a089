#!/usr/bin/env bash
# The table of a sweep folder every shard has written into (submitted by submit.sh, after the array).
#SBATCH --job-name=pgrad-table
#SBATCH --cpus-per-task=1
#SBATCH --mem=1G
#SBATCH --time=00:20:00
set -euo pipefail
exec "${PGRAD:-pgrad}" table "$1" --out "$1"
