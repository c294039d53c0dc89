#!/usr/bin/env python3
"""The fault matrix: every scenario of scenarios/faults/ flown over the paper's
scenario with the flight software's FDIR (its defaults), one row per fault.

    python3 tools/fault_matrix.py --nadir target/release/nadir [--out fault-matrix] [--orbits N] [--set KEY=VALUE]...

Per fault, from the run's summary.json, events.csv and timeseries.csv (10 s rows):
- onset: the fault's time in the scenario ([faults.*].t_s, the first SPS outage),
  or 0 for an intrusion (the epoch is chosen so that the Sun or Moon crosses the
  strip from the start);
- detected: the FDIR alarms first raised at or after the onset, and the time to
  the first one;
- worst pointing: max |roll|, |pitch|, |yaw| of the true attitude w.r.t. the
  true orbit frame from the onset to the end of the fault window (the run's end
  when the fault persists), deg;
- recovered: the time after the onset from which the knowledge error stays below
  the paper's 0.02° on every axis for the rest of the run ("never" otherwise);
- isolated: the heads FDIR isolated (es_head<k>_isolated) and the wheels declared failed
  (summary.json fdir.wheels_failed) after the onset, against what the fault is (the failed
  head or wheel of the scenario; head 1 for the Sun and Moon in the conical sensor's scan);
- roll/pitch recovered: the same as recovered on roll and pitch only (yaw is unobserved when
  the sun sensor never sees the Sun);
- final: the steady-state p99.73 of the knowledge error, r / p / y, deg.
Writes fault_matrix.md and fault_matrix.json into --out. Standard library only
(csv, json), so it runs without a virtual environment.
"""

import argparse
import csv
import glob
import json
import os
import subprocess
import sys
import tomllib

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def fault_window(scn):
    """(onset_s, end_s or None) of the scenario's fault."""
    f = scn.get("faults", {})
    for key in ("es_head_failed", "wheel_failed", "gyro_channel_failed"):
        if key in f:
            return float(f[key]["t_s"]), None
    if "dss_absent" in f:
        t = float(f["dss_absent"]["t_s"])
        return t, t + float(f["dss_absent"]["duration_s"])
    outages = scn.get("sps", {}).get("outages_s", [])
    if outages:
        return float(outages[0][0]), float(outages[0][1])
    if "fault_injection" in scn and "seu_at_s" in scn["fault_injection"]:
        return float(scn["fault_injection"]["seu_at_s"]), None
    return 0.0, None


# The conical intrusion scenarios put the body in head 1's strip (their comments).
EXPECTED = {"es_sun_intrusion": ["head 1"], "es_moon_intrusion": ["head 1"]}


def expected_isolation(name, scn):
    f = scn.get("faults", {})
    if "es_head_failed" in f:
        return [f"head {f['es_head_failed'].get('head', 1)}"]
    if "wheel_failed" in f:
        return [f"wheel {f['wheel_failed']['wheel']}"]
    if "gyro_channel_failed" in f:
        return [f"gyro channel {f['gyro_channel_failed']['channel']}"]
    return EXPECTED.get(name, [])


def series(path):
    with open(path) as fh:
        rows = list(csv.DictReader(fh))
    return rows


def row_of(name, toml_path, out, nadir, orbits, sets=()):
    with open(toml_path, "rb") as fh:
        scn = tomllib.load(fh)
    onset, end = fault_window(scn)
    d = os.path.abspath(os.path.join(out, name))
    # Paths relative to the repository, as a user types them (and as the messages then say).
    cmd = [os.path.abspath(nadir), "run", "scenarios/paper.toml", os.path.relpath(toml_path, REPO), "--out", d,
           "--yes", "--no-figures", "--force"]
    if orbits:
        cmd += ["--set", f"duration.orbits={orbits}"]
    for kv in sets:
        cmd += ["--set", kv]
    p = subprocess.run(cmd, capture_output=True, text=True, cwd=REPO)
    if p.returncode != 0:
        return {"fault": name, "refused": p.stderr.strip().splitlines()[-1]}
    s = json.load(open(os.path.join(d, "summary.json")))
    alarms = [a for a in s["fdir"]["alarms"] if a["first_t_s"] is not None]
    # A gyro channel isolation is a detection too (the six-channel parity test).
    gyro = s["fdir"].get("gyro") or {}
    alarms += [{"first_t_s": g["t_s"], "name": f"gyro_channel{g['channel']}_isolated"}
               for g in gyro.get("isolated", [])]
    after = sorted((a["first_t_s"], a["name"]) for a in alarms if a["first_t_s"] >= onset - 1e-9)
    before = sorted(a["name"] for a in alarms if a["first_t_s"] < onset - 1e-9)
    ts = series(os.path.join(d, "timeseries.csv"))
    t = [float(r["t_s"]) for r in ts]
    stop = end if end is not None else t[-1]
    during = [r for r, tt in zip(ts, t) if onset <= tt <= stop]
    worst = [max((abs(float(r[c])) for r in during), default=float("nan"))
             for c in ("roll_true_deg", "pitch_true_deg", "yaw_true_deg")]
    bad = [tt for r, tt in zip(ts, t) if tt >= onset and
           max(abs(float(r[c])) for c in ("roll_err_deg", "pitch_err_deg", "yaw_err_deg")) >= 0.02]
    recovered = None if (bad and bad[-1] >= t[-1]) else ((bad[-1] - onset + 10.0) if bad else 0.0)
    bad_rp = [tt for r, tt in zip(ts, t) if tt >= onset and
              max(abs(float(r[c])) for c in ("roll_err_deg", "pitch_err_deg")) >= 0.02]
    recovered_rp = None if (bad_rp and bad_rp[-1] >= t[-1]) else ((bad_rp[-1] - onset + 10.0) if bad_rp else 0.0)
    isolated = sorted({f"head {n[len('es_head')]}" for _, n in after if n.startswith("es_head")}
                      | {f"wheel {w['wheel']}" for w in s["fdir"].get("wheels_failed", []) if w["t_s"] >= onset}
                      | {f"gyro channel {g['channel']}" for g in gyro.get("isolated", []) if g["t_s"] >= onset})
    expected = expected_isolation(name, scn)
    modes = [(m["t_s"], m["to"]) for m in s["fdir"]["mode_transitions"]]
    return {
        "fault": name,
        "onset_s": onset,
        "end_s": end,
        "alarms_after_onset": [{"t_s": a, "name": n} for a, n in after],
        "alarms_before_onset": before,
        "time_to_detect_s": (after[0][0] - onset) if after else None,
        "worst_pointing_deg": worst,
        "recovered_after_s": recovered,
        "roll_pitch_recovered_after_s": recovered_rp,
        "isolated": isolated,
        "expected_isolation": expected,
        "isolation_correct": isolated == sorted(expected),
        "dss_updates": sum(1 for _ in open(os.path.join(d, "events.csv")) if ",dss_update," in _),
        "final_knowledge_p9973_deg": [s["metrics"]["estimation_error_deg"][a]["p9973_abs"]
                                      for a in ("roll_x", "pitch_y", "yaw_z")],
        "mode_transitions": modes,
        "filter_reinits": s["fdir"]["filter_reinits"],
        "active_alarms_at_end": s["fdir"]["active_alarms_at_end"],
        "es_gated": s["counters"].get("es_gated"),
    }


def fmt(x, d=4):
    return "—" if x is None else (f"{x:.{d}g}" if isinstance(x, float) else str(x))


def markdown(rows):
    out = ["| fault | onset s | FDIR alarms after onset (first, s after onset) | isolated (correct?) | "
           "worst pointing r/p/y deg | knowledge < 0.02° from (s after onset) | roll, pitch < 0.02° from | "
           "final knowledge p99.73 r/p/y deg | alarms active at end | DSS updates |",
           "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        if "refused" in r:
            out.append(f"| {r['fault']} | — | refused at input: {r['refused']} | — | — | — | — | — | — | — |")
            continue
        al = ", ".join(f"{a['name']} (+{a['t_s'] - r['onset_s']:.1f})" for a in r["alarms_after_onset"][:4]) or "none"
        w = " / ".join(fmt(x, 3) for x in r["worst_pointing_deg"])
        k = " / ".join(fmt(x, 3) for x in r["final_knowledge_p9973_deg"])
        rec = "never" if r["recovered_after_s"] is None else f"{r['recovered_after_s']:.0f}"
        rrp = "never" if r["roll_pitch_recovered_after_s"] is None else f"{r['roll_pitch_recovered_after_s']:.0f}"
        iso = ", ".join(r["isolated"]) or "none"
        iso += " (yes)" if r["isolation_correct"] else f" (no: expected {', '.join(r['expected_isolation']) or 'none'})"
        out.append(f"| {r['fault']} | {r['onset_s']:.0f} | {al} | {iso} | {w} | {rec} | {rrp} | {k} | "
                   f"{', '.join(r['active_alarms_at_end']) or 'none'} | {r['dss_updates']} |")
    return "\n".join(out) + "\n"


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--nadir", default=os.path.join(REPO, "target", "release", "nadir"))
    p.add_argument("--out", default="fault-matrix")
    p.add_argument("--orbits", type=float, default=None, help="shorten every run (CI)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="a scenario override for every run, e.g. fdir.reinit_on_divergence=true")
    a = p.parse_args()
    os.makedirs(a.out, exist_ok=True)
    rows = [row_of(os.path.basename(f)[:-5], f, a.out, a.nadir, a.orbits, a.set)
            for f in sorted(glob.glob(os.path.join(REPO, "scenarios", "faults", "*.toml")))]
    json.dump(rows, open(os.path.join(a.out, "fault_matrix.json"), "w"), indent=1)
    md = markdown(rows)
    open(os.path.join(a.out, "fault_matrix.md"), "w").write(md)
    print(md)
    return 0


if __name__ == "__main__":
    sys.exit(main())
