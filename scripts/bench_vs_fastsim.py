#!/usr/bin/env python3
"""Whole-process steps per second of `emsc run` against FASTSim 3.1.0, side by side.

Both simulate WLTC class 3b at a 1 ms and a 1 s step; steps per second come
from the difference of the two timings, so fixed costs (process start, file
reading, strategy compile; FASTSim's import) cancel out:

    steps/s = (n(0.001) - n(1)) / (t(0.001) - t(1))

emsc: the `emsc run` process as a user runs it (V3 plug-in hybrid and its
compiled .ems strategy, summary only), wall-clock, best of --repeat.
FASTSim: its bundled 2016 Toyota Prius Two on the same speed trace (emsc's
WLTC 3b written out at 1 s, interpolated linearly onto the 1 ms grid), the
`SimDrive.run()` call only, best of --repeat, history saving off
(`save_interval = None`, as emsc keeps no trace here).

Usage (FASTSim in a throw-away virtualenv from PyPI):
    python3 -m venv /tmp/fsvenv && /tmp/fsvenv/bin/pip install fastsim==3.1.0
    cargo build --release
    /tmp/fsvenv/bin/python scripts/bench_vs_fastsim.py [--emsc target/release/emsc]
"""

import argparse
import csv
import io
import json
import os
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
VEHICLE = os.path.join(ROOT, "vehicles", "v3_p2_phev.ron")
STEPS = (0.001, 1.0)


def emsc_seconds(emsc, dt, repeat):
    """Best wall-clock time of one `emsc run` process at step dt, and its step count."""
    best = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        r = subprocess.run(
            [emsc, "run", VEHICLE, "--cycle", "wltc3b", "--dt", str(dt), "--format", "json"],
            capture_output=True,
            check=True,
        )
        t = time.perf_counter() - t0
        best = t if best is None else min(best, t)
    s = json.loads(r.stdout)
    # One step per grid point of the cycle's duration.
    n = int(round(s["duration_s"] / dt)) + 1
    return best, n


def wltc3b_1hz(emsc):
    """WLTC 3b (time s, speed m/s) as emsc has it, from a 1 s trace."""
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "w.csv")
        subprocess.run(
            [emsc, "run", VEHICLE, "--cycle", "wltc3b", "--dt", "1", "--trace", path],
            capture_output=True,
            check=True,
        )
        with open(path) as f:
            rows = [line for line in f if not line.startswith("#")]
    reader = csv.DictReader(io.StringIO("".join(rows)))
    t, v = [], []
    for row in reader:
        t.append(float(row["time_s"]))
        v.append(float(row["target_speed_kmh"]) / 3.6)
    return t, v


def on_grid(t, v, dt):
    n = int(round(t[-1] / dt)) + 1
    ts, vs, j = [], [], 0
    for k in range(n):
        x = min(k * dt, t[-1])
        while j + 2 < len(t) and t[j + 1] <= x:
            j += 1
        w = (x - t[j]) / (t[j + 1] - t[j])
        ts.append(x)
        vs.append(v[j] + (v[j + 1] - v[j]) * min(max(w, 0.0), 1.0))
    return ts, vs


def fastsim_seconds(fsim, t, v, dt, repeat):
    ts, vs = on_grid(t, v, dt)
    cyc = fsim.Cycle.from_pydict(
        {"time_seconds": ts, "speed_meters_per_second": vs, "grade": [0.0] * len(ts)}
    )
    # At 1 ms the Prius misses the trace by a little at one hard acceleration
    # (FASTSim stops with an error by default); let it drive on, as emsc does.
    p = fsim.SimParams.default().to_pydict()
    p["trace_miss_opts"] = "Allow"
    params = fsim.SimParams.from_pydict(p)
    best = None
    for _ in range(repeat):
        veh = fsim.Vehicle.from_resource("2016_TOYOTA_Prius_Two.yaml")
        veh.set_save_interval(None)
        sd = fsim.SimDrive(veh, cyc, params)
        t0 = time.perf_counter()
        sd.run()
        dt_run = time.perf_counter() - t0
        best = dt_run if best is None else min(best, dt_run)
    return best, len(ts)


def rate(timings):
    (t_fine, n_fine), (t_coarse, n_coarse) = timings
    return (n_fine - n_coarse) / (t_fine - t_coarse)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--emsc", default=os.path.join(ROOT, "target", "release", "emsc"))
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--json", help="also write the figures to this file")
    a = ap.parse_args()
    import warnings

    warnings.filterwarnings("ignore", category=DeprecationWarning)
    import fastsim as fsim

    load = os.getloadavg()[0]
    emsc = [emsc_seconds(a.emsc, dt, a.repeat) for dt in STEPS]
    t, v = wltc3b_1hz(a.emsc)
    fs = [fastsim_seconds(fsim, t, v, dt, a.repeat) for dt in STEPS]
    e_rate, f_rate = rate(emsc), rate(fs)
    out = {
        "machine_load_1min": load,
        "cores": os.cpu_count(),
        "fastsim_version": fsim.__version__,
        "emsc": {f"t_dt{dt}_s": x for dt, (x, _) in zip(STEPS, emsc)},
        "fastsim": {f"t_dt{dt}_s": x for dt, (x, _) in zip(STEPS, fs)},
        "steps": {f"dt{dt}": n for dt, (_, n) in zip(STEPS, emsc)},
        "emsc_steps_per_s": e_rate,
        "fastsim_steps_per_s": f_rate,
        "ratio": e_rate / f_rate,
    }
    print(f"machine load (1 min) {load:.2f} on {os.cpu_count()} cores")
    for name, tm in (("emsc run (V3, .ems)", emsc), ("FASTSim 3.1.0 (Prius)", fs)):
        (tf, nf), (tc, nc) = tm
        print(f"{name:<24} {nc:>8} steps {tc:8.3f} s   {nf:>8} steps {tf:8.3f} s   {rate(tm) / 1e6:7.2f} M steps/s")
    print(f"emsc / FASTSim: {e_rate / f_rate:.1f}x")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(out, f, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
