"""Type stubs of the native module (crates/python/src/lib.rs). Use the
functions of the ``nadir`` package; these are its wiring."""

from typing import List, Optional, Tuple

__version__: str

class NadirError(Exception):
    """Every error nadir raises."""

Layers = List[Tuple[str, str]]

def paper_toml() -> str: ...
def effective_scenario_json(layers: Layers, overrides: List[str]) -> str: ...
def run(
    layers: Layers, overrides: List[str], compare: bool = True, yes: bool = False
) -> Tuple[str, bytearray, int, List[str], List[bool], Tuple[List[float], List[str], List[float]], float]: ...
def run_to_folder(
    layers: Layers,
    overrides: List[str],
    out: str,
    compare: bool = True,
    figures: bool = True,
    parquet: bool = False,
    force: bool = False,
    yes: bool = False,
) -> Tuple[str, str, List[str]]: ...
def mc(
    layers: Layers,
    overrides: List[str],
    runs: int = 20,
    jobs: Optional[int] = None,
    seed_base: Optional[int] = None,
    compare: bool = False,
    out: Optional[str] = None,
    resume: bool = False,
    shard: Optional[Tuple[int, int]] = None,
    force: bool = False,
    yes: bool = False,
) -> str: ...
def merge(dirs: List[str], out: str, force: bool = False) -> Tuple[str, List[str]]: ...
def budget(
    layers: Layers,
    overrides: List[str],
    runs: int = 20,
    headline_runs: Optional[int] = None,
    jobs: Optional[int] = None,
    seed_base: Optional[int] = None,
    out: Optional[str] = None,
    force: bool = False,
    yes: bool = False,
) -> str: ...
