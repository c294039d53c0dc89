#!/usr/bin/env python3
"""LinCov against the Monte Carlo budget (docs/model.md#lincov, issue #19).

Runs `nadir budget --method lincov` on each scenario (timed), reads the
Monte Carlo budget of the same scenario (a folder written by
`nadir budget SCENARIO --runs 200`, or made here with --run-mc, timed), and
compares, per axis, AKE and APE of the all-sources variant (the nominal
variant for a scenario whose groups are all at nominal, e.g. the paper's):

* LinCov's 1σ against the Monte Carlo's pooled 1σ: pass when within 10 %,
  or when LinCov's |μ| + 3σ lies inside the Monte Carlo's 95 % bootstrap
  interval of |μ| + 3σ (the wider of the two);
* per-source contributions (|μ_g| + 3σ_g over the nominal floor), for every
  group whose variance share σ_g² / σ²(all sources) is at least 10 %: pass
  when within 15 %, or inside the Monte Carlo's paired-bootstrap interval;
* the speed: the whole LinCov budget's wall time against the Monte Carlo
  budget's (`wall_time_s` of its budget.json), same machine.

Usage (from the repository root, after `cargo build --release`):

    python3 benchmarks/lincov_validate.py --run-mc --runs 200 \\
        --scenario scenarios/realistic.toml:/tmp/lincov-mc200 \\
        --scenario scenarios/paper.toml:/tmp/lincov-mc200-paper \\
        --out benchmarks/results/lincov-validation.md

Without --run-mc the Monte Carlo folders must exist (made by
`nadir budget SCENARIO --runs 200 --out DIR --yes`; the paper's with
`--headline-runs 3`, its all-sources variant being the nominal one).
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

AXES = ["roll_x", "pitch_y", "yaw_z"]
INDICES = ["AKE", "APE"]
# The windowed indices (compared, reported, not part of the criteria).
WINDOWED = ["RPE_1s", "RPE_10s", "PDE"]


def run(cmd):
    t0 = time.time()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    return time.time() - t0


def load(folder):
    with open(os.path.join(folder, "budget.json")) as f:
        return json.load(f)


def row(b, variant, index, axis):
    for r in b["rows"]:
        if r["variant"] == variant and r["index"] == index and r["axis"] == axis:
            return r
    return None


def headline(b):
    """The variant compared: all sources, unless no group was run (then nominal, 200 runs)."""
    return "all_sources" if any(g["run"] for g in b["groups"]) else "nominal"


def compare_axes(lc, mc, lines, indices=INDICES, counts=True):
    v = headline(mc)
    ok_all = True
    lines.append(f"Variant `{v}`; MC {row(mc, v, 'AKE', 'roll_x')['runs']} runs; deg.\n")
    lines.append("| index | axis | LinCov μ | LinCov 1σ | MC μ | MC 1σ | 1σ diff | LinCov \\|μ\\|+3σ | MC \\|μ\\|+3σ [95 % CI] | verdict |")
    lines.append("|---|---|---|---|---|---|---|---|---|---|")
    for ix in indices:
        if row(lc, v, ix, "roll_x") is None or row(mc, v, ix, "roll_x") is None:
            continue
        for ax in AXES:
            l, m = row(lc, v, ix, ax)["mixed"], row(mc, v, ix, ax)["mixed"]
            rel = l["sigma"] / m["sigma"] - 1.0
            ci = m.get("index_9973_ci95")
            in_ci = ci is not None and ci[0] <= l["index_9973"] <= ci[1]
            ok = abs(rel) <= 0.10 or in_ci
            if counts:
                ok_all &= ok
            why = "within 10 %" if abs(rel) <= 0.10 else ("inside CI" if in_ci else "**MISS**")
            cis = f"[{ci[0]:.4g}, {ci[1]:.4g}]" if ci else "-"
            lines.append(
                f"| {ix} | {ax} | {l['mean']:.3g} | {l['sigma']:.4g} | {m['mean']:.3g} | {m['sigma']:.4g} | "
                f"{100 * rel:+.1f} % | {l['index_9973']:.4g} | {m['index_9973']:.4g} {cis} | {why} |"
            )
    return ok_all


def compare_contributions(lc, mc, lines):
    if headline(mc) != "all_sources":
        lines.append("No source group differs from nominal: no contributions.\n")
        return True
    ok_all = True
    lines.append("\nContributions |μ_g| + 3σ_g over the nominal floor, groups with a variance share ≥ 10 % (MC's share), deg.\n")
    lines.append("| index | axis | group | share | LinCov | MC [95 % CI] | diff | verdict |")
    lines.append("|---|---|---|---|---|---|---|---|")
    for ix in INDICES:
        for ax in AXES:
            tot = row(mc, "all_sources", ix, ax)["mixed"]["sigma"] ** 2
            for g in mc["groups"]:
                if not g["run"]:
                    continue
                m = row(mc, g["id"], ix, ax)
                l = row(lc, g["id"], ix, ax)
                share = m["contribution"][1] ** 2 / tot
                if share < 0.10:
                    continue
                cm, cl = m["contribution"][2], l["contribution"][2]
                ci = m.get("contribution_ci95")
                rel = cl / cm - 1.0 if cm > 0 else float("nan")
                in_ci = ci is not None and ci[0] <= cl <= ci[1]
                ok = abs(rel) <= 0.15 or in_ci
                ok_all &= ok
                why = "within 15 %" if abs(rel) <= 0.15 else ("inside CI" if in_ci else "**MISS**")
                cis = f"[{ci[0]:.4g}, {ci[1]:.4g}]" if ci else "-"
                lines.append(
                    f"| {ix} | {ax} | {g['id']} | {100 * share:.0f} % | {cl:.4g} | {cm:.4g} {cis} | {100 * rel:+.1f} % | {why} |"
                )
    return ok_all


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--nadir", default="target/release/nadir")
    ap.add_argument("--scenario", action="append", required=True, help="SCENARIO.toml:MC_FOLDER")
    ap.add_argument("--run-mc", action="store_true", help="make the Monte Carlo budgets first (timed)")
    ap.add_argument("--runs", default="200")
    ap.add_argument("--out", default="-")
    a = ap.parse_args()
    lines = ["# LinCov against the Monte Carlo budget\n"]
    verdict = True
    for spec in a.scenario:
        scn, mc_dir = spec.rsplit(":", 1)
        if a.run_mc:
            cmd = [a.nadir, "budget", scn, "--runs", a.runs, "--out", mc_dir, "--yes", "--force"]
            if "paper" in os.path.basename(scn):
                cmd += ["--headline-runs", "3"]
            run(cmd)
        lc_dir = tempfile.mkdtemp(prefix="lincov-")
        t_lc = run([a.nadir, "budget", scn, "--method", "lincov", "--out", lc_dir, "--force"])
        lc, mc = load(lc_dir), load(mc_dir)
        lines.append(f"## `{scn}`\n")
        ok = compare_axes(lc, mc, lines)
        ok &= compare_contributions(lc, mc, lines)
        lines.append("\nThe windowed indices (RPE, PDE; reported, not in the criteria):\n")
        compare_axes(lc, mc, lines, WINDOWED, counts=False)
        t_mc = mc["wall_time_s"]
        ratio = t_mc / t_lc
        lines.append(
            f"\nSpeed: LinCov budget {lc['runs_made']} passes in {t_lc:.2f} s wall (process; "
            f"{lc['wall_time_s']:.2f} s inside), Monte Carlo budget {mc['runs_made']} runs in {t_mc:.0f} s wall: "
            f"{ratio:.0f}x ({'≥' if ratio >= 100 else '**below**'} 100x).\n"
        )
        verdict &= ok and ratio >= 100
    lines.append(f"\nOverall: {'PASS' if verdict else 'FAIL (see the rows marked MISS)'}\n")
    text = "\n".join(lines)
    if a.out == "-":
        print(text)
    else:
        with open(a.out, "w") as f:
            f.write(text)
        print(text)
    return 0 if verdict else 1


if __name__ == "__main__":
    sys.exit(main())
