#!/bin/bash
# Merge the shards of examples/slurm/mc_array.sbatch into $OUT/merged (mc_summary.json,
# mc_runs.csv). Missing or duplicated runs are named, and the job fails (exit 2).
#SBATCH --job-name=nadir-merge
#SBATCH --cpus-per-task=1
#SBATCH --mem=1G
#SBATCH --time=00:10:00
#SBATCH --output=nadir-merge-%j.log
set -euo pipefail
NADIR=${NADIR:-nadir}
OUT=${OUT:-nadir-campaign}
shopt -s nullglob
shards=("$OUT"/shard-*)
if [ ${#shards[@]} -eq 0 ]; then echo "no shard folders under $OUT" >&2; exit 2; fi
exec "$NADIR" merge "${shards[@]}" --out "$OUT/merged"
