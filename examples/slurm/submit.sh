#!/bin/bash
# Submit the array and the merge that waits for it:  RUNS=400 SHARDS=4 examples/slurm/submit.sh
# (afterany: the merge runs even if a shard failed, and names the runs that are missing).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
export SHARDS=${SHARDS:-4}
array=$(sbatch --parsable --array=0-$((SHARDS - 1)) "$here/mc_array.sbatch")
sbatch --dependency=afterany:"${array%%;*}" "$here/merge.sbatch"
