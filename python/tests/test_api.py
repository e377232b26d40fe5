"""The package gives the CLI's results, to the bit, with physical meaning
checked on the arrays; errors are exceptions naming the file; the GIL is
released while emsc runs."""

import json
import subprocess
import threading
import time
import warnings

import numpy as np
import pytest

import emsc

V3 = "vehicles/v3_p2_phev.ron"
MODES = ["standstill", "ev", "engine_start", "engine_only", "charge", "boost", "regen", "sailing",
         "engine_stop", "brake"]


def cli_json(emsc_bin, *args):
    out = subprocess.run([str(emsc_bin), *args, "--format", "json"], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout)


def test_run_equals_the_cli_to_the_bit(emsc_bin):
    r = emsc.run(V3, "wltc3b", soc0=13)
    cli = cli_json(emsc_bin, "run", V3, "--cycle", "wltc3b", "--soc0", "13")
    assert r.summary == cli  # every float equal, not close
    assert r.trace is None
    # Charge-sustaining from 13 %: the engine runs and SOC stays in its window.
    assert r.summary["engine_starts"] > 0
    assert 10 < r.summary["soc_end_pct"] < 16
    assert r.summary["checks"]["audit_closes"]


def test_cs_correction_equals_the_cli_and_lowers_a_charging_run(emsc_bin):
    r = emsc.run(V3, "nedc", soc0=13, cs_correction=True)
    cli = cli_json(emsc_bin, "run", V3, "--cycle", "nedc", "--soc0", "13", "--cs-correction")
    assert r.summary == cli
    c = r.summary["cs_correction"]
    # From 13 % the NEDC charges the battery: at zero balance it burns less.
    assert c["ec_dc_wh_per_km"] < 0 and c["co2_corrected_g_per_km"] < c["co2_uncorrected_g_per_km"]
    assert c["co2_uncorrected_g_per_km"] == r.summary["co2_g_per_km"] and c["k_co2"] < 0
    with pytest.raises(emsc.EmscError, match="no traction battery"):
        emsc.run("vehicles/conv_gasoline.ron", "nedc", cs_correction=True)


def test_trace_arrays_have_the_documented_columns_and_units(emsc_bin):
    r = emsc.run(V3, "wltc3b", soc0=13, trace=True)
    tr, u = r.trace, r.units
    # One machine (P2): 45 columns in the CSV's order, each with its unit.
    assert len(tr) == 45 and list(tr) == list(u)
    assert list(tr)[:4] == ["time_s", "target_speed_kmh", "speed_kmh", "grade_pct"]
    assert u["speed_kmh"] == "km/h" and u["motor_torque_nm"] == "N·m" and u["soc_pct"] == "%"
    assert u["battery_current_a"] == "A" and u["mode"] == "name" and u["engine_on"] == "0/1"
    n = 18001  # WLTC 3b at 0.1 s
    assert all(len(a) == n for a in tr.values())
    assert tr["time_s"].dtype == np.float64 and tr["mode"].dtype.kind == "U"
    assert np.allclose(tr["time_s"], 0.1 * np.arange(n))
    # The arrays are the run: distance, fuel and SOC agree with the summary.
    s = r.summary
    assert tr["distance_m"][-1] / 1e3 == pytest.approx(s["distance_km"], rel=1e-12)
    assert np.sum(tr["fuel_rate_gps"]) * 0.1 == pytest.approx(s["fuel_g"], rel=1e-9)
    assert tr["soc_pct"][-1] == pytest.approx(s["soc_end_pct"], abs=1e-9)
    # The engine is off below the strategy's EV-only speed (20 km/h) in CS driving.
    slow = tr["speed_kmh"] < 5
    assert np.mean(tr["engine_on"][slow]) < 0.2
    modes = set(np.unique(tr["mode"]))
    assert {"ev", "charge", "standstill"} <= modes <= {m for m in MODES}
    df = r.to_pandas()
    assert df.shape == (n, 45) and df.attrs["units"]["speed_kmh"] == "km/h"


def test_trace_equals_the_cli_trace_file(emsc_bin, tmp_path):
    path = tmp_path / "t.csv"
    subprocess.run([str(emsc_bin), "run", V3, "--cycle", "nedc", "--soc0", "40", "--trace", str(path)],
                   check=True, capture_output=True)
    lines = [l for l in path.read_text().splitlines() if not l.startswith("#")]
    header = lines[0].split(",")
    r = emsc.run(V3, "nedc", soc0=40, trace=True)
    assert header == list(r.trace)
    rows = [l.split(",") for l in lines[1:]]
    for j, name in enumerate(header):
        col = [row[j] for row in rows]
        if name == "mode":
            assert col == list(r.trace["mode"])
        else:
            assert np.array_equal(np.array(col, dtype=float), r.trace[name]), name


def test_a_wrong_vehicle_path_raises_naming_the_file():
    with pytest.raises(emsc.EmscError, match="vehicles/no_such_car.ron"):
        emsc.run("vehicles/no_such_car.ron", "wltc3b")
    with pytest.raises(emsc.EmscError, match="--dt 5 s is out of range"):
        emsc.run(V3, "wltc3b", dt=5.0)
    with pytest.raises(emsc.EmscError, match="road_load"):
        emsc.run(V3, "wltc3b", road_load="autobahn")


def test_a_strategy_error_raises_with_its_line(tmp_path):
    bad = tmp_path / "bad.ems"
    bad.write_text("strategy bad for p2;\ninput v_veh : km/h in [0 km/h, 200 km/h];\n"
                   "output eng_on : bool = v_veh > nonsense_speed;\n")
    with pytest.raises(emsc.EmscError) as e:
        emsc.compile(bad)
    assert "bad.ems:3:" in str(e.value) and "nonsense_speed" in str(e.value)
    found = emsc.check(bad)
    assert any(f["severity"] == "error" and f["line"] == 3 and f["code"] == "EMS008" for f in found)
    assert all("text" in f and f["file"].endswith("bad.ems") for f in found)


def test_check_and_compile_a_bundled_strategy(emsc_bin):
    assert emsc.check("strategies/v3_p2_phev.ems", vehicle=V3) == []
    c = emsc.compile("strategies/v3_p2_phev.ems", vehicle=V3)
    listing = subprocess.run([str(emsc_bin), "build", "strategies/v3_p2_phev.ems", "--vehicle", V3, "--emit", "bc"],
                             capture_output=True, text=True, check=True).stdout
    assert c["bytecode"] == listing and c["dt_s"] == 0.1


def test_the_gil_is_released_while_emsc_runs():
    # A run at 1 ms (1.8 M steps) in one thread; this thread keeps counting.
    # With the GIL held, the count would stop for the whole run.
    done = threading.Event()
    out = {}

    def work():
        out["r"] = emsc.run(V3, "wltc3b", soc0=13, dt=0.001)
        done.set()

    t = threading.Thread(target=work)
    t0 = time.perf_counter()
    t.start()
    ticks = 0
    while not done.is_set():
        ticks += 1
        time.sleep(0.001)
    t.join()
    elapsed = time.perf_counter() - t0
    assert out["r"].summary["engine_starts"] > 0
    # Each tick is ≥ 1 ms of sleep: a free GIL gives about one per ms of the run.
    assert ticks > 0.25 * elapsed * 1000, (ticks, elapsed)


def test_warnings_are_python_warnings():
    # A strategy with a chattering latch: lint EMS105, compiled anyway.
    lint = "tests/fixtures/lint/EMS105_chattering_risk.ems"
    with pytest.warns(emsc.EmscWarning, match="EMS105"):
        c = emsc.compile(lint)
    assert "bytecode" in c
    found = emsc.check(lint)
    assert found and all(f["code"] == "EMS105" and f["severity"] == "warning" for f in found)


def test_gap_and_identify_equal_the_cli(emsc_bin):
    cols, base = "measured/co2mpas_hev.ron", "measured/co2mpas_hev/hev_p0p2_gasoline_WLTP-H.csv.gz"
    g = emsc.gap("vehicles/co2mpas_hev.ron", cols, base + "@1022:", base, measured_split=True, dt=0.1)
    cli = cli_json(emsc_bin, "gap", "--vehicle", "vehicles/co2mpas_hev.ron", "--columns", cols,
                   "--base", base + "@1022:", "--target", base, "--measured-split", "--dt", "0.1")
    assert g == cli
    with pytest.raises(emsc.EmscError, match="no_such_map.ron"):
        emsc.gap("vehicles/co2mpas_hev.ron", "measured/no_such_map.ron", base, base)


def test_identify_equals_the_cli(emsc_bin, tmp_path):
    a = dict(strategy="strategies/co2mpas_hev.ems", vehicle="vehicles/co2mpas_hev.ron",
             columns="measured/co2mpas_hev.ron", runs="measured/co2mpas_hev/hev_p0p2_gasoline_WLTP-H.csv.gz")
    with pytest.warns(emsc.EmscWarning, match="--dt not given"):
        got = emsc.identify(a["strategy"], a["vehicle"], a["columns"], a["runs"],
                            held_out_windows=["589:1022", "1477:"], first_guesses=False)
    emitted = tmp_path / "identified.ems"
    cli = cli_json(emsc_bin, "identify", "--strategy", a["strategy"], "--vehicle", a["vehicle"],
                   "--columns", a["columns"], "--runs", a["runs"], "--held-out-windows", "589:1022", "1477:",
                   "--emit", str(emitted), "--from-prior")
    assert got["report"] == cli
    assert got["strategy"] == emitted.read_text()
    # Fitted on two phases, judged on the two held out: the identified rule
    # agrees with the log at least as well as the prior there.
    held_prior = got["report"]["held_windows_prior"]["engine_on_agreement"]
    held_ident = got["report"]["held_windows_identified"]["engine_on_agreement"]
    assert held_ident >= held_prior - 1e-9
    assert got["report"]["first_guesses"] == []


def test_identify_from_first_guesses_by_default_equals_the_cli(emsc_bin):
    a = dict(strategy="strategies/co2mpas_hev.ems", vehicle="vehicles/co2mpas_hev.ron",
             columns="measured/co2mpas_hev.ron", runs="measured/co2mpas_hev/hev_p0p2_gasoline_WLTP-H.csv.gz")
    got = emsc.identify(a["strategy"], a["vehicle"], a["columns"], a["runs"], dt=0.5,
                        held_out_windows=["589:1022", "1477:"])
    cli = cli_json(emsc_bin, "identify", "--strategy", a["strategy"], "--vehicle", a["vehicle"],
                   "--columns", a["columns"], "--runs", a["runs"], "--held-out-windows", "589:1022", "1477:",
                   "--dt", "0.5")
    assert got["report"] == cli
    # The search started from numbers read off the fitting phases, each
    # named with where it comes from and set within the value's range.
    guesses = got["report"]["first_guesses"]
    assert guesses and all(g["source"] and len(g["values"]) == len(g["cells"]) for g in guesses)
    values = {v["name"]: v for v in got["report"]["values"]}
    for g in guesses:
        for cell, x in zip(g["cells"], g["values"]):
            v = values[cell]
            assert v["lo"] - 1e-9 <= x <= v["hi"] + 1e-9
