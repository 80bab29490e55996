#!/usr/bin/env bash
#SBATCH --job-name=effopt-merge
#SBATCH --cpus-per-task=1
# Merges the N shards of OUT into OUT/merged/solution.json, exactly the single-machine result.
# Submitted by scripts/slurm/submit after the array (--dependency=afterok:<array job id>), or
# by hand:
#
#   sbatch --dependency=afterok:JOBID --output=OUT/logs/merge.out merge.sbatch OUT N
#
# `effopt merge` refuses a missing or foreign shard and names it (exit status 2).
set -euo pipefail

out=${1:?usage: sbatch merge.sbatch OUT N}
count=${2:?usage: sbatch merge.sbatch OUT N}
effopt=${EFFOPT:-effopt}
dirs=()
for ((i = 0; i < count; i++)); do dirs+=("$out/shard-$i"); done
"$effopt" merge "${dirs[@]}" --out "$out/merged"
