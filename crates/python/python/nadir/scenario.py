"""Scenarios as plain dicts: the paper's built-in scenario, or a file's
effective scenario (merged over the paper's defaults, checked as the CLI
checks it). Keys, units and ranges: ``docs/model.md`` §2.1 of the repository
and ``nadir scenario show``."""

from __future__ import annotations

import json
import math
import numbers
import os
from typing import Any, List, Mapping, Optional, Tuple, Union

from . import _nadir

PathLike = Union[str, "os.PathLike[str]"]


def default() -> dict:
    """The paper's scenario (Table 1 of the paper), as a dict."""
    return json.loads(_nadir.effective_scenario_json([], []))


def load(path: Union[PathLike, List[PathLike]], overrides: Optional[Mapping[str, Any]] = None) -> dict:
    """The effective scenario of a file (or of several, merged in order) with
    ``overrides``, as a dict: every key, the defaults filled in."""
    return json.loads(_nadir.effective_scenario_json(_layers(path), _overrides(overrides, None)))


def paper_toml() -> str:
    """The built-in paper scenario as TOML text (``scenarios/paper.toml``)."""
    return _nadir.paper_toml()


def _layers(scenario: Any) -> List[Tuple[str, str]]:
    """Scenario layers for the native module: ``("path", file)`` or ``("json", dict)``."""
    if scenario is None:
        return []
    if isinstance(scenario, (list, tuple)):
        out: List[Tuple[str, str]] = []
        for s in scenario:
            out.extend(_layers(s))
        return out
    if isinstance(scenario, Mapping):
        return [("json", json.dumps(scenario, allow_nan=False))]
    return [("path", os.fspath(scenario))]


def _plain(v: Any) -> Any:
    """numpy scalars and arrays as Python values (``np.float64`` → float,
    ``np.bool_`` → bool, an array → a list)."""
    if hasattr(v, "tolist") and not isinstance(v, (str, bytes)):
        return v.tolist()
    return v


def _value(key: str, v: Any) -> str:
    """A Python value as the TOML literal of ``--set KEY=VALUE``."""
    v = _plain(v)
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, numbers.Integral):
        return str(int(v))
    if isinstance(v, numbers.Real):
        v = float(v)
        if not math.isfinite(v):
            from . import InputError
            raise InputError(f"scenario key `{key}` = {v!r} is not a finite number")
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_value(key, x) for x in v) + "]"
    from . import InputError
    raise InputError(f"scenario key `{key}` = {v!r}: a bool, number, string or list is expected")


def _overrides(overrides: Optional[Mapping[str, Any]], seed: Optional[int]) -> List[str]:
    """``KEY=VALUE`` strings, the CLI's ``--set``."""
    sets = [f"{k}={_value(k, v)}" for k, v in (overrides or {}).items()]
    if seed is not None:
        sets.append(f"seed={_value('seed', seed)}")
    return sets
