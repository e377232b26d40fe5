#!/usr/bin/env python3
"""Writes the MDF4 test fixtures of tests/fixtures/mdf4/ with asammdf, the
reference MDF writer (pip install asammdf). Run from the repository root:

    python3 scripts/make_mdf4_fixtures.py

- basic.mf4: two rasters (10 Hz and 1 Hz), float and integer channels, two
  of them stored raw with a linear conversion; basic.csv is its twin on the
  10 Hz time base (the 1 Hz channels linearly interpolated, as emsc does).
- basic_dz.mf4: basic.mf4 with compressed (DZ) data blocks, which emsc
  refuses with a clear error.
- cycle.mf4: a drive cycle (10 Hz speed, 1 Hz grade) for `emsc run
  --cycle`; cycle.csv is its twin on the 10 Hz time base.
- hev_p0p2_gasoline_WLTP-H.mf4: the bundled CO2MPAS demo run
  (measured/co2mpas_hev/hev_p0p2_gasoline_WLTP-H.csv.gz) as an MDF4 file,
  one channel per column, uncompressed (the MDF4 crate emsc reads does not inflate DZ blocks): `emsc gap` must give the same report
  on it as on the CSV.
"""
import numpy as np
import pandas as pd
from asammdf import MDF, Signal

OUT = "tests/fixtures/mdf4"


def basic():
    t10 = np.round(np.arange(0.0, 60.0 + 1e-9, 0.1), 10)
    t1 = np.arange(0.0, 61.0, 1.0)
    # Speed: a launch to 50 km/h and back (float64).
    v = np.clip(50.0 * np.sin(np.pi * t10 / 60.0) ** 2 + 0.5 * np.sin(3.0 * t10), 0.0, None)
    # Engine speed stored as uint16 counts of 0.25 rpm (a linear conversion).
    rpm_raw = np.round((800.0 + 40.0 * v) / 0.25).astype(np.uint16)
    rpm = rpm_raw.astype(np.float64) * 0.25
    # 1 Hz battery current: int16 counts of 0.1 A with a -5 A offset; voltage float32.
    i_raw = np.round((20.0 * np.cos(t1 / 7.0) + 5.0) / 0.1).astype(np.int16)
    i_phys = i_raw.astype(np.float64) * 0.1 - 5.0
    u = (350.0 - 0.05 * i_phys).astype(np.float32)
    mdf = MDF(version="4.10")
    mdf.append(
        [
            Signal(v, t10, name="VehSpd", unit="km/h"),
            Signal(
                rpm_raw,
                t10,
                name="EngSpd",
                unit="rpm",
                conversion={"a": 0.25, "b": 0.0},
            ),
        ],
        comment="10 Hz raster",
    )
    mdf.append(
        [
            Signal(i_raw, t1, name="HvCurr", unit="A", conversion={"a": 0.1, "b": -5.0}),
            Signal(u, t1, name="HvVolt", unit="V"),
        ],
        comment="1 Hz raster",
    )
    mdf.save(f"{OUT}/basic.mf4", overwrite=True, compression=0)
    mdf.save(f"{OUT}/basic_dz.mf4", overwrite=True, compression=2)
    # The CSV twin on the 10 Hz grid: what emsc's MDF4 import makes of it.
    df = pd.DataFrame(
        {
            "time": t10,
            "VehSpd": v,
            "EngSpd": rpm,
            "HvCurr": np.interp(t10, t1, i_phys),
            "HvVolt": np.interp(t10, t1, u.astype(np.float64)),
        }
    )
    df.to_csv(f"{OUT}/basic.csv", index=False, float_format="%.17g")


def co2mpas():
    df = pd.read_csv("measured/co2mpas_hev/hev_p0p2_gasoline_WLTP-H.csv.gz")
    t = df["times"].to_numpy(dtype=np.float64)
    sigs = [
        Signal(df[c].to_numpy(dtype=np.float64), t, name=c)
        for c in df.columns
        if c != "times"
    ]
    mdf = MDF(version="4.10")
    mdf.append(sigs, comment="CO2MPAS demo WLTC, 1 Hz")
    # The same stem as the CSV: the column map's per-phase totals name the run.
    mdf.save(f"{OUT}/hev_p0p2_gasoline_WLTP-H.mf4", overwrite=True, compression=0)


def cycle():
    t10 = np.round(np.arange(0.0, 120.0 + 1e-9, 0.1), 10)
    t1 = np.arange(0.0, 121.0, 1.0)
    v = np.clip(60.0 * np.sin(np.pi * t10 / 120.0) ** 2 + 8.0 * np.sin(t10 / 9.0), 0.0, None)
    g = 2.0 * np.sin(t1 / 20.0)
    mdf = MDF(version="4.10")
    mdf.append([Signal(v, t10, name="Speed", unit="km/h")], comment="10 Hz")
    mdf.append([Signal(g, t1, name="grade_pct", unit="%")], comment="1 Hz")
    mdf.save(f"{OUT}/cycle.mf4", overwrite=True, compression=0)
    df = pd.DataFrame({"time_s": t10, "speed": v, "grade_pct": np.interp(t10, t1, g)})
    df.to_csv(f"{OUT}/cycle.csv", index=False, float_format="%.17g")


if __name__ == "__main__":
    basic()
    cycle()
    co2mpas()
