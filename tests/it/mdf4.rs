//! MDF4 logs in (issue 14): fixtures written by asammdf, the reference MDF
//! writer (`scripts/make_mdf4_fixtures.py`), import to the same canonical
//! channels as their CSV twins; `emsc gap` gives the same report on the
//! MDF4 twin of the bundled CO2MPAS run as on its CSV.
use crate::gap_support::root;
use emsc::gap::columns::{self, Channel};
use emsc::gap::import;
use std::process::Command;

const MAP: &str = r#"(dataset: "mdf", time: (column: "time", unit: "s"), align_max_lag_s: 0.0, channels: [
    (channel: speed, column: "VehSpd", unit: "km/h"),
    (channel: engine_speed, column: "EngSpd", unit: "rpm"),
    (channel: battery_current, column: "HvCurr", unit: "A"),
    (channel: battery_voltage, column: "HvVolt", unit: "V"),
])"#;

fn fixture(name: &str) -> std::path::PathBuf {
    root().join("tests/fixtures/mdf4").join(name)
}

/// Two rasters (10 Hz speed and engine speed, 1 Hz current and voltage),
/// float and integer channels, two with a linear conversion: the same
/// channels as the CSV twin, to 1e-9.
#[test]
fn an_mdf4_log_imports_like_its_csv_twin() {
    let map = columns::parse("mdf.ron", MAP).unwrap();
    for dt in [0.1, 0.5] {
        let m = import::import(&fixture("basic.mf4"), &map, dt).unwrap();
        let c = import::import(&fixture("basic.csv"), &map, dt).unwrap();
        assert_eq!((m.name.as_str(), m.n), ("basic", c.n));
        for ch in [
            Channel::Speed,
            Channel::EngineSpeed,
            Channel::BatteryCurrent,
            Channel::BatteryVoltage,
        ] {
            let (a, b) = (m.get(ch).unwrap(), c.get(ch).unwrap());
            for (k, (x, y)) in a.iter().zip(b).enumerate() {
                assert!((x - y).abs() <= 1e-9 * y.abs().max(1.0), "{ch:?} at {k}: {x} vs {y}");
            }
        }
        // The integer engine speed went through its conversion (0.25 rpm per count).
        let w = m.get(Channel::EngineSpeed).unwrap();
        assert!((w[0] * 30.0 / std::f64::consts::PI - 800.0).abs() < 1e-9, "{}", w[0]);
        assert!(m.has(Channel::BatteryPower), "battery power from current × voltage");
    }
}

/// A channel the map needs and the file lacks is an error naming the file,
/// the channel and what the file has; a compressed file says how to read it.
#[test]
fn a_missing_channel_and_compressed_data_are_named() {
    let map = columns::parse("mdf.ron", &MAP.replace("\"HvVolt\"", "\"HvVoltage\"")).unwrap();
    let e = import::import(&fixture("basic.mf4"), &map, 0.5)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("basic.mf4") && e.contains("HvVoltage") && e.contains("VehSpd"),
        "{e}"
    );
    let map = columns::parse("mdf.ron", MAP).unwrap();
    let e = import::import(&fixture("basic_dz.mf4"), &map, 0.5)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("basic_dz.mf4") && e.contains("compressed") && e.contains("uncompressed"),
        "{e}"
    );
}

/// `emsc gap` on the MDF4 twin of the CO2MPAS demo run: the same report, byte for byte.
#[test]
fn gap_on_the_mdf4_twin_gives_the_csv_report() {
    let gap = |file: std::path::PathBuf| {
        let out = Command::new(env!("CARGO_BIN_EXE_emsc"))
            .args(["gap", "--vehicle"])
            .arg(root().join("vehicles/co2mpas_hev.ron"))
            .arg("--columns")
            .arg(root().join("measured/co2mpas_hev.ron"))
            .arg("--base")
            .arg(format!("{}@1022:", file.display()))
            .arg("--target")
            .arg(&file)
            .args(["--measured-split", "--dt", "0.1", "--format", "json"])
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        String::from_utf8(out.stdout).unwrap()
    };
    let csv = gap(root().join("measured/co2mpas_hev/hev_p0p2_gasoline_WLTP-H.csv.gz"));
    let mdf = gap(fixture("hev_p0p2_gasoline_WLTP-H.mf4"));
    assert!(csv.contains("cold_start"));
    assert_eq!(mdf, csv);
}

/// A damaged MDF4 file (truncated anywhere, bytes overwritten) is an error
/// naming it, never a panic.
#[test]
fn a_damaged_mdf4_file_is_an_error_not_a_panic() {
    let map = columns::parse("mdf.ron", MAP).unwrap();
    let good = std::fs::read(fixture("basic.mf4")).unwrap();
    let dir = std::env::temp_dir().join(format!("emsc-mdf4-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut cases: Vec<Vec<u8>> = (0..good.len()).step_by(97).map(|n| good[..n].to_vec()).collect();
    let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
    for _ in 0..300 {
        let mut b = good.clone();
        for _ in 0..4 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let i = (x as usize) % b.len();
            b[i] = (x >> 32) as u8;
        }
        cases.push(b);
    }
    let mut errors = 0;
    for (k, b) in cases.iter().enumerate() {
        let p = dir.join(format!("case{k}.mf4"));
        std::fs::write(&p, b).unwrap();
        let r = std::panic::catch_unwind(|| import::import(&p, &map, 0.5));
        match r {
            Ok(Ok(_)) => {}
            Ok(Err(e)) => {
                errors += 1;
                assert!(e.to_string().contains(&format!("case{k}.mf4")), "{e}");
            }
            Err(_) => panic!("case {k} panicked"),
        }
    }
    assert!(errors > 0);
    let _ = std::fs::remove_dir_all(&dir);
}

/// `emsc run --cycle` on an MDF4 cycle (10 Hz speed, 1 Hz grade): the same
/// summary as on its CSV twin, every figure equal.
#[test]
fn run_on_an_mdf4_cycle_gives_the_csv_result() {
    let run = |c: &str| {
        let out = Command::new(env!("CARGO_BIN_EXE_emsc"))
            .arg("run")
            .arg(root().join("vehicles/v1_p0_mhev.ron"))
            .arg("--cycle")
            .arg(fixture(c))
            .args(["--format", "json"])
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let mut j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        // The cycle (and its one phase) is named after the file.
        j.as_object_mut().unwrap().remove("cycle");
        j["phases"][0].as_object_mut().unwrap().remove("name");
        j
    };
    let (m, c) = (run("cycle.mf4"), run("cycle.csv"));
    assert!(m["distance_km"].as_f64().unwrap() > 0.9, "{m}");
    assert!(
        m["energy_audit"]["grade_kj"].as_f64().unwrap().abs() > 1.0,
        "the grade came through"
    );
    assert_eq!(m, c);
}
