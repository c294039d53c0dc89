"""pytest suite of the Python package: the package gives the CLI's results
(oracle: the files `nadir run` / `nadir mc` write through the same library,
and the `nadir` binary when NADIR_BIN names it), its errors carry the CLI's
messages, the GIL is released during a run, and a sharded campaign merges to
the unsharded one."""

import json
import os
import subprocess
import threading
import time

import numpy as np
import pandas as pd
import pytest

import nadir

SHORT = {
    "duration.orbits": 0.4,
    "output.steady_state_start_s": 1500,
    "control.filter_in_loop_after_s": 1200,
}
REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..", ".."))


def without_timing(summary):
    """The summary without what depends on the machine: `timing` and every `wall_time_s`."""
    def strip(v):
        if isinstance(v, dict):
            return {k: strip(x) for k, x in v.items() if k not in ("wall_time_s", "timing")}
        if isinstance(v, list):
            return [strip(x) for x in v]
        return v
    return strip(json.loads(json.dumps(summary)))


def test_run_returns_summary_and_dataframes_equal_to_the_written_files(tmp_path):
    r = nadir.run(overrides=SHORT, seed=3)
    assert r.summary["seed"] == 3
    assert len(r.summary["claims"]) == 14
    ts = r.timeseries
    assert isinstance(ts, pd.DataFrame) and len(ts) > 100
    assert ts["t_s"].is_monotonic_increasing
    assert "wheel_h_s_nms" not in ts  # a column not written with three wheels
    assert set(r.events["event"]).issuperset({"mode_change"})
    w = nadir.run(overrides=SHORT, seed=3, out=tmp_path / "o", figures=False)
    assert without_timing(w.summary) == without_timing(r.summary)
    csv = pd.read_csv(tmp_path / "o" / "timeseries.csv")
    assert list(csv.columns) == list(ts.columns)
    # Shortest round-trip decimals: the CSV's values are the buffer's bits.
    np.testing.assert_array_equal(csv.to_numpy(dtype=float), ts.to_numpy(dtype=float))
    ev = pd.read_csv(tmp_path / "o" / "events.csv")
    assert len(ev) == len(r.events)


def test_scenario_dicts_round_trip():
    d = nadir.scenario.default()
    assert d["orbit"]["inclination_deg"] > 90 and "filter" in d
    a = nadir.run(d, SHORT)
    b = nadir.run(None, SHORT)
    assert without_timing(a.summary)["metrics"] == without_timing(b.summary)["metrics"]
    loaded = nadir.scenario.load(os.path.join(REPO, "scenarios", "sps_outage.toml"), {"seed": 5})
    assert loaded["seed"] == 5 and loaded["sps"] != d["sps"]
    assert "[orbit]" in nadir.scenario.paper_toml()


def test_errors_name_the_key_and_match_the_cli():
    with pytest.raises(nadir.InputError) as e:
        nadir.run(overrides={"orbit.eccentricity": 2.0})
    msg = str(e.value)
    assert "orbit.eccentricity" in msg and isinstance(e.value, ValueError)
    assert isinstance(e.value, nadir.NadirError)
    with pytest.raises(nadir.InputError, match="nope.toml"):
        nadir.run("nope.toml")
    with pytest.raises(nadir.InputError, match="runs"):
        nadir.mc(runs=0)
    with pytest.raises(nadir.InputError, match="--shard"):
        nadir.mc(runs=2, shard=(1, 3), out="unused-shard-folder")  # N > runs: nadir's own check
    assert not os.path.exists("unused-shard-folder")
    binary = os.environ.get("NADIR_BIN")
    if binary:
        p = subprocess.run([binary, "run", "--set", "orbit.eccentricity=2.0", "--out", "x"],
                           capture_output=True, text=True)
        assert p.returncode == 2
        assert p.stderr.strip() == f"error: {msg}"


def test_the_gil_is_released_while_a_run_goes():
    done = threading.Event()
    ticks = 0

    def work():
        nadir.run(overrides={**SHORT, "duration.orbits": 1.0}, compare=False)
        done.set()

    t = threading.Thread(target=work)
    t.start()
    t0 = time.perf_counter()
    while not done.is_set():
        ticks += 1
        time.sleep(0.001)
    t.join()
    elapsed = time.perf_counter() - t0
    # The main thread kept running during the run: at least one tick per 5 ms.
    assert ticks > elapsed / 0.005 * 0.5, (ticks, elapsed)


def test_mc_in_memory_equals_the_written_campaign_and_shards_merge(tmp_path):
    a = nadir.mc(overrides=SHORT, runs=4, jobs=2, seed_base=10)
    b = nadir.mc(overrides=SHORT, runs=4, jobs=1, seed_base=10, out=tmp_path / "whole")
    assert without_timing(a) == without_timing(b)
    for k in range(2):
        s = nadir.mc(overrides=SHORT, runs=4, seed_base=10, shard=(k, 2), out=tmp_path / f"s{k}")
        assert s["runs"] == [2 * k, 2 * k + 2]
    m = nadir.merge([tmp_path / "s0", tmp_path / "s1"], tmp_path / "merged")
    notes = m.pop("merge_notes")
    assert notes == []
    assert without_timing(m) == without_timing(b)
    with pytest.raises(nadir.InputError, match="missing"):
        nadir.merge([tmp_path / "s0"], tmp_path / "m2")


def test_budget_returns_the_budget_json(tmp_path):
    b = nadir.budget(os.path.join(REPO, "scenarios", "realistic.toml"),
                     {"duration.orbits": 0.4, "output.steady_state_start_s": 1500,
                      "control.filter_in_loop_after_s": 1200}, runs=2, jobs=2)
    assert b["runs"] == 2
    assert any(r["variant"] == "all_sources" for r in b["rows"])


def test_ctrl_c_stops_a_campaign_which_resumes(tmp_path):
    import signal
    over = {"duration.orbits": 2.0}
    threading.Timer(0.3, lambda: os.kill(os.getpid(), signal.SIGINT)).start()
    t = time.perf_counter()
    with pytest.raises(KeyboardInterrupt):
        nadir.mc(overrides=over, runs=40, jobs=2, out=tmp_path / "c")
    assert time.perf_counter() - t < 5.0
    assert not (tmp_path / "c" / "mc_summary.json").exists()
    done = sum(1 for _ in open(tmp_path / "c" / "mc_records.jsonl")) - 1
    assert 0 <= done < 40
    resumed = nadir.mc(overrides=over, runs=40, jobs=2, out=tmp_path / "c", resume=True)
    whole = nadir.mc(overrides=over, runs=40, jobs=2)
    assert without_timing(resumed) == without_timing(whole)


def test_numpy_values_and_loose_arguments():
    S = {"duration.orbits": np.float64(0.3), "output.steady_state_start_s": np.int64(1200),
         "control.filter_in_loop_after_s": 1000, "control.orbit_rate_compensation": np.bool_(True)}
    r = nadir.run(None, S, seed=np.int64(5), compare=False)
    assert r.summary["seed"] == 5 and list(r.events.columns) == ["t_s", "event", "value"]
    assert nadir.mc(None, S, runs=np.int64(2))["runs"] == 2
    for bad in [(1.7, 2), (0, 2, 5), "0/2", (-1, 2), (2, 2)]:
        with pytest.raises(nadir.InputError, match="shard"):
            nadir.mc(None, S, runs=2, shard=bad, out="unused")
    with pytest.raises(nadir.InputError, match="no folders"):
        nadir.merge([], "unused")
    with pytest.raises(nadir.InputError, match="holds no campaign records"):
        nadir.merge("not-a-folder", "unused")  # one path, not a list of characters
    assert not os.path.exists("unused")


def test_a_result_read_from_a_folder_has_the_in_memory_columns_and_dtypes(tmp_path):
    a = nadir.run(overrides=SHORT, compare=False)
    b = nadir.run(overrides=SHORT, compare=False, out=tmp_path / "o", figures=False)
    assert list(b.events.columns) == list(a.events.columns)
    assert (b.timeseries.dtypes == a.timeseries.dtypes).all()
    pd.testing.assert_frame_equal(a.timeseries, b.timeseries)
