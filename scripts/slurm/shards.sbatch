#!/usr/bin/env bash
#SBATCH --job-name=effopt-shards
#SBATCH --cpus-per-task=1
# One shard of a grasp multi-start per Slurm array task: `effopt solve --shard auto` reads the
# shard from the task (SLURM_ARRAY_TASK_ID of SLURM_ARRAY_TASK_COUNT) and writes OUT/shard-<id>/.
# Submitted by scripts/slurm/submit (see docs/scale-out.md), or by hand:
#
#   sbatch --array=0-3 --output=OUT/logs/shard-%a.out shards.sbatch OUT
#   EFFOPT_SHARD_COUNT=4 sbatch --array=2 --output=OUT/logs/shard-%a.out shards.sbatch OUT
#                                                                   # reruns shard 2 of 4
#
# OUT is the shared run folder holding problem.toml (or problem.json). The binary is $EFFOPT
# (default: effopt on PATH). Each shard's multi-start uses the task's CPUs (--cpus-per-task).
# Exit status 0 when the shard completed (its shard.json written), even when none of its own
# runs solved: the merge decides; anything else fails the task, and the merge does not start.
set -euo pipefail

out=${1:?usage: sbatch --array=0-(N-1) shards.sbatch OUT}
effopt=${EFFOPT:-effopt}
problem=""
for p in "$out/problem.toml" "$out/problem.json"; do
  if [ -f "$p" ]; then problem=$p; break; fi
done
if [ -z "$problem" ]; then
  echo "shards.sbatch: no problem.toml or problem.json in $out" >&2
  exit 2
fi
: "${SLURM_ARRAY_TASK_ID:?shards.sbatch is an array job: sbatch --array=0-(N-1)}"
dir="$out/shard-$SLURM_ARRAY_TASK_ID"
# A shard.json left from an earlier attempt must not pass for this one.
rm -f "$dir/shard.json"

status=0
"$effopt" solve "$problem" --out "$dir" --shard auto --jobs "${SLURM_CPUS_PER_TASK:-1}" \
  --no-figures || status=$?
# 3: the shard's own best run did not solve; its outcomes still merge (the shard is complete
# exactly when shard.json was written: a shard stopped early writes none).
if [ "$status" -eq 3 ] && [ -f "$dir/shard.json" ]; then
  echo "shards.sbatch: shard $SLURM_ARRAY_TASK_ID complete (no solved run of its own)" >&2
  status=0
fi
exit "$status"
