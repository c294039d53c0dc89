#!/bin/bash
# Merge the shards of examples/slurm/mc_array.sbatch into $OUT/merged (mc_summary.json,
# mc_runs.csv). Submitted with --dependency=afterany (submit.sh), it runs even when a shard
# failed: missing runs are then named, and the job fails (exit 2).
#SBATCH --job-name=nadir-merge
#SBATCH --cpus-per-task=1
#SBATCH --mem=1G
#SBATCH --time=00:10:00
#SBATCH --output=nadir-merge-%j.log
set -euo pipefail
NADIR=${NADIR:-nadir}
OUT=${OUT:-nadir-campaign}
SHARDS=${SHARDS:-4}
shards=()   # the array's folders that exist (a shard that never started has none: its runs are named)
for ((k = 0; k < SHARDS; k++)); do [ -d "$OUT/shard-$k" ] && shards+=("$OUT/shard-$k"); done
if [ ${#shards[@]} -eq 0 ]; then echo "no shard folders $OUT/shard-0 .. shard-$((SHARDS - 1))" >&2; exit 2; fi
exec "$NADIR" merge "${shards[@]}" --out "$OUT/merged"
