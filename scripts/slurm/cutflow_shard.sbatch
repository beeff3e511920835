#!/usr/bin/env bash
#SBATCH --job-name=cutflow-shard
#SBATCH --cpus-per-task=1
# One shard of a cutflow batch, as a task of a job array (see README.md here):
#   sbatch --array=0-$((N-1)) cutflow_shard.sbatch OUT INPUT... [batch and flow options]
# runs `cutflow batch INPUT... -o OUT/shard-I --shard I/N -j <the task's CPUs>`, where I counts
# the tasks from 0 and N is the array's task count. $CUTFLOW names the binary (default: cutflow).
set -euo pipefail
: "${SLURM_ARRAY_TASK_ID:?not a job array task: submit with sbatch --array=0-N-1}"
out=${1:?usage: cutflow_shard.sbatch OUT INPUT... [options]}
shift
index=$((SLURM_ARRAY_TASK_ID - ${SLURM_ARRAY_TASK_MIN:-0}))
exec "${CUTFLOW:-cutflow}" batch "$@" -o "$out/shard-$index" \
  --shard "$index/${SLURM_ARRAY_TASK_COUNT:?}" -j "${SLURM_CPUS_PER_TASK:-1}"
