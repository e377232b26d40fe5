"""Sweeps from Python: the CLI's folder byte for byte, sharded and merged,
one case at a time, and mapped over a Dask LocalCluster of two workers."""

import importlib.util
import subprocess
from pathlib import Path

import pytest

import emsc

FILES = ["cases.jsonl", "cases.csv", "cases.parquet", "sweep.json", "summary.html"]
SPEC = "sweeps/v3_cs_240.ron"  # 240 cases, V3 CS over WLTC 3b at 5 Hz


def same_folders(a: Path, b: Path) -> bool:
    return all((a / f).read_bytes() == (b / f).read_bytes() for f in FILES)


@pytest.fixture(scope="module")
def cli_sweep(emsc_bin, tmp_path_factory):
    out = tmp_path_factory.mktemp("cli") / "sweep"
    subprocess.run([str(emsc_bin), "sweep", SPEC, "--out", str(out)], check=True, capture_output=True,
                   cwd=Path(__file__).resolve().parents[2])
    return out


def test_the_package_writes_the_cli_sweep(cli_sweep, tmp_path):
    rows = emsc.sweep(SPEC, tmp_path / "py", jobs=2)
    assert same_folders(cli_sweep, tmp_path / "py")
    assert len(rows) == 240 and all(r["error"] is None for r in rows)
    # From 13 % SOC a higher CS SOC aim ends higher and burns more CO2 (the
    # other axes held): the calibration reaches the strategy.
    by = {(r["params"]["k_hys"], r["table_scales"]["v_hyb_cs"], r["params"]["soc_cs_aim"]): r["summary"] for r in rows}
    for (k, v, aim), s in by.items():
        if aim == 11.0:
            hi = by[(k, v, 15.0)]
            assert hi["soc_end_pct"] > s["soc_end_pct"] and hi["co2_g_per_km"] > s["co2_g_per_km"]


def test_shards_merged_equal_the_sweep(cli_sweep, tmp_path):
    s = emsc.Sweep(SPEC)
    shards = []
    for k in range(1, 4):
        d = tmp_path / f"shard{k}"
        assert s.run(d, shard=(k, 3), jobs=1) == 0
        shards.append(d)
    assert emsc.merge_shards(tmp_path / "merged", shards) == 240
    assert same_folders(cli_sweep, tmp_path / "merged")


def test_cases_one_at_a_time_equal_the_sweep_rows(cli_sweep, tmp_path):
    s = emsc.Sweep(SPEC)
    lines = (cli_sweep / "cases.jsonl").read_text().splitlines()
    assert [s.run_case(i, raw=True) for i in (0, 119, 239)] == [lines[0], lines[119], lines[239]]
    assert emsc.sweep_cases(SPEC, [5, 6], fingerprint=s.fingerprint) == lines[5:7]
    with pytest.raises(emsc.EmscError, match="fingerprint"):
        emsc.sweep_cases(SPEC, [0], fingerprint="0000000000000000")
    with pytest.raises(IndexError):
        s.run_case(240)
    with pytest.raises(emsc.EmscError, match="row 1 is not case 1"):
        s.write(tmp_path / "bad", [lines[0], lines[2]] + lines[2:])


def test_a_bad_spec_is_located_before_anything_runs(tmp_path):
    bad = tmp_path / "bad.ron"
    text = Path(SPEC).read_text().replace('"k_hys"', '"k_hysteresis"')
    bad.write_text(text.replace('"../vehicles/', '"' + str(Path("vehicles").resolve()) + "/"))
    with pytest.raises(emsc.EmscError, match=r"bad\.ron:\d+:\d+: .*k_hysteresis"):
        emsc.Sweep(bad)


def test_dask_local_cluster_equals_the_cli_sweep(cli_sweep, tmp_path, root):
    distributed = pytest.importorskip("dask.distributed")
    spec = importlib.util.spec_from_file_location("dask_sweep", root / "examples" / "dask_sweep.py")
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        assert len(client.scheduler_info()["workers"]) == 2
        failed = example.run_on(client, SPEC, str(tmp_path / "dask"), chunk=16)
    assert failed == 0
    assert same_folders(cli_sweep, tmp_path / "dask")
