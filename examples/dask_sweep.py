"""An emsc sweep mapped over a Dask cluster through the Python package.

    python examples/dask_sweep.py SPEC.ron OUT_DIR [--scheduler ADDRESS] [--workers N] [--chunk K]

Without ``--scheduler`` a ``LocalCluster`` of N worker processes (one
thread each) is started on this machine; with it, the cases go to the
cluster at that address (``dask scheduler`` / ``dask worker``, dask-jobqueue
on Slurm/PBS/LSF, dask-kubernetes, Coiled ...). Every worker needs the
``emsc`` package and the spec's files at the same paths.

Each task runs a chunk of K consecutive cases (``emsc.sweep_cases``: the
spec is opened and compiled once per worker process); the client gathers
the rows in case order and writes exactly the folder ``emsc sweep SPEC
--out OUT_DIR`` writes (``cases.jsonl``, ``cases.csv``, ``cases.parquet``, ``summary.html``,
``sweep.json``), byte for byte (docs/scale.md).
"""

from __future__ import annotations

import argparse
import sys
from typing import List, Optional

import emsc


def run_on(client, spec: str, out: str, chunk: int = 16) -> int:
    """Run every case of ``spec`` on ``client``'s workers into ``out``; returns the failed cases."""
    sweep = emsc.Sweep(spec)
    n = len(sweep)
    chunks: List[List[int]] = [list(range(a, min(a + chunk, n))) for a in range(0, n, chunk)]
    futures = client.map(
        emsc.sweep_cases,
        [spec] * len(chunks),
        chunks,
        fingerprint=sweep.fingerprint,
        pure=False,
    )
    lines: List[str] = []
    for rows in client.gather(futures):
        lines.extend(rows)
    return sweep.write(out, lines)


def main(argv: Optional[List[str]] = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("spec")
    ap.add_argument("out")
    ap.add_argument("--scheduler", help="address of a running Dask scheduler (default: a LocalCluster)")
    ap.add_argument("--workers", type=int, default=2, help="LocalCluster worker processes (default 2)")
    ap.add_argument("--chunk", type=int, default=16, help="cases per task (default 16)")
    a = ap.parse_args(argv)
    if a.chunk < 1 or a.workers < 1:
        ap.error("--chunk and --workers take at least 1")
    from dask.distributed import Client, LocalCluster

    if a.scheduler:
        client = Client(a.scheduler)
        cluster = None
    else:
        cluster = LocalCluster(n_workers=a.workers, threads_per_worker=1, processes=True, dashboard_address=None)
        client = Client(cluster)
    try:
        failed = run_on(client, a.spec, a.out, a.chunk)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    print(f"{len(emsc.Sweep(a.spec))} cases ({failed} failed) written to {a.out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
