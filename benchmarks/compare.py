#!/usr/bin/env python3
"""Side-by-side speed comparison: Basilisk (bsk) vs nadir on the paper's Table 1 scenario.

Driven by benchmarks/basilisk_compare.sh, which makes the virtual environment with bsk and
then runs this file with that environment's Python. Standard library only (the Basilisk side
runs in a child process: benchmarks/basilisk_table1.py).

For each of --repeat runs it measures
  * Basilisk: the wall time of ExecuteSimulation() (reported by basilisk_table1.py), the loop's
    CPU time, steps, steps/s, and the peak RSS of the Basilisk process;
  * nadir: `nadir run --set duration.orbits=N --out <tmpdir>`; the simulation-loop wall time is
    `wall_time_s` from <tmpdir>/summary.json; the whole process is timed too (wall, user+sys
    CPU, peak RSS) with /usr/bin/time -v, or os.wait4 when /usr/bin/time is missing.
The headline numbers are the minimum over the repeats (the least-disturbed run: the machine is
shared); every run is kept in the results file.

Writes benchmarks/results/<UTC date>-<host>.json (<...>-<N>orbits.json when N != 1; or --output) with the machine description and
the raw numbers, and prints a table.
"""

import argparse
import datetime as dt
import json
import os
import platform
import re
import shutil
import socket
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
ORBIT_PERIOD_S = 6080.929
STEP_NS = 32_768_000
GNU_TIME = "/usr/bin/time"
PAPER_STEADY_STATE_START_S = 40000.0


def sh(cmd):
    """Output of a command, or None when it fails (machine description only)."""
    try:
        return subprocess.run(cmd, capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return None


def machine_description(python_exe):
    cpu_model = None
    lscpu = sh(["lscpu"])
    if lscpu:
        m = re.search(r"^Model name:\s*(.+)$", lscpu, re.M)
        cpu_model = m.group(1).strip() if m else None
    bsk_version = sh([python_exe, "-c", "import Basilisk; print(Basilisk.__version__)"])
    if bsk_version is None:
        bsk_version = sh([python_exe, "-m", "pip", "show", "bsk"])
        if bsk_version:
            m = re.search(r"^Version:\s*(.+)$", bsk_version, re.M)
            bsk_version = m.group(1) if m else None
    mem_total_kb = None
    try:
        with open("/proc/meminfo") as f:
            m = re.search(r"MemTotal:\s*(\d+)", f.read())
            mem_total_kb = int(m.group(1)) if m else None
    except OSError:
        pass
    return {
        "host": socket.gethostname(),
        "cpu_model": cpu_model,
        "nproc": int(sh(["nproc"]) or 0) or os.cpu_count(),
        "mem_total_gib": round(mem_total_kb / 1024**2, 1) if mem_total_kb else None,
        "kernel": platform.release(),
        "rustc": sh(["rustc", "--version"]),
        "cargo": sh(["cargo", "--version"]),
        "python": sh([python_exe, "-c", "import sys; print(sys.version.split()[0])"]),
        "bsk": bsk_version,
        "numpy": sh([python_exe, "-c", "import numpy; print(numpy.__version__)"]),
        "nadir_commit": sh(["git", "-C", REPO, "rev-parse", "HEAD"]),
        "nadir_worktree_dirty": bool(sh(["git", "-C", REPO, "status", "--porcelain"])),
        "loadavg_at_start": list(os.getloadavg()),
    }


def parse_gnu_time(path):
    """Fields of `/usr/bin/time -v` output: peak RSS (MB), user, sys and elapsed wall (s)."""
    with open(path) as f:
        text = f.read()

    def grab(label):
        m = re.search(re.escape(label) + r":\s*(.+)$", text, re.M)
        return m.group(1).strip() if m else None

    rss_kb = grab("Maximum resident set size (kbytes)")
    elapsed = grab("Elapsed (wall clock) time (h:mm:ss or m:ss)")
    wall = None
    if elapsed:
        parts = [float(p) for p in elapsed.split(":")]
        wall = sum(p * 60**i for i, p in enumerate(reversed(parts)))
    user = grab("User time (seconds)")
    system = grab("System time (seconds)")
    return {
        "peak_rss_mb": int(rss_kb) / 1024.0 if rss_kb else None,
        "user_s": float(user) if user else None,
        "sys_s": float(system) if system else None,
        "elapsed_s": wall,
    }


def run_measured(cmd, workdir, log_prefix, cwd=None):
    """Run cmd to completion; stdout/stderr go to files. Returns (rc, stdout, stderr, process)."""
    out_path = os.path.join(workdir, log_prefix + ".stdout")
    err_path = os.path.join(workdir, log_prefix + ".stderr")
    time_path = os.path.join(workdir, log_prefix + ".time")
    use_gnu_time = os.access(GNU_TIME, os.X_OK)
    full = [GNU_TIME, "-v", "-o", time_path] + cmd if use_gnu_time else cmd
    t0 = time.perf_counter()
    with open(out_path, "w") as fo, open(err_path, "w") as fe:
        p = subprocess.Popen(full, stdout=fo, stderr=fe, cwd=cwd)
        _, status, ru = os.wait4(p.pid, 0)
        p.returncode = os.waitstatus_to_exitcode(status)
    wall = time.perf_counter() - t0
    proc = {"wall_s": wall, "measured_with": "/usr/bin/time -v" if use_gnu_time else "os.wait4"}
    if use_gnu_time and os.path.exists(time_path):
        proc.update(parse_gnu_time(time_path))
    else:
        # ru_maxrss of the child itself (Linux: kB)
        proc.update(
            {"peak_rss_mb": ru.ru_maxrss / 1024.0, "user_s": ru.ru_utime, "sys_s": ru.ru_stime}
        )
    with open(out_path) as f:
        stdout = f.read()
    with open(err_path) as f:
        stderr = f.read()
    return p.returncode, stdout, stderr, proc


def tail(text, n=15):
    return "\n".join(text.strip().splitlines()[-n:])


def run_basilisk(python_exe, args, workdir, k):
    cmd = [python_exe, os.path.join(HERE, "basilisk_table1.py"), "--orbits", repr(args.orbits)]
    if args.gravity_gradient:
        cmd.append("--gravity-gradient")
    if args.basilisk_recorder_interval_s > 0:
        cmd += ["--recorder-interval-s", repr(args.basilisk_recorder_interval_s)]
    rc, out, err, proc = run_measured(cmd, workdir, f"basilisk{k}")
    if rc != 0:
        return {"ok": False, "error": f"basilisk_table1.py exited {rc}:\n{tail(err)}"}
    try:
        res = json.loads(out.strip().splitlines()[-1])
    except (ValueError, IndexError):
        return {"ok": False, "error": f"basilisk_table1.py printed no JSON:\n{tail(out)}\n{tail(err)}"}
    res["ok"] = True
    res["process"] = proc
    return res


def find_key(obj, key, path=""):
    """Depth-first search for `key` in nested dicts; returns (path, value) or None."""
    if isinstance(obj, dict):
        if key in obj:
            return (path + key, obj[key])
        for k, v in obj.items():
            hit = find_key(v, key, path + k + ".")
            if hit:
                return hit
    return None


def build_nadir(workdir):
    cargo = shutil.which("cargo")
    if cargo is None:
        return False, "cargo not found on PATH"
    log = os.path.join(workdir, "cargo_build.log")
    print("building nadir: cargo build --release (in %s) ..." % REPO, file=sys.stderr, flush=True)
    with open(log, "w") as f:
        rc = subprocess.run([cargo, "build", "--release"], cwd=REPO, stdout=f, stderr=subprocess.STDOUT).returncode
    if rc != 0:
        with open(log) as f:
            return False, f"cargo build --release failed (exit {rc}); last lines:\n{tail(f.read(), 25)}"
    return True, None


def run_nadir(nadir_bin, args, workdir, k):
    if not (os.path.isfile(nadir_bin) and os.access(nadir_bin, os.X_OK)):
        return {"ok": False, "error": f"nadir binary not found or not executable: {nadir_bin}"}
    out_dir = tempfile.mkdtemp(prefix=f"nadir_run{k}_", dir=workdir)
    cmd = [nadir_bin, "run", "--set", f"duration.orbits={args.orbits!r}", "--out", out_dir]
    if args.orbits * ORBIT_PERIOD_S < PAPER_STEADY_STATE_START_S:
        # the paper scenario's metric window starts at 40 000 s; nadir rejects a window that
        # starts after the end, so short benchmark runs take their metrics over the whole run
        cmd += ["--set", "output.steady_state_start_s=0"]
    if not args.nadir_full:
        # one simulation on one thread, as Basilisk: no twin run without orbit-rate
        # compensation (it runs on a second thread) and no figures/report after the loop
        cmd += ["--no-compare", "--no-figures"]
    cmd += args.nadir_arg
    rc, out, err, proc = run_measured(cmd, workdir, f"nadir{k}", cwd=REPO)
    res = {"command": cmd, "process": proc}
    if rc != 0:
        res.update(ok=False, error=f"`{' '.join(cmd)}` exited {rc}:\n{tail(err or out)}")
        return res
    summary_path = os.path.join(out_dir, "summary.json")
    if not os.path.isfile(summary_path):
        res.update(ok=False, error=f"nadir run finished but wrote no {summary_path}")
        return res
    try:
        with open(summary_path) as f:
            summary = json.load(f)
    except ValueError as e:
        res.update(ok=False, error=f"{summary_path} is not valid JSON: {e}")
        return res
    hit = find_key(summary, "wall_time_s")
    if hit is None:
        res.update(
            ok=False,
            error=f"{summary_path} has no `wall_time_s` field (top-level keys: {sorted(summary)[:20]})",
        )
        return res
    field, wall = hit
    if not isinstance(wall, (int, float)) or not wall > 0:
        res.update(ok=False, error=f"{summary_path}: {field} = {wall!r} is not a positive number")
        return res
    steps_hit = find_key(summary, "fsw_cycles") or find_key(summary, "steps")
    steps = steps_hit[1] if steps_hit and isinstance(steps_hit[1], int) else None
    res.update(
        ok=True,
        loop_wall_s=float(wall),
        wall_time_field=field,
        steps=steps,
        steps_source=f"summary.json {steps_hit[0]}" if steps is not None else "computed (orbits x 6080.929 s / 32.768 ms)",
        summary_path=summary_path,
    )
    if steps is None:
        res["steps"] = int(round(args.orbits * ORBIT_PERIOD_S * 1e9)) // STEP_NS + 1
    res["steps_per_s"] = res["steps"] / res["loop_wall_s"]
    return res


def best(runs, key):
    vals = [r[key] for r in runs if r.get("ok") and isinstance(r.get(key), (int, float))]
    return min(vals) if vals else None


def fmt(x, spec, unit=""):
    return "n/a" if x is None else format(x, spec) + unit


def main():
    ap = argparse.ArgumentParser(description="Basilisk vs nadir speed comparison (Table 1 scenario)")
    ap.add_argument("--orbits", type=float, default=1.0, help="simulated nodal orbits (default 1)")
    ap.add_argument("--repeat", type=int, default=3, help="runs of each tool; the minimum is reported (default 3)")
    ap.add_argument("--python", default=sys.executable, help="Python with bsk installed (default: this one)")
    ap.add_argument("--nadir-bin", default=os.path.join(REPO, "target", "release", "nadir"))
    ap.add_argument("--skip-build", action="store_true", help="do not run cargo build --release")
    ap.add_argument("--skip-nadir", action="store_true", help="Basilisk half only")
    ap.add_argument("--skip-basilisk", action="store_true", help="nadir half only")
    ap.add_argument("--gravity-gradient", action="store_true", help="Basilisk: add the gravity-gradient torque")
    ap.add_argument("--basilisk-recorder-interval-s", type=float, default=0.0,
                    help="Basilisk: one spacecraft-state recorder at this interval (default none)")
    ap.add_argument("--nadir-full", action="store_true",
                    help="nadir: keep the twin run and the figures (default: --no-compare --no-figures)")
    ap.add_argument("--nadir-arg", action="append", default=[],
                    help="extra argument for `nadir run` (repeatable), e.g. --nadir-arg=--quiet")
    ap.add_argument("--output", help="results file (default benchmarks/results/<UTC date>-<host>[-<N>orbits].json)")
    ap.add_argument("--keep-tmp", action="store_true", help="keep the temporary directory (logs, nadir outputs)")
    args = ap.parse_args()
    if not (0.0 < args.orbits <= 1000.0):
        ap.error(f"--orbits = {args.orbits}: allowed range (0, 1000]")
    if not (1 <= args.repeat <= 50):
        ap.error(f"--repeat = {args.repeat}: allowed range 1..50")

    started = dt.datetime.now(dt.timezone.utc)
    machine = machine_description(args.python)
    workdir = tempfile.mkdtemp(prefix="nadir_bench_")
    problems = []

    bsk_runs, nadir_runs = [], []
    if not args.skip_basilisk:
        for k in range(args.repeat):
            r = run_basilisk(args.python, args, workdir, k)
            bsk_runs.append(r)
            if r["ok"]:
                print(f"  basilisk run {k + 1}/{args.repeat}: loop {r['loop_wall_s']:.3f} s wall, "
                      f"{r['loop_cpu_s']:.3f} s CPU, {r['steps_per_s']:,.0f} steps/s, "
                      f"peak RSS {r['process']['peak_rss_mb']:.1f} MB", file=sys.stderr, flush=True)
            else:
                problems.append("Basilisk: " + r["error"])
                break

    nadir_build = {"skipped": args.skip_build or args.skip_nadir}
    if not args.skip_nadir:
        build_ok = True
        if not args.skip_build:
            t0 = time.perf_counter()
            build_ok, msg = build_nadir(workdir)
            nadir_build.update(ok=build_ok, wall_s=time.perf_counter() - t0)
            if not build_ok:
                problems.append("nadir: " + msg)
        if build_ok:
            for k in range(args.repeat):
                r = run_nadir(args.nadir_bin, args, workdir, k)
                nadir_runs.append(r)
                if r["ok"]:
                    print(f"  nadir run {k + 1}/{args.repeat}: loop {r['loop_wall_s']:.3f} s wall "
                          f"({r['wall_time_field']}), process {r['process']['wall_s']:.3f} s, "
                          f"peak RSS {fmt(r['process'].get('peak_rss_mb'), '.1f')} MB",
                          file=sys.stderr, flush=True)
                else:
                    problems.append("nadir: " + r["error"])
                    break

    # ---- headline numbers: minimum over repeats --------------------------------------------
    def proc_best(runs, key):
        vals = [r["process"][key] for r in runs if r.get("ok") and r["process"].get(key) is not None]
        return min(vals) if vals else None

    b_loop = best(bsk_runs, "loop_wall_s")
    b_cpu = best(bsk_runs, "loop_cpu_s")
    n_loop = best(nadir_runs, "loop_wall_s")
    steps = next((r["steps"] for r in bsk_runs if r.get("ok")), None) or next(
        (r["steps"] for r in nadir_runs if r.get("ok")), None)
    n_steps = next((r["steps"] for r in nadir_runs if r.get("ok")), None)
    b_steps = next((r["steps"] for r in bsk_runs if r.get("ok")), None)
    headline = {
        "orbits": args.orbits,
        "sim_time_s": args.orbits * ORBIT_PERIOD_S,
        "steps_basilisk": b_steps,
        "steps_nadir": n_steps,
        "basilisk_loop_wall_s": b_loop,
        "basilisk_loop_cpu_s": b_cpu,
        "basilisk_steps_per_s": (b_steps / b_loop) if b_loop else None,
        "basilisk_process_wall_s": proc_best(bsk_runs, "wall_s"),
        "basilisk_peak_rss_mb": proc_best(bsk_runs, "peak_rss_mb"),
        "nadir_loop_wall_s": n_loop,
        "nadir_steps_per_s": (n_steps / n_loop) if n_loop else None,
        "nadir_process_wall_s": proc_best(nadir_runs, "wall_s"),
        "nadir_process_cpu_s": None,
        "nadir_peak_rss_mb": proc_best(nadir_runs, "peak_rss_mb"),
        "ratio_loop_basilisk_over_nadir": (b_loop / n_loop) if (b_loop and n_loop) else None,
    }
    cpus = [(r["process"].get("user_s") or 0) + (r["process"].get("sys_s") or 0)
            for r in nadir_runs if r.get("ok") and r["process"].get("user_s") is not None]
    headline["nadir_process_cpu_s"] = min(cpus) if cpus else None
    bcpus = [(r["process"].get("user_s") or 0) + (r["process"].get("sys_s") or 0)
             for r in bsk_runs if r.get("ok") and r["process"].get("user_s") is not None]
    headline["basilisk_process_cpu_s"] = min(bcpus) if bcpus else None

    b_pcpu, n_pcpu = headline["basilisk_process_cpu_s"], headline["nadir_process_cpu_s"]
    # CPU-time view, robust to other load on the machine: Basilisk's loop CPU against nadir's
    # whole-process CPU (setup and output writing included, so it flatters Basilisk)
    headline["ratio_cpu_basilisk_loop_over_nadir_process"] = (b_cpu / n_pcpu) if (b_cpu and n_pcpu) else None
    headline["ratio_process_cpu_basilisk_over_nadir"] = (b_pcpu / n_pcpu) if (b_pcpu and n_pcpu) else None
    headline["basilisk_steps_per_cpu_s"] = (b_steps / b_cpu) if b_cpu else None

    results = {
        "schema": "nadir-benchmark-basilisk-compare/1",
        "started_utc": started.isoformat(timespec="seconds"),
        "finished_utc": dt.datetime.now(dt.timezone.utc).isoformat(timespec="seconds"),
        "machine": machine,
        "loadavg_at_end": list(os.getloadavg()),
        "settings": {
            "orbits": args.orbits,
            "repeat": args.repeat,
            "step_s": STEP_NS / 1e9,
            "orbit_period_s": ORBIT_PERIOD_S,
            "basilisk_gravity_gradient": args.gravity_gradient,
            "basilisk_recorder_interval_s": args.basilisk_recorder_interval_s,
            "nadir_full": args.nadir_full,
            "nadir_extra_args": args.nadir_arg,
            "headline_statistic": "minimum over repeats",
        },
        "headline": headline,
        "basilisk_runs": bsk_runs,
        "nadir_build": nadir_build,
        "nadir_runs": nadir_runs,
        "problems": problems,
    }
    suffix = "" if args.orbits == 1.0 else f"-{args.orbits:g}orbits"
    out_path = args.output or os.path.join(
        HERE, "results", f"{started.strftime('%Y-%m-%d')}-{machine['host']}{suffix}.json")
    os.makedirs(os.path.dirname(os.path.abspath(out_path)), exist_ok=True)
    with open(out_path, "w") as f:
        json.dump(results, f, indent=2)
        f.write("\n")

    # ---- table ---------------------------------------------------------------------------
    h = headline
    print()
    print(f"Table 1 scenario, {args.orbits:g} orbit(s) = {h['sim_time_s']:.1f} s simulated, "
          f"{fmt(steps, 'd')} steps of 32.768 ms; best of {args.repeat}")
    print(f"Basilisk gravity gradient: {'on' if args.gravity_gradient else 'off'}; "
          f"nadir: {'full run (twin + figures)' if args.nadir_full else '--no-compare --no-figures'}")
    print(f"machine: {machine['cpu_model']}, {machine['nproc']} cores, load avg at start "
          f"{machine['loadavg_at_start'][0]:.2f}; {machine['rustc']}; Python {machine['python']}; bsk {machine['bsk']}")
    print()
    rows = [
        ("", "Basilisk", "nadir"),
        ("loop wall time (s)", fmt(b_loop, ".3f"), fmt(n_loop, ".3f")),
        ("loop CPU time (s)", fmt(b_cpu, ".3f"), "n/a"),
        ("steps/s (loop wall)", fmt(h["basilisk_steps_per_s"], ",.0f"), fmt(h["nadir_steps_per_s"], ",.0f")),
        ("steps/s (loop CPU)", fmt(h["basilisk_steps_per_cpu_s"], ",.0f"), "n/a"),
        ("process wall time (s)", fmt(h["basilisk_process_wall_s"], ".3f"), fmt(h["nadir_process_wall_s"], ".3f")),
        ("process CPU user+sys (s)", fmt(h["basilisk_process_cpu_s"], ".3f"), fmt(h["nadir_process_cpu_s"], ".3f")),
        ("peak RSS (MB)", fmt(h["basilisk_peak_rss_mb"], ".1f"), fmt(h["nadir_peak_rss_mb"], ".1f")),
    ]
    w0 = len("ratio Basilisk loop CPU / nadir process CPU")
    for r in rows:
        print(f"  {r[0]:<{w0}}  {r[1]:>12}  {r[2]:>12}")
    print(f"  {'ratio Basilisk/nadir, loop wall time':<{w0}}  {fmt(h['ratio_loop_basilisk_over_nadir'], '.1f'):>12}")
    print(f"  {'ratio Basilisk loop CPU / nadir process CPU':<{w0}}  "
          f"{fmt(h['ratio_cpu_basilisk_loop_over_nadir_process'], '.1f'):>12}")
    print(f"  {'ratio process CPU, Basilisk/nadir':<{w0}}  {fmt(h['ratio_process_cpu_basilisk_over_nadir'], '.1f'):>12}")
    print()
    for p in problems:
        print("PROBLEM: " + p)
    print(f"results: {out_path}")
    if args.keep_tmp or problems:
        print(f"logs and nadir outputs kept in {workdir}")
    else:
        shutil.rmtree(workdir, ignore_errors=True)
    # 0: every requested half measured; 2: only one of them; 1: nothing measured
    if not (b_loop or n_loop):
        return 1
    return 2 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
