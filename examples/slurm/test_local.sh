#!/bin/bash
# Runs the Slurm scripts' bodies on this machine, as Slurm would, without Slurm:
# each array index with SLURM_ARRAY_TASK_ID set, one task rerun alone as
# `sbatch --array=1` would (SLURM_ARRAY_TASK_COUNT=1: N still comes from SHARDS),
# then the merge; the merged mc_summary.json must equal the
# unsharded campaign's apart from its timing fields. (What this cannot test:
# sbatch's parsing of the #SBATCH lines, the scheduler, a shared file system.)
#   NADIR=target/release/nadir examples/slurm/test_local.sh [RUNS] [SHARDS]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
export NADIR=${NADIR:-nadir}
export RUNS=${1:-8}
export SHARDS=${2:-4}
export SETS="duration.orbits=0.3 output.steady_state_start_s=1200 control.filter_in_loop_after_s=1000"
work=$(mktemp -d)
export OUT=$work/campaign
for f in mc_array.sbatch merge.sbatch submit.sh; do bash -n "$here/$f"; done
for ((k = 0; k < SHARDS; k++)); do
  SLURM_ARRAY_TASK_ID=$k SLURM_ARRAY_TASK_COUNT=$SHARDS SLURM_CPUS_PER_TASK=1 \
    bash "$here/mc_array.sbatch" >/dev/null
done
# One task rerun alone into its folder: it resumes, and the merge is unchanged.
SLURM_ARRAY_TASK_ID=1 SLURM_ARRAY_TASK_COUNT=1 bash "$here/mc_array.sbatch" >/dev/null
bash "$here/merge.sbatch" >/dev/null
set_args=()
for s in $SETS; do set_args+=(--set "$s"); done
"$NADIR" mc --runs "$RUNS" --jobs 2 "${set_args[@]}" --out "$work/whole" >/dev/null
python3 - "$OUT/merged/mc_summary.json" "$work/whole/mc_summary.json" <<'PY'
import json, sys
def strip(v):
    if isinstance(v, dict):
        return {k: strip(x) for k, x in v.items() if k not in ("timing", "wall_time_s")}
    if isinstance(v, list):
        return [strip(x) for x in v]
    return v
a, b = (strip(json.load(open(p))) for p in sys.argv[1:3])
assert a == b, "the merged summary differs from the unsharded campaign's"
print(f"slurm test_local: {a['runs']} runs in the shards merged = the unsharded campaign (apart from timing)")
PY
# A missing shard fails the merge, naming its runs.
rm -rf "$OUT/shard-2" "$OUT/merged"
if bash "$here/merge.sbatch" 2>"$work/err"; then echo "merge should fail without shard 2" >&2; exit 1; fi
grep -q "missing" "$work/err" && grep -q "shard 2/$SHARDS" "$work/err"
echo "slurm test_local: a missing shard is named: $(cat "$work/err")"
rm -rf "$work"
