//! A user's own hybrid log, written as a phone-app OBD export would be
//! (issue 12's acceptance fixture): it starts at 100 km/h, logs fuel in
//! `L/h`, has a few empty and `nan` cells, stands for 40 s with the engine
//! idling before it drives off, and one window of it burns no fuel. The
//! "car" is emsc's own CO2MPAS P0-P2 hybrid, so the log is consistent; the
//! standstill idle is written into the log. Run through `emsc gap` as a
//! user runs it, with the measured split.
use crate::gap_support::*;
use emsc::gap::columns::{self, Channel};
use emsc::gap::import;
use emsc::sim::trace::col;
use std::fmt::Write as _;
use std::process::Command;

/// Fuel density the column map states, g/cm³ (petrol).
const DENSITY: f64 = 0.745;
/// Idle during the standstill with the engine on, rpm and L/h.
const IDLE_RPM: f64 = 800.0;
const IDLE_L_PER_H: f64 = 0.8;
/// The standstill with the engine idling into the launch at 130 s (the car
/// drives off on its P2 with the engine running), and the window without fuel, s.
const IDLE_STAND: (usize, usize) = (90, 140);
const NO_FUEL: (usize, usize) = (285, 380);

const MAP: &str = r#"(
    dataset: "my_phev",
    time: (column: "Time (s)", unit: "s"),
    align_max_lag_s: 0.0,
    channels: [
        (channel: speed, column: "Speed (km/h)", unit: "km/h"),
        (channel: engine_speed, column: "Engine RPM", unit: "rpm"),
        (channel: battery_current, column: "HV current (A)", unit: "A"),
        (channel: battery_voltage, column: "HV voltage (V)", unit: "V"),
        (channel: fuel_rate, column: "Fuel (L/h)", unit: "L/h", density_g_per_cm3: 0.745),
        (channel: coolant_temp, column: "Coolant (C)", unit: "degC"),
    ],
)"#;

/// Speed of the user's trip at `t` s, km/h: on the motorway at 100 km/h,
/// down to a stop, a launch, town, a stop, a slow electric crawl, a road stretch.
fn speed_kmh(t: f64) -> f64 {
    let ramp = |t0: f64, t1: f64, v0: f64, v1: f64| v0 + (v1 - v0) * ((t - t0) / (t1 - t0)).clamp(0.0, 1.0);
    match t {
        t if t < 60.0 => 100.0,
        t if t < 90.0 => ramp(60.0, 90.0, 100.0, 0.0),
        t if t < 130.0 => 0.0,
        t if t < 150.0 => ramp(130.0, 150.0, 0.0, 50.0),
        t if t < 250.0 => 50.0,
        t if t < 270.0 => ramp(250.0, 270.0, 50.0, 0.0),
        t if t < 290.0 => 0.0,
        t if t < 300.0 => ramp(290.0, 300.0, 0.0, 20.0),
        t if t < 360.0 => 20.0,
        t if t < 370.0 => ramp(360.0, 370.0, 20.0, 0.0),
        t if t < 380.0 => 0.0,
        t if t < 420.0 => ramp(380.0, 420.0, 0.0, 80.0),
        t if t < 600.0 => 80.0,
        _ => ramp(600.0, 630.0, 80.0, 0.0),
    }
}

/// The "car": the CO2MPAS hybrid driven over the trip, sampled at 1 Hz.
/// Returns the log's rows (time, speed, rpm, current, voltage, fuel L/h,
/// coolant), before any cell is blanked.
fn drive() -> Vec<[f64; 7]> {
    let (v, src) = crate::common::vehicles::vehicle_and_strategy("co2mpas_hev");
    let opts = emsc::setup::SetupOptions {
        dt_s: 0.1,
        plant: Default::default(),
        overrides: Default::default(),
    };
    let setup = emsc::setup::load(v, src, &opts).unwrap();
    let t: Vec<f64> = (0..=640).map(f64::from).collect();
    let v: Vec<f64> = t.iter().map(|t| speed_kmh(*t) / 3.6).collect();
    let cyc = emsc::cycle::Cycle::from_speed_trace("trip", t, v)
        .resample(0.1)
        .unwrap();
    let sim_opts = emsc::sim::SimOptions {
        initial: emsc::sim::InitialState {
            v_mps: 100.0 / 3.6,
            engine_on: true,
        },
        ..Default::default()
    };
    let r = emsc::sim::simulate(&setup.plant, &cyc, &mut setup.controller(), &sim_opts);
    let dens_g_per_l = setup.plant.fuel().unwrap().density_g_per_l();
    let tr = &r.trace;
    (0..=640)
        .map(|s| {
            let k = (s * 10).min(tr.n - 1);
            let c = |i: usize| tr.column(i)[k];
            let (mut rpm, mut fuel) = (c(col::ENGINE_SPEED_RPM), c(col::FUEL_RATE_GPS) * 3600.0 / dens_g_per_l);
            if (IDLE_STAND.0..IDLE_STAND.1).contains(&s) {
                (rpm, fuel) = (rpm.max(IDLE_RPM), fuel.max(IDLE_L_PER_H));
            }
            if (NO_FUEL.0..NO_FUEL.1).contains(&s) {
                (rpm, fuel) = (0.0, 0.0);
            }
            [
                s as f64,
                c(col::SPEED_KMH),
                rpm,
                c(col::BATTERY_CURRENT_A),
                c(col::BATTERY_VOLTAGE_V),
                fuel,
                c(col::COOLANT_TEMP_C),
            ]
        })
        .collect()
}

/// The CSV as the app writes it, with a few cells empty or `nan`.
fn csv(rows: &[[f64; 7]]) -> String {
    let mut s = String::from("Time (s),Speed (km/h),Engine RPM,HV current (A),HV voltage (V),Fuel (L/h),Coolant (C)\n");
    for (k, r) in rows.iter().enumerate() {
        let cells: Vec<String> = r
            .iter()
            .enumerate()
            .map(|(j, x)| match (k, j) {
                (200 | 201, 5) => String::new(),
                (450, 3) => "nan".to_string(),
                (470, 1) => String::new(),
                _ => format!("{x:.4}"),
            })
            .collect();
        let _ = writeln!(s, "{}", cells.join(","));
    }
    s
}

#[test]
fn a_users_log_imports_replays_from_its_first_speed_launches_and_reports() {
    let rows = drive();
    let dir = std::env::temp_dir().join(format!("emsc-user-log-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let log = dir.join("my_trip.csv");
    std::fs::write(&log, csv(&rows)).unwrap();
    let map_path = dir.join("my_phev.ron");
    std::fs::write(&map_path, MAP).unwrap();

    // Import: the fuel total in grams, to 0.1 % of the hand-computed one
    // (L/h → g/s is ×density×1000/3600), the empty cells interpolated and named.
    let map = columns::parse("my_phev.ron", MAP).unwrap();
    let run = import::import(&log, &map, 1.0).unwrap();
    let fuel_g: f64 = run.get(Channel::FuelRate).unwrap().iter().sum();
    let want_g: f64 = rows.iter().map(|r| r[5] * DENSITY * 1000.0 / 3600.0).sum();
    assert!(want_g > 50.0, "the trip burns fuel: {want_g} g");
    assert!(
        (fuel_g - want_g).abs() <= 1e-3 * want_g,
        "fuel {fuel_g} g against {want_g} g"
    );
    let warned = run.warnings.join("\n");
    for ch in ["fuel_rate", "battery_current", "speed"] {
        assert!(
            warned.contains(&format!("`{ch}` has")) && warned.contains("without a number"),
            "{ch}: {warned}"
        );
    }
    assert!(run.get(Channel::Speed).unwrap()[0] > 99.0 / 3.6, "SI: m/s");

    // The whole job as a user runs it: base = the trip's last, warm part;
    // target = the whole trip and its window without fuel.
    let arg = |p: &std::path::Path, w: &str| format!("{}{w}", p.display());
    let gap = |format: &str| {
        Command::new(env!("CARGO_BIN_EXE_emsc"))
            .args(["gap", "--vehicle"])
            .arg(root().join("vehicles/co2mpas_hev.ron"))
            .arg("--columns")
            .arg(&map_path)
            .args(["--base", &arg(&log, "@380:")])
            .args([
                "--target",
                &arg(&log, ""),
                &arg(&log, &format!("@{}:{}", NO_FUEL.0, NO_FUEL.1)),
            ])
            .args(["--measured-split", "--format", format])
            .output()
            .unwrap()
    };
    let out = gap("json");
    let (stdout, stderr) = (
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr),
    );
    assert!(out.status.success(), "{stderr}\n{stdout}");
    let j: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    // The warnings reach the user: on stderr and in the report.
    assert!(stderr.contains("without a number"), "{stderr}");
    let import = j["import"].as_array().unwrap();
    let whole = import
        .iter()
        .find(|i| i["run"] == "my_trip")
        .unwrap_or_else(|| panic!("the whole trip; excluded: {}", j["excluded_runs"]));
    assert!(whole["warnings"].as_array().is_some_and(|w| !w.is_empty()));
    // It replays from 100 km/h (a standing start would be 100 km/h off) and
    // launches after the standstill with the engine idling (a replay that
    // never drives off would be 50 km/h off).
    let follow = &whole["follow"];
    assert_eq!(follow["followed"], true, "{follow}");
    assert!(follow["max_speed_error_kmh"].as_f64().unwrap() < 5.0, "{follow}");
    assert!(j["excluded_runs"].as_array().unwrap().is_empty());
    // The window without fuel has no relative error and is left out of the
    // means, which stay finite.
    let per_run = j["gap"]["target"]["before"]["per_run"].as_array().unwrap();
    let window = per_run
        .iter()
        .find(|r| r["run"].as_str().is_some_and(|n| n.contains('@')))
        .expect("the window");
    assert!(window["rel_error"].is_null(), "{window}");
    let excluded = j["gap"]["target"]["before"]["excluded"].as_array().unwrap();
    assert_eq!(excluded.len(), 1, "{excluded:?}");
    for set in ["before", "after"] {
        let g = &j["gap"]["target"][set];
        assert!(
            g["energy_rel_error_mean_abs"].as_f64().is_some_and(f64::is_finite),
            "{set}: {g}"
        );
        assert!(g["mean_rel_error"].as_f64().is_some_and(f64::is_finite), "{set}: {g}");
    }
    // The model is the car: the whole trip's fuel gap is small.
    let whole_gap = per_run.iter().find(|r| r["run"] == "my_trip").unwrap()["rel_error"]
        .as_f64()
        .unwrap();
    assert!(whole_gap.abs() < 0.05, "{whole_gap}");
    // The text report: no NaN anywhere (a run without fuel has no relative
    // error, it is not averaged in), each warning once though three runs
    // come from the one file.
    let text = gap("text");
    let (stdout, stderr) = (
        String::from_utf8_lossy(&text.stdout),
        String::from_utf8_lossy(&text.stderr),
    );
    assert!(text.status.success(), "{stderr}");
    assert!(!stdout.contains("NaN") && !stdout.contains("inf "), "{stdout}");
    assert!(stdout.contains("left out of the means"), "{stdout}");
    assert_eq!(
        stderr.matches("`fuel_rate` has 2 cells without a number").count(),
        1,
        "{stderr}"
    );
    assert_eq!(
        stdout.matches("`fuel_rate` has 2 cells without a number").count(),
        1,
        "{stdout}"
    );
    if std::env::var_os("EMSC_KEEP").is_none() {
        let _ = std::fs::remove_dir_all(&dir);
    }
}

/// A log the car cannot drive (0 → 150 km/h in 3 s) is left out of fitting
/// and scoring with why; with nothing else to diagnose, that is an error
/// naming it.
#[test]
fn a_log_the_model_cannot_follow_is_left_out_and_named() {
    let dir = std::env::temp_dir().join(format!("emsc-rocket-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let rows = drive();
    let trip = dir.join("my_trip.csv");
    std::fs::write(&trip, csv(&rows)).unwrap();
    let mut rocket =
        String::from("Time (s),Speed (km/h),Engine RPM,HV current (A),HV voltage (V),Fuel (L/h),Coolant (C)\n");
    for k in 0..=120 {
        let v = (50.0 * (k as f64 - 10.0)).clamp(0.0, 150.0);
        let _ = writeln!(rocket, "{k},{v},2000,50,350,10,85");
    }
    let rocket_path = dir.join("rocket.csv");
    std::fs::write(&rocket_path, rocket).unwrap();
    let map_path = dir.join("my_phev.ron");
    std::fs::write(&map_path, MAP).unwrap();
    let gap = |targets: &[&std::path::Path]| {
        Command::new(env!("CARGO_BIN_EXE_emsc"))
            .args(["gap", "--vehicle"])
            .arg(root().join("vehicles/co2mpas_hev.ron"))
            .arg("--columns")
            .arg(&map_path)
            .arg("--base")
            .arg(format!("{}@380:", trip.display()))
            .arg("--target")
            .args(targets)
            .args(["--measured-split", "--format", "json"])
            .output()
            .unwrap()
    };
    let out = gap(&[&trip, &rocket_path]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let j: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let ex = j["excluded_runs"].as_array().unwrap();
    assert_eq!(ex.len(), 1, "{ex:?}");
    assert_eq!(
        (ex[0]["run"].as_str(), ex[0]["set"].as_str()),
        (Some("rocket"), Some("target"))
    );
    assert!(ex[0]["follow"]["max_speed_error_kmh"].as_f64().unwrap() > 5.0);
    assert_eq!(j["runs"]["target"], serde_json::json!(["my_trip"]));
    // Alone, it is an error that names it and says why.
    let out = gap(&[&rocket_path]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("nothing_followed") && stderr.contains("rocket") && stderr.contains("did not follow it"),
        "{stderr}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
