"""nadir — a gyro-based attitude reference with horizon-sensor updates, from Python.

The same simulator and flight software as the ``nadir`` command line (one
implementation, in Rust): the truth world (orbit, Earth, Sun, rigid body and
wheels, sensors) and the flight software (gyro processing, the orbit frame
from GNSS, the Kalman filter, the pointing controller) in closed loop.

>>> import nadir
>>> r = nadir.run()                      # the paper's 15-orbit scenario
>>> r.summary["claims"][0]["claim"]      # summary.json as a dict
>>> r.timeseries                         # pandas DataFrame, one row per output tick

Scenarios are given as ``None`` (the paper's, built in), a path, a list of
paths (merged in order, as the CLI's several files), or a dict such as
``nadir.scenario.default()`` returns; ``overrides`` are dotted keys, the CLI's
``--set``: ``{"duration.orbits": 2, "control.filter_in_loop_after_s": 3000}``.

Every error is a :class:`NadirError` carrying the CLI's message:
:class:`InputError` (also a ``ValueError``: the CLI's exit status 2) for a bad
key, option or output folder; :class:`RunFailed` (a ``RuntimeError``: exit 1).
Ctrl-C stops a run as SIGINT stops the CLI's (nothing half-written; a Monte
Carlo keeps its finished runs' records for ``resume=True``) and raises
``KeyboardInterrupt``. The GIL is released while a run goes, so threads (and
Dask's threaded workers) run in parallel.
"""

from __future__ import annotations

import json
import numbers
import os
from typing import Any, Iterable, Mapping, Optional, Sequence, Tuple, Union

from . import _nadir
from ._nadir import NadirError

__version__: str = _nadir.__version__

ScenarioLike = Union[None, str, "os.PathLike[str]", Mapping[str, Any], Sequence[Union[str, "os.PathLike[str]", Mapping[str, Any]]]]


class InputError(NadirError, ValueError):
    """Bad input: a scenario key, an option or an output folder (the CLI exits 2)."""


class RunFailed(NadirError, RuntimeError):
    """A run or writing its outputs failed (the CLI exits 1)."""


class Cancelled(NadirError, KeyboardInterrupt):
    """A run stopped without a Python exception pending (Ctrl-C raises
    ``KeyboardInterrupt`` itself); a Monte Carlo keeps its finished runs' records."""


from . import scenario  # noqa: E402  (needs the exceptions above)
from .scenario import _layers, _overrides  # noqa: E402


class Result:
    """One run: ``summary`` (``summary.json`` as a dict), ``timeseries`` (a
    pandas DataFrame: one row per output tick, the columns of
    ``timeseries.csv`` with their units in their names), ``events`` (a
    DataFrame of ``t_s``, ``event``, ``value``, as ``events.csv``), ``wall_time_s`` (the
    simulation loop's wall time) and, for a run written to a folder,
    ``out_dir``."""

    def __init__(self, summary: dict, timeseries: Any = None, events: Any = None,
                 wall_time_s: float = float("nan"), out_dir: Optional[str] = None,
                 notes: Sequence[str] = ()):
        self.summary = summary
        self._timeseries = timeseries
        self._events = events
        self.wall_time_s = wall_time_s
        self.out_dir = out_dir
        self.notes = list(notes)

    @property
    def timeseries(self):
        """The time series as a pandas DataFrame (read from the folder's
        ``timeseries.csv`` or ``.parquet`` for a run written to a folder)."""
        if self._timeseries is None and self.out_dir is not None:
            import pandas as pd
            csv = os.path.join(self.out_dir, "timeseries.csv")
            ts = (pd.read_csv(csv) if os.path.exists(csv)
                  else pd.read_parquet(os.path.join(self.out_dir, "timeseries.parquet")))
            self._timeseries = _dtypes(ts)
        return self._timeseries

    @property
    def events(self):
        """The events as a pandas DataFrame: ``t_s``, ``event`` (categorical), ``value``
        (the columns of ``events.csv``)."""
        if self._events is None and self.out_dir is not None:
            import pandas as pd
            ev = pd.read_csv(os.path.join(self.out_dir, "events.csv"))
            ev["event"] = pd.Categorical(ev["event"])
            ev["value"] = ev["value"].astype("float64")
            self._events = ev
        return self._events

    @property
    def claims(self) -> list:
        """The claims table (``summary["claims"]``)."""
        return self.summary["claims"]

    def __repr__(self) -> str:
        ok = sum(1 for c in self.claims if c.get("evaluated") and c.get("pass"))
        n = sum(1 for c in self.claims if c.get("evaluated"))
        rows = "" if self._timeseries is None else f", {len(self._timeseries)} rows"
        return f"<nadir.Result: {ok}/{n} evaluated claims pass{rows}>"


def _frames(buf, n_rows: int, names: Sequence[str], written: Sequence[bool], events):
    """The native buffers as DataFrames: the rows are viewed, not copied
    row by row (one ndarray over the buffer, one column selection)."""
    import numpy as np
    import pandas as pd
    arr = np.frombuffer(buf, dtype=np.float64).reshape(n_rows, len(names))
    keep = [i for i, w in enumerate(written) if w]
    cols = [names[i] for i in keep]
    data = arr if len(keep) == len(names) else arr[:, keep]
    ts = _dtypes(pd.DataFrame(data, columns=cols, copy=False))
    t, kind, value = events
    ev = pd.DataFrame({"t_s": np.asarray(t, dtype=np.float64),
                       "event": pd.Categorical(kind),
                       "value": np.asarray(value, dtype=np.float64)})
    return ts, ev


def _dtypes(ts):
    """One set of dtypes whatever the source: float64, and int8 for the
    integer columns ``mode`` and ``eclipse``."""
    import numpy as np
    for c in ts.columns:
        want = np.int8 if c in ("mode", "eclipse") else np.float64
        if ts[c].dtype != want:
            ts[c] = ts[c].astype(want)
    return ts


def run(scenario: ScenarioLike = None, overrides: Optional[Mapping[str, Any]] = None,
        seed: Optional[int] = None, *, compare: bool = True, out: Union[None, str, "os.PathLike[str]"] = None,
        figures: bool = True, parquet: bool = False, force: bool = False, yes: bool = False) -> Result:
    """Run a scenario (default: the paper's) and return its :class:`Result`.

    ``compare`` also makes the run without orbit-rate compensation (the
    degradation claim), as ``nadir run`` does. Without ``out`` nothing is
    written: the time series and events are kept in memory. With ``out`` the
    CLI's outputs are written there (``summary.json``, ``timeseries.csv`` or
    ``.parquet``, ``events.csv``, ``figures/``, ``report.html``) under the same
    folder rules. ``seed`` is ``overrides["seed"]``. ``yes`` runs a scenario
    whose cost estimate is over the guard (10 min, 4 GB, 10 GB on disk).
    """
    layers = _layers(scenario)
    sets = _overrides(overrides, seed)
    if out is not None:
        summary, out_dir, notes = _nadir.run_to_folder(
            layers, sets, os.fspath(out), compare=compare, figures=figures,
            parquet=parquet, force=force, yes=yes)
        return Result(json.loads(summary), out_dir=out_dir, notes=notes)
    summary, buf, n, names, written, events, wall = _nadir.run(layers, sets, compare=compare, yes=yes)
    ts, ev = _frames(buf, n, names, written, events)
    return Result(json.loads(summary), ts, ev, wall)


def mc(scenario: ScenarioLike = None, overrides: Optional[Mapping[str, Any]] = None, *,
       runs: int = 20, jobs: Optional[int] = None, seed_base: Optional[int] = None,
       compare: bool = False, out: Union[None, str, "os.PathLike[str]"] = None,
       resume: bool = False, shard: Optional[Sequence[int]] = None, force: bool = False,
       yes: bool = False) -> dict:
    """A Monte Carlo over seeds (``nadir mc``): run ``i`` uses seed
    ``seed_base + i`` (default: the scenario's seed) and the scenario's
    ``[dispersions]``. Returns ``mc_summary.json`` as a dict.

    With ``out`` the campaign is written there (``mc_summary.json``,
    ``mc_runs.csv``, the per-run records ``mc_records.jsonl``) and may be
    continued with ``resume=True``. ``shard=(K, N)`` runs only shard K of N
    (K = 0 .. N-1) into ``out`` and returns the shard's report; combine the
    shards with :func:`merge`. Without ``out`` the campaign runs in memory.
    """
    sh = _shard(shard)
    text = _nadir.mc(_layers(scenario), _overrides(overrides, None), runs=_count("runs", runs),
                     jobs=None if jobs is None else _count("jobs", jobs),
                     seed_base=None if seed_base is None else _count("seed_base", seed_base, 0),
                     compare=compare, out=None if out is None else os.fspath(out),
                     resume=resume, shard=sh, force=force, yes=yes)
    return json.loads(text)


def merge(dirs: Iterable[Union[str, "os.PathLike[str]"]], out: Union[str, "os.PathLike[str]"], *,
          force: bool = False) -> dict:
    """Merge the shards of one campaign (``nadir merge``): writes
    ``mc_summary.json`` and ``mc_runs.csv`` into ``out`` — the unsharded
    campaign's, apart from the timing fields — and returns the summary.
    Duplicate, missing and foreign runs raise :class:`InputError` naming them."""
    if isinstance(dirs, (str, bytes, os.PathLike)):
        dirs = [dirs]
    text, notes = _nadir.merge([os.fspath(d) for d in dirs], os.fspath(out), force=force)
    s = json.loads(text)
    s["merge_notes"] = notes
    return s


def budget(scenario: ScenarioLike = None, overrides: Optional[Mapping[str, Any]] = None, *,
           runs: int = 20, headline_runs: Optional[int] = None, jobs: Optional[int] = None,
           seed_base: Optional[int] = None, out: Union[None, str, "os.PathLike[str]"] = None,
           force: bool = False, yes: bool = False) -> dict:
    """The pointing error budget (``nadir budget``): every source group at
    nominal, one variant per group, all sources; returns ``budget.json`` as a
    dict (with ``out``, also writes ``budget.csv``, the figure and
    ``report.html`` there)."""
    text = _nadir.budget(_layers(scenario), _overrides(overrides, None), runs=_count("runs", runs),
                         headline_runs=None if headline_runs is None else _count("headline_runs", headline_runs),
                         jobs=None if jobs is None else _count("jobs", jobs),
                         seed_base=None if seed_base is None else _count("seed_base", seed_base, 0),
                         out=None if out is None else os.fspath(out), force=force, yes=yes)
    return json.loads(text)


def _count(name: str, v: Any, lo: int = 1) -> int:
    """An integer option ≥ ``lo`` (numpy integers too), or InputError naming it;
    the upper bounds are checked by nadir itself."""
    v = getattr(v, "tolist", lambda: v)() if not isinstance(v, (str, bytes)) else v
    if isinstance(v, bool) or not isinstance(v, numbers.Integral) or v < lo:
        raise InputError(f"option `{name}` = {v!r} is out of range (allowed: an integer ≥ {lo})")
    return int(v)


def _shard(shard: Any) -> Optional[Tuple[int, int]]:
    """``(K, N)`` with 0 ≤ K < N, or InputError naming ``shard``."""
    if shard is None:
        return None
    bad = InputError(f"option `shard` = {shard!r} is out of range (allowed: a pair (K, N) of integers "
                     "with N ≥ 1 and K in 0 ..= N-1)")
    if isinstance(shard, (str, bytes)) or not isinstance(shard, Sequence) or len(shard) != 2:
        raise bad
    try:
        k, n = (_count("shard", x, 0) for x in shard)
    except InputError:
        raise bad from None
    if n < 1 or k >= n:
        raise bad
    return k, n


__all__ = ["run", "mc", "merge", "budget", "scenario", "Result", "NadirError", "InputError",
           "RunFailed", "Cancelled", "__version__"]
