#!/usr/bin/env python3
"""Python's overhead over the CLI for one default run (the paper's 15 orbits).

Interleaved, N rounds of: the CLI `nadir run --out DIR` (a subprocess, timed
from launch to exit: a Rust binary starts in about a millisecond), then
`nadir.run(out=DIR)` (the same work: every file the CLI writes; timed inside
the interpreter, after `import nadir`), then `nadir.run()` in memory (the
time series and events as DataFrames, no files). Medians are reported.

    python benchmarks/python_overhead.py --nadir target/release/nadir [--rounds 5]
"""

import argparse
import os
import shutil
import statistics
import subprocess
import tempfile
import time

import nadir


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--nadir", default="target/release/nadir")
    p.add_argument("--rounds", type=int, default=5)
    a = p.parse_args()
    cli, py_files, py_mem = [], [], []
    work = tempfile.mkdtemp()
    try:
        for i in range(a.rounds):
            d = os.path.join(work, f"cli{i}")
            t = time.perf_counter()
            subprocess.run([a.nadir, "run", "--out", d], check=True, stdout=subprocess.DEVNULL)
            cli.append(time.perf_counter() - t)
            d = os.path.join(work, f"py{i}")
            t = time.perf_counter()
            nadir.run(out=d)
            py_files.append(time.perf_counter() - t)
            t = time.perf_counter()
            r = nadir.run()
            _ = r.timeseries.shape
            py_mem.append(time.perf_counter() - t)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    m = statistics.median
    print(f"rounds: {a.rounds}, cores: {os.cpu_count()}")
    print(f"CLI nadir run --out:        median {m(cli):.3f} s  {[round(x, 3) for x in cli]}")
    print(f"nadir.run(out=...):         median {m(py_files):.3f} s  {[round(x, 3) for x in py_files]}"
          f"  overhead {100 * (m(py_files) / m(cli) - 1):+.1f} %")
    print(f"nadir.run() in memory:      median {m(py_mem):.3f} s  {[round(x, 3) for x in py_mem]}"
          f"  ({100 * (m(py_mem) / m(cli) - 1):+.1f} % against the CLI, which also writes files)")


if __name__ == "__main__":
    main()
