#!/usr/bin/env bash
# Submits a cutflow batch to Slurm as N array tasks plus a merge job that runs after them:
#   submit.sh N OUT INPUT... [batch and flow options]
# Prints the two job ids ("ARRAY MERGE"); the merged summary is OUT/merged/summary.jsonl.
# Extra sbatch options for both jobs: $SBATCH_ARGS (e.g. "--partition=short --time=2:00:00").
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
n=${1:?usage: submit.sh N OUT INPUT... [options]}
out=${2:?usage: submit.sh N OUT INPUT... [options]}
shift 2
[ "$n" -ge 1 ] 2>/dev/null || { echo "submit.sh: N must be a positive integer" >&2; exit 2; }
mkdir -p "$out"
# shellcheck disable=SC2086
array=$(sbatch --parsable ${SBATCH_ARGS:-} --array=0-$((n - 1)) --output="$out/slurm-%A_%a.log" \
        "$here/cutflow_shard.sbatch" "$out" "$@")
array=${array%%;*}
# shellcheck disable=SC2086
merge=$(sbatch --parsable ${SBATCH_ARGS:-} --dependency=afterany:"$array" \
        --output="$out/slurm-merge-%j.log" "$here/cutflow_merge.sbatch" "$out")
echo "$array ${merge%%;*}"
