#!/usr/bin/env python3
"""Extract the bundled Prius c segments (measured/prius_c/segment1-3.csv.gz,
normal operation; measured/prius_c_derate/segment4-7.csv.gz, battery derate)
from the combined 1 Hz OBD file of the aomanchuria/SeniorPrius log
(archive triangle_of_death_records_092222.zip, GPL-3.0), as documented in
measured/prius_c/README.md: time restarts at 0 per segment, rows with a
repeated ECU time stamp are dropped, only the listed columns are kept,
nothing is interpolated.

usage: extract_prius_c.py COMBINED_CSV OUT_DIR [SEGMENT ...]
(it reproduces the bundled files byte for byte)
"""
import csv
import gzip
import io
import sys

COLUMNS = ["time_s", "speed_kmh", "eng_rpm", "batt_current_a", "pack_voltage_v", "soc_pct",
           "coolant_c", "ambient_c", "batt_temp1_c", "win_kw", "wout_kw"]


def fmt(x: str) -> str:
    """Numbers as in the source, with at most 3 decimals and no trailing zeros."""
    if x == "":
        return ""
    v = round(float(x), 3)
    return str(int(v)) if v == int(v) else repr(v)


def main() -> None:
    src, out = sys.argv[1], sys.argv[2]
    want = sys.argv[3:] or ["1", "2", "3", "4", "5", "6", "7"]
    rows = list(csv.DictReader(open(src, newline="")))
    for seg in want:
        r = [x for x in rows if x["segment"] == seg]
        t0 = float(r[0]["time_s"])
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\r\n")
        w.writerow(COLUMNS)
        last = None
        for x in r:
            if x["time_s"] == last:
                continue
            last = x["time_s"]
            row = [fmt(x[c]) for c in COLUMNS]
            row[0] = fmt(str(float(x["time_s"]) - t0))
            w.writerow(row)
        with gzip.GzipFile(f"{out}/segment{seg}.csv.gz", "wb", mtime=0) as f:
            f.write(buf.getvalue().encode())


if __name__ == "__main__":
    main()
