#!/bin/bash
# One shard of a nadir Monte Carlo per Slurm array task (docs/outputs.md#sharded-campaigns).
#
#   SHARDS=4 sbatch --array=0-3 examples/slurm/mc_array.sbatch     # 4 shards; then:
#   SHARDS=4 sbatch --dependency=afterany:<array job id> examples/slurm/merge.sbatch
#   (or SHARDS=4 examples/slurm/submit.sh, which does both)
#
# Task K of N = $SHARDS runs the campaign's runs ⌊K·R/N⌋ .. ⌊(K+1)·R/N⌋ with their own seeds
# and writes their records to $OUT/shard-K. The array indices must be 0 .. SHARDS-1. N comes
# from SHARDS, not from the array's size, so that one failed task can be rerun alone
# (`SHARDS=4 sbatch --array=2 …`); a task that is requeued or rerun continues from its
# records (--resume). The folders must be on a file system the merge job sees.
#SBATCH --job-name=nadir-mc
#SBATCH --array=0-3
#SBATCH --cpus-per-task=2
#SBATCH --mem=2G
#SBATCH --time=02:00:00
#SBATCH --output=nadir-mc-%A_%a.log
set -euo pipefail
NADIR=${NADIR:-nadir}                # the nadir binary (cargo install --path crates/cli)
RUNS=${RUNS:-400}                    # the whole campaign's runs
OUT=${OUT:-nadir-campaign}           # one folder per shard below it
SCENARIO=${SCENARIO:-}               # scenario files, space-separated (default: the paper's)
SETS=${SETS:-}                       # --set KEY=VALUE overrides, space-separated
SHARDS=${SHARDS:-4}                  # N: the campaign's number of shards (the --array=0-3 above)
K=${SLURM_ARRAY_TASK_ID:?not in a Slurm array task}
N=$SHARDS
set_args=()
for s in $SETS; do set_args+=(--set "$s"); done
# shellcheck disable=SC2086  # SCENARIO is a list of paths
exec "$NADIR" mc $SCENARIO --runs "$RUNS" --shard "$K/$N" --jobs "${SLURM_CPUS_PER_TASK:-1}" \
  "${set_args[@]}" --out "$OUT/shard-$K" --resume --yes
