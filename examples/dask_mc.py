#!/usr/bin/env python3
"""A nadir Monte Carlo on a Dask cluster: one task per shard, then the merge.

    python examples/dask_mc.py --runs 400 --shards 8 --out dask-mc            # a LocalCluster
    python examples/dask_mc.py --scheduler tcp://host:8786 --runs 4000 ...    # an existing cluster
    python examples/dask_mc.py --workers 1,2 --runs 8 --shards 4 --out d      # 1 and 2 workers: same result

Each task is ``nadir.mc(..., shard=(k, N), out=<out>/shard-k)`` — run ``i`` of
the campaign has seed ``seed_base + i`` whatever worker makes it — and
``nadir.merge`` combines the shards' records into ``<out>/merged/mc_summary.json``,
the same file as ``nadir mc`` without shards apart from its timing fields.
The folders must be on a file system every worker sees (a local disk for a
LocalCluster; a shared volume on a real cluster). A task that dies leaves its
finished runs recorded: rerunning the script resumes every shard
(``resume=True``), and the merge names any run still missing.
"""

import argparse
import hashlib
import json
import os
import sys
import time


def shard_task(scenario, overrides, runs, seed_base, k, n, out):
    """One shard on a worker (one thread: the workers are the parallelism)."""
    import nadir
    return nadir.mc(scenario, overrides, runs=runs, seed_base=seed_base, jobs=1,
                    shard=(k, n), out=out, resume=True, yes=True)


def fingerprint(summary):
    """SHA-256 of the summary without its timing fields (`timing`, each `wall_time_s`)."""
    def strip(v):
        if isinstance(v, dict):
            return {k: strip(x) for k, x in v.items()
                    if k not in ("timing", "wall_time_s", "merge_notes")}
        if isinstance(v, list):
            return [strip(x) for x in v]
        return v
    return hashlib.sha256(json.dumps(strip(summary), sort_keys=True).encode()).hexdigest()


def campaign(client, args, overrides, out):
    """Submit the shards, wait, merge; the merged summary and the wall time."""
    import nadir
    t0 = time.perf_counter()
    futures = [client.submit(shard_task, args.scenario, overrides, args.runs, args.seed_base,
                             k, args.shards, os.path.join(out, f"shard-{k}"),
                             key=f"nadir-shard-{k}-of-{args.shards}-{os.path.basename(out)}", pure=False)
               for k in range(args.shards)]
    reports = client.gather(futures)
    merged = nadir.merge([r["out_dir"] for r in reports], os.path.join(out, "merged"), force=True)
    return merged, time.perf_counter() - t0


def parse_args(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("scenario", nargs="?", default=None, help="scenario file (default: the paper's)")
    p.add_argument("--runs", type=int, default=16)
    p.add_argument("--shards", type=int, default=4)
    p.add_argument("--seed-base", type=int, default=None)
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="a scenario override (a TOML value), as the CLI's --set")
    p.add_argument("--workers", default="2",
                   help="LocalCluster worker processes; a comma list runs the campaign once per count "
                        "and checks the merged results are identical")
    p.add_argument("--scheduler", default=None, help="address of an existing Dask scheduler")
    p.add_argument("--out", default="dask-mc")
    return p.parse_args(argv)


def overrides_of(sets):
    """`--set KEY=VALUE` pairs as a dict of Python values (JSON literals: numbers,
    true/false, "strings"; anything else is kept as a string)."""
    out = {}
    for s in sets:
        key, _, text = s.partition("=")
        try:
            out[key.strip()] = json.loads(text)
        except ValueError:
            out[key.strip()] = text
    return out


def main(argv=None):
    args = parse_args(sys.argv[1:] if argv is None else argv)
    from dask.distributed import Client, LocalCluster
    overrides = overrides_of(args.set)
    results = {}
    counts = [None] if args.scheduler else [int(w) for w in args.workers.split(",")]
    for workers in counts:
        out = os.path.join(args.out, "cluster" if workers is None else f"workers-{workers}")
        if args.scheduler:
            client, cluster = Client(args.scheduler), None
        else:
            cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                   dashboard_address=None)
            client = Client(cluster)
        try:
            merged, wall = campaign(client, args, overrides, out)
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
        fp = fingerprint(merged)
        results[workers] = (fp, wall)
        print(f"dask_mc: {args.runs} runs in {args.shards} shards on "
              f"{'the cluster' if workers is None else f'{workers} worker(s)'}: {wall:.2f} s wall; "
              f"merged summary {out}/merged/mc_summary.json, sha256 without timing {fp[:16]}")
    fps = {fp for fp, _ in results.values()}
    if len(fps) != 1:
        print("dask_mc: the merged results differ between worker counts", file=sys.stderr)
        return 1
    if len(results) > 1:
        print("dask_mc: identical merged results for worker counts "
              + ", ".join(str(w) for w in results))
    return 0


if __name__ == "__main__":
    sys.exit(main())
