# Type stubs of the compiled extension `emsc._native` (python/src/lib.rs).
# The public API is `emsc` (emsc/__init__.py); these are its building blocks.
from typing import Any, List, Optional, Tuple

class EmscError(Exception): ...

def version() -> str: ...
def run(
    vehicle: str,
    cycle: str,
    *,
    strategy: Optional[str] = None,
    soc0: Optional[float] = None,
    dt: float = 0.1,
    road_load: Optional[str] = None,
    trace: bool = False,
    cs_correction: bool = False,
) -> Tuple[str, Optional[dict[str, Any]], List[str]]: ...
def check(
    strategy: str, *, vehicle: Optional[str] = None, dt: float = 0.1, pedantic: bool = False
) -> Tuple[str, List[str], List[str]]: ...
def compile(strategy: str, *, vehicle: Optional[str] = None, dt: float = 0.1) -> Tuple[str, List[str]]: ...
def merge_shards(out: str, shards: List[str]) -> int: ...
def gap(
    vehicle: str,
    columns: str,
    base: List[str],
    target: List[str],
    *,
    holdout: List[str] = ...,
    strategy: Optional[str] = None,
    effects: str = "all",
    known_input: bool = False,
    measured_split: bool = False,
    dt: Optional[float] = None,
) -> Tuple[str, List[str]]: ...
def identify(
    strategy: str,
    vehicle: str,
    columns: str,
    runs: List[str],
    *,
    holdout: List[str] = ...,
    held_out_windows: List[str] = ...,
    dt: Optional[float] = None,
) -> Tuple[str, str, List[str]]: ...

class Sweep:
    def __init__(self, spec: str) -> None: ...
    @property
    def notes(self) -> List[str]: ...
    @property
    def fingerprint(self) -> str: ...
    def __len__(self) -> int: ...
    def run_case(self, i: int) -> str: ...
    def run(
        self, out: str, *, jobs: Optional[int] = None, shard: Tuple[int, int] = (1, 1), progress: bool = False
    ) -> Tuple[int, List[str]]: ...
    def write(self, out: str, lines: List[str]) -> int: ...
