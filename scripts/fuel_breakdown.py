#!/usr/bin/env python3
"""Where a hybrid's fuel goes, per phase of its cycle, from an `emsc run --trace` CSV.

    emsc run vehicles/v3_p2_phev.ron --cycle wltc3b --soc0 13 --trace v3_wltc.csv
    python3 scripts/fuel_breakdown.py v3_wltc.csv --phases wltc

Per phase (and the whole cycle): fuel and CO2 per km; the engine's on-time
share, its positive work per km and its mean BSFC while it delivers work
(fuel over positive crank work); the machines' electrical energy by what it did (load-point-shift charging with
the engine on, electric driving, regeneration); the 12 V aux draw; and the
battery's net energy. Energies in Wh/km. Standard library only.
"""

import argparse
import csv
import math
import sys

PHASES = {
    "nedc": [("UDC", 0, 780), ("EUDC", 780, 1180.1)],
    "wltc": [("Low", 0, 589), ("Medium", 589, 1022), ("High", 1022, 1477), ("Extra-high", 1477, 1800.1)],
}


def rows_of(path):
    with open(path, newline="") as f:
        lines = (l for l in f if not l.startswith("#"))
        for r in csv.DictReader(lines):
            yield r


def breakdown(rows, dt):
    """Sums over `rows` (one dict per trace row)."""
    s = dict(km=0.0, t=0.0, fuel=0.0, co2=0.0, on=0.0, work=0.0, fuel_work=0.0,
             lps=0.0, ev=0.0, regen=0.0, batt=0.0)
    for r in rows:
        f = lambda k: float(r[k])
        s["t"] += dt
        s["km"] += f("speed_kmh") / 3.6 * dt / 1000.0
        s["fuel"] += f("fuel_rate_gps") * dt
        s["co2"] += f("co2_rate_gps") * dt
        on = f("engine_on") > 0.5
        p_eng = f("engine_torque_nm") * f("engine_speed_rpm") * 2 * math.pi / 60
        if on:
            s["on"] += dt
            if p_eng > 0:
                s["work"] += p_eng * dt
                s["fuel_work"] += f("fuel_rate_gps") * dt
        p_el = f("p2_elec_power_w") + f("p0_elec_power_w")
        mode = r["mode"]
        if p_el < 0 and mode == "charge":
            s["lps"] += -p_el * dt
        elif p_el < 0:
            s["regen"] += -p_el * dt
        elif mode in ("ev", "standstill"):
            s["ev"] += p_el * dt
        s["batt"] += f("battery_power_w") * dt
    return s


def line(name, s, aux_w):
    km = max(s["km"], 1e-9)
    wh = lambda j: j / 3600.0 / km
    bsfc = s["fuel_work"] / (s["work"] / 3.6e6) if s["work"] > 0 else float("nan")
    return (f"{name:<11} {s['km']:6.2f} km {s['fuel'] / km:6.1f} g/km {s['co2'] / km:6.1f} gCO2/km "
            f"on {100 * s['on'] / s['t']:5.1f} % work {wh(s['work']):6.0f} Wh/km BSFC {bsfc:5.0f} g/kWh | "
            f"LPS charge {wh(s['lps']):5.0f}  EV {wh(s['ev']):5.0f}  regen {wh(s['regen']):5.0f}  "
            f"aux {wh(aux_w * s['t']):4.0f}  battery net {wh(s['batt']):+5.0f} Wh/km")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("trace")
    ap.add_argument("--phases", choices=sorted(PHASES), required=True)
    ap.add_argument("--aux-w", type=float, default=0.0, help="the vehicle's aux_load_w (12 V draw), W")
    a = ap.parse_args(argv)
    rows = list(rows_of(a.trace))
    if len(rows) < 2:
        sys.exit(f"{a.trace}: no trace rows")
    dt = float(rows[1]["time_s"]) - float(rows[0]["time_s"])
    for name, t0, t1 in PHASES[a.phases]:
        part = [r for r in rows if t0 <= float(r["time_s"]) < t1]
        print(line(name, breakdown(part, dt), a.aux_w))
    print(line("cycle", breakdown(rows, dt), a.aux_w))


if __name__ == "__main__":
    main()
