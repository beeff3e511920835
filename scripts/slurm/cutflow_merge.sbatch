#!/usr/bin/env bash
#SBATCH --job-name=cutflow-merge
#SBATCH --cpus-per-task=1
# Merges the shards' summaries once the array is over (submit with --dependency=afterany:ARRAY):
#   sbatch --dependency=afterany:ARRAY cutflow_merge.sbatch OUT
# writes OUT/merged/summary.jsonl, summary.csv and index.html from OUT/shard-*/.
set -euo pipefail
out=${1:?usage: cutflow_merge.sbatch OUT}
shopt -s nullglob
shards=("$out"/shard-*)
[ ${#shards[@]} -gt 0 ] || { echo "cutflow_merge: no $out/shard-* folders" >&2; exit 2; }
exec "${CUTFLOW:-cutflow}" batch --merge "${shards[@]}" -o "$out/merged"
