"""emsc from Python: the same calls the ``emsc`` command makes, on the same files.

Every function takes the paths the CLI takes (``str`` or ``os.PathLike``;
relative paths are relative to the working directory, a vehicle's strategy
relative to its vehicle file) and returns what the CLI prints with
``--format json``, parsed: the figures are the CLI's to the bit. Warnings
become :class:`EmscWarning`; errors raise :class:`EmscError` with emsc's
diagnostic text (file, line and column where it is about one).

The GIL is released while emsc reads, compiles and simulates, so Python
threads, ``concurrent.futures`` and Dask's threaded workers run cases in
parallel.
"""

from __future__ import annotations

import functools
import json
import os
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Dict, Iterable, List, Optional, Sequence, Tuple, Union

import numpy as np

from . import _native
from ._native import EmscError

__all__ = [
    "EmscError",
    "EmscWarning",
    "Run",
    "Sweep",
    "check",
    "compile",
    "run",
    "sweep",
    "merge_shards",
    "sweep_cases",
    "gap",
    "identify",
    "__version__",
]

__version__: str = _native.version()

PathLike = Union[str, "os.PathLike[str]"]


class EmscWarning(UserWarning):
    """A warning emsc gave (a lint, an implausible vehicle figure, an import note)."""


def _opt(p: Optional[PathLike]) -> Optional[str]:
    return None if p is None else os.fspath(p)


def _warn(texts: Iterable[str]) -> None:
    for t in texts:
        warnings.warn(t, EmscWarning, stacklevel=3)


@dataclass
class Run:
    """One run's result.

    ``summary`` is ``emsc run --format json``'s object (with ``checks``).
    ``trace`` (with ``trace=True``) maps each trace column, in the CSV's
    order (docs/outputs.md), to a NumPy array of one value per step;
    ``mode`` holds the modes' names. ``units`` gives each column's unit.
    """

    summary: Dict[str, Any]
    trace: Optional[Dict[str, np.ndarray]] = None
    units: Dict[str, str] = field(default_factory=dict)

    def to_pandas(self) -> "Any":
        """The trace as a pandas DataFrame (units in ``df.attrs["units"]``); needs pandas."""
        if self.trace is None:
            raise ValueError("this run has no trace: call emsc.run(..., trace=True)")
        try:
            import pandas as pd
        except ImportError as e:  # pragma: no cover - depends on the environment
            raise ImportError("Run.to_pandas needs pandas: pip install pandas") from e
        df = pd.DataFrame(self.trace)
        df["mode"] = pd.Categorical(df["mode"])
        df.attrs["units"] = dict(self.units)
        return df


def run(
    vehicle: PathLike,
    cycle: Union[str, PathLike],
    *,
    strategy: Optional[PathLike] = None,
    soc0: Optional[float] = None,
    dt: float = 0.1,
    road_load: Optional[str] = None,
    trace: bool = False,
    cs_correction: bool = False,
) -> Run:
    """Simulate ``vehicle`` over ``cycle`` (a bundled name such as ``"wltc3b"``, or a CSV / MDF4 file).

    As ``emsc run VEHICLE --cycle CYCLE [--strategy S] [--soc0 PCT] [--dt S] [--road-load nedc|wltp] [--cs-correction]``.
    ``soc0`` is the initial displayed SOC in %. With ``trace=True`` the
    per-step trace comes back as NumPy arrays (memory grows with the run;
    without it the run keeps O(1) state). With ``cs_correction=True`` the
    summary also holds ``cs_correction``: the charge-sustaining CO2 at zero
    battery balance by the series method (docs/wltp.md).
    """
    summary, tr, warns = _native.run(
        os.fspath(vehicle),
        os.fspath(cycle),
        strategy=_opt(strategy),
        soc0=soc0,
        dt=dt,
        road_load=road_load,
        trace=trace,
        cs_correction=cs_correction,
    )
    _warn(warns)
    s = json.loads(summary)
    findings = s.get("checks", {}).get("findings", [])
    _warn(f"warning: {f}" for f in findings)
    if tr is None:
        return Run(summary=s)
    columns = dict(tr["columns"])
    columns["mode"] = np.asarray(columns["mode"], dtype=str)
    return Run(summary=s, trace=columns, units=dict(tr["units"]))


def check(
    strategy: PathLike,
    *,
    vehicle: Optional[PathLike] = None,
    dt: float = 0.1,
    pedantic: bool = False,
) -> List[Dict[str, Any]]:
    """Errors and lints of a strategy, as ``emsc check --format json`` lists them.

    Each finding is a dict (``code``, ``name``, ``severity``, ``file``,
    ``line``, ``column``, ``message``, ``help``) with ``text``, the rendered
    diagnostic. Nothing is raised for the findings themselves; a file that
    cannot be read raises :class:`EmscError`.
    """
    findings, rendered, warns = _native.check(
        os.fspath(strategy),
        vehicle=_opt(vehicle),
        dt=dt,
        pedantic=pedantic,
    )
    _warn(warns)
    out = json.loads(findings)
    for f, t in zip(out, rendered):
        f["text"] = t
    return out


def compile(strategy: PathLike, *, vehicle: Optional[PathLike] = None, dt: float = 0.1) -> Dict[str, Any]:
    """Compile a strategy: ``name``, ``dt_s``, ``ir`` and ``bytecode`` (the listings ``emsc build`` prints).

    A strategy that does not compile raises :class:`EmscError` with every diagnostic.
    """
    out, warns = _native.compile(
        os.fspath(strategy), vehicle=_opt(vehicle), dt=dt
    )
    _warn(warns)
    return json.loads(out)


class Sweep:
    """A sweep spec opened (docs/sweep.md): every input checked, nothing run yet.

    ``len(sweep)`` cases; ``sweep.run_case(i)`` runs case ``i`` and returns
    its row (a dict, or the JSON line with ``raw=True``); ``sweep.run(out)``
    writes the folder ``emsc sweep`` writes; ``sweep.write(out, lines)``
    writes that folder from rows computed elsewhere (e.g. on Dask workers).
    """

    def __init__(self, spec: PathLike) -> None:
        self.spec = os.fspath(spec)
        self._native = _native.Sweep(self.spec)
        _warn(self._native.notes)

    def __len__(self) -> int:
        return len(self._native)

    @property
    def fingerprint(self) -> str:
        return self._native.fingerprint

    def run_case(self, i: int, *, raw: bool = False) -> Union[str, Dict[str, Any]]:
        line = self._native.run_case(i)
        return line if raw else json.loads(line)

    def run(
        self,
        out: PathLike,
        *,
        jobs: Optional[int] = None,
        shard: Tuple[int, int] = (1, 1),
        progress: bool = False,
    ) -> int:
        """Run the cases (of ``shard`` = (K, N)) into ``out``; returns the number of failed cases."""
        failed, warns = self._native.run(os.fspath(out), jobs=jobs, shard=tuple(shard), progress=progress)
        _warn(warns)
        return failed

    def write(self, out: PathLike, lines: Sequence[str]) -> int:
        """Write the sweep's folder from every case's JSON line, in case order; returns the failed cases."""
        return self._native.write(os.fspath(out), list(lines))


def sweep(
    spec: PathLike,
    out: PathLike,
    *,
    jobs: Optional[int] = None,
    shard: Tuple[int, int] = (1, 1),
    progress: bool = False,
) -> List[Dict[str, Any]]:
    """``emsc sweep SPEC --out OUT [--jobs N] [--shard K/N]``; returns the rows of ``OUT/cases.jsonl``."""
    s = Sweep(spec)
    s.run(out, jobs=jobs, shard=shard, progress=progress)
    with open(Path(os.fspath(out)) / "cases.jsonl", encoding="utf-8") as f:
        return [json.loads(line) for line in f]


@functools.lru_cache(maxsize=8)
def _opened(spec: str, mtime_ns: int) -> Sweep:
    # One plan per spec (and version of it) per process: a Dask worker
    # parses, checks and compiles once, then runs its share of the cases.
    return Sweep(spec)


def sweep_cases(spec: PathLike, cases: Sequence[int], *, fingerprint: Optional[str] = None) -> List[str]:
    """Run ``cases`` of the sweep ``spec`` in this process; their JSON lines, in the order given.

    The unit of work to hand to a task engine (Dask, Ray, a process pool):
    the spec is opened once per process. With ``fingerprint`` (the client's
    :attr:`Sweep.fingerprint`), a worker that sees other inputs (another
    version of a vehicle, strategy or cycle file) raises instead of running.
    """
    path = os.fspath(spec)  # as given: the rows name files as the spec does
    s = _opened(path, os.stat(path).st_mtime_ns)
    if fingerprint is not None and s.fingerprint != fingerprint:
        raise EmscError(
            f"{path}: this worker's inputs have fingerprint {s.fingerprint}, the client's {fingerprint}: "
            "the files differ between the machines"
        )
    return [s._native.run_case(int(i)) for i in cases]


def merge_shards(out: PathLike, shards: Sequence[PathLike]) -> int:
    """``emsc sweep merge --out OUT SHARD…``; returns the number of cases."""
    return _native.merge_shards(os.fspath(out), [os.fspath(s) for s in shards])


def _paths(xs: Union[PathLike, Sequence[PathLike]]) -> List[str]:
    if isinstance(xs, (str, os.PathLike)):
        return [os.fspath(xs)]
    return [os.fspath(x) for x in xs]


def gap(
    vehicle: PathLike,
    columns: PathLike,
    base: Union[PathLike, Sequence[PathLike]],
    target: Union[PathLike, Sequence[PathLike]],
    *,
    holdout: Union[PathLike, Sequence[PathLike]] = (),
    strategy: Optional[PathLike] = None,
    effects: str = "all",
    known_input: bool = False,
    measured_split: bool = False,
    dt: Optional[float] = None,
) -> Dict[str, Any]:
    """``emsc gap``: the sim-to-real gap diagnosis, as ``--format json`` prints it (docs/gap.md)."""
    out, warns = _native.gap(
        os.fspath(vehicle),
        os.fspath(columns),
        _paths(base),
        _paths(target),
        holdout=_paths(holdout),
        strategy=_opt(strategy),
        effects=effects,
        known_input=known_input,
        measured_split=measured_split,
        dt=dt,
    )
    _warn(warns)
    return json.loads(out)


def identify(
    strategy: PathLike,
    vehicle: PathLike,
    columns: PathLike,
    runs: Union[PathLike, Sequence[PathLike]],
    *,
    holdout: Union[PathLike, Sequence[PathLike]] = (),
    held_out_windows: Sequence[str] = (),
    dt: Optional[float] = None,
    first_guesses: bool = True,
) -> Dict[str, Any]:
    """``emsc identify``: ``{"report": …, "strategy": text}``, the report as ``--format json``
    prints it and the identified strategy's text (what ``--emit`` writes).
    ``first_guesses=False`` is ``--from-prior``."""
    report, text, warns = _native.identify(
        os.fspath(strategy),
        os.fspath(vehicle),
        os.fspath(columns),
        _paths(runs),
        holdout=_paths(holdout),
        held_out_windows=list(held_out_windows),
        dt=dt,
        first_guesses=bool(first_guesses),
    )
    _warn(warns)
    return {"report": json.loads(report), "strategy": text}
