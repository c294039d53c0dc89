#!/usr/bin/env python3
"""LinCov's envelope against a Monte Carlo ensemble over time (docs/model.md#lincov).

Runs `nadir lincov SCENARIO` and `nadir run SCENARIO --set seed=S` for N
seeds (a scenario without [dispersions]: `nadir run` does not draw them),
reads `lincov_envelopes.csv` and each run's `timeseries.csv`, and prints per
orbit and axis the ensemble's 1σ about its mean (RMS over the orbit's
output rows of the across-runs standard deviation) beside LinCov's 1σ
(RMS over the same rows), for the knowledge error (`*_err_deg`) and the
pointing error (`*_true_deg`). No plotting library is needed.

    python3 benchmarks/lincov_overtime.py --scenario scenarios/paper.toml --runs 20
"""

import argparse
import csv
import math
import os
import subprocess
import tempfile

AXES = [("roll", "roll_x"), ("pitch", "pitch_y"), ("yaw", "yaw_z")]


def read(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--nadir", default="target/release/nadir")
    ap.add_argument("--scenario", default="scenarios/paper.toml")
    ap.add_argument("--runs", type=int, default=20)
    ap.add_argument("--seed-base", type=int, default=1)
    ap.add_argument("--period-s", type=float, default=6080.929)
    a = ap.parse_args()
    tmp = tempfile.mkdtemp(prefix="lincov-overtime-")
    lc_dir = os.path.join(tmp, "lincov")
    subprocess.run([a.nadir, "lincov", a.scenario, "--out", lc_dir], check=True, stdout=subprocess.DEVNULL)
    env = {round(float(r["t_s"])): r for r in read(os.path.join(lc_dir, "lincov_envelopes.csv"))}
    runs = []
    for i in range(a.runs):
        out = os.path.join(tmp, f"run{i}")
        subprocess.run(
            [a.nadir, "run", a.scenario, "--set", f"seed={a.seed_base + i}", "--no-compare", "--no-figures", "--out", out],
            check=True,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        runs.append({round(float(r["t_s"])): r for r in read(os.path.join(out, "timeseries.csv"))})
    times = sorted(t for t in runs[0] if all(t in r for r in runs))
    print(f"{a.scenario}: {a.runs} runs; per orbit, 1σ in deg: ensemble (about its mean) / LinCov")
    for q, col, lname in [("knowledge", "{}_err_deg", "knowledge_error"), ("pointing", "{}_true_deg", "pointing_error")]:
        print(f"\n{q} error")
        print("| orbit | " + " | ".join(f"{ax} MC | {ax} LinCov" for ax, _ in AXES) + " |")
        print("|---|" + "---|---|" * len(AXES))
        orbits = int(times[-1] // a.period_s) + 1
        for k in range(orbits):
            ts = [t for t in times if k * a.period_s <= t < (k + 1) * a.period_s]
            ts = [t for t in ts if t in env]
            if len(ts) < 10:
                continue
            cells = []
            for ax, lax in AXES:
                mc2, lc2 = 0.0, 0.0
                for t in ts:
                    v = [float(r[t][col.format(ax)]) for r in runs]
                    m = sum(v) / len(v)
                    mc2 += sum((x - m) ** 2 for x in v) / (len(v) - 1)
                    lc2 += (float(env[t][f"{lname}_3sigma_{lax}_deg"]) / 3.0) ** 2
                cells.append(f"{math.sqrt(mc2 / len(ts)):.3g} | {math.sqrt(lc2 / len(ts)):.3g}")
            print(f"| {k} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
