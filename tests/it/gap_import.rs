//! Import details the gap cases rely on: per-phase totals spread over time,
//! run windows, key-off windows, the measured-split replay, and the errors
//! of bad column maps.
use crate::gap_support::*;
use emsc::gap::columns::{self, Channel};
use emsc::gap::import::import_text;
use emsc::gap::replay::{replay, RunEffects};

const MAP: &str = r#"(
    dataset: "t",
    time: (column: "t", unit: "s"),
    align_max_lag_s: 0.0,
    channels: [(channel: speed, column: "v", unit: "km/h")],
    phase_totals: [(run: "r", channel: co2_rate, unit: "g/km", spread_by: "load",
                    phases: [(end_s: 10.0, value: 100.0), (end_s: 20.0, value: 50.0)])],
    key_off: [(run: "r", from_s: 15.0, to_s: 18.0)],
)"#;

fn csv() -> String {
    let mut s = String::from("t,v,load\n");
    for k in 0..=20 {
        // 36 km/h = 10 m/s; the load reference is zero in the first 5 s.
        s += &format!("{k},36,{}\n", if k < 5 { 0 } else { k });
    }
    s
}

#[test]
fn phase_totals_integrate_to_every_phase_and_follow_the_reference() {
    let map = columns::parse("t.ron", MAP).unwrap();
    let dt = 0.5;
    let run = import_text("r", "r.csv", &csv(), &map, dt).unwrap();
    let co2 = run.get(Channel::Co2Rate).unwrap();
    assert!(run.is_coarse(Channel::Co2Rate));
    assert_eq!(run.block_ranges(), vec![(0, 20), (20, run.n)]);
    // 10 m/s: phase 1 covers 10 s = 100 m (0.1 km × 100 g/km = 10 g).
    let phase = |a: usize, b: usize| co2[a..b].iter().sum::<f64>() * dt;
    let v = run.get(Channel::Speed).unwrap();
    let km = |a: usize, b: usize| v[a..b].iter().sum::<f64>() * dt / 1000.0;
    assert!((phase(0, 20) - 100.0 * km(0, 20)).abs() < 1e-9);
    assert!((phase(20, run.n) - 50.0 * km(20, run.n)).abs() < 1e-9);
    // Nothing where the reference is zero, more where it is larger.
    assert!(co2[..9].iter().all(|x| *x == 0.0), "{:?}", &co2[..10]);
    assert!(co2[18] > co2[12]);
    // Key-off window in run time.
    assert_eq!(run.key_off, vec![(15.0, 18.0)]);
}

#[test]
fn windows_keep_whole_phases_and_are_named_after_the_run() {
    let map = columns::parse("t.ron", MAP).unwrap();
    let run = import_text("r", "r.csv", &csv(), &map, 0.5).unwrap();
    let w = run.window(10.0, f64::INFINITY).unwrap();
    assert_eq!(w.name, "r@10-end");
    assert_eq!(w.n, run.n - 20);
    assert_eq!(w.block_ranges(), vec![(0, w.n)]);
    assert_eq!(w.key_off, vec![(5.0, 8.0)]);
    assert_eq!(
        w.get(Channel::Co2Rate).unwrap(),
        &run.get(Channel::Co2Rate).unwrap()[20..]
    );
    let e = run.window(7.0, 20.0).unwrap_err().to_string();
    assert!(e.contains("cuts a phase") && e.contains("0, 10"), "{e}");
}

#[test]
fn bad_phase_totals_and_key_off_windows_are_named() {
    let bad_unit = MAP.replace(r#"unit: "g/km""#, r#"unit: "l""#);
    let e = columns::parse("t.ron", &bad_unit).unwrap_err().to_string();
    assert!(e.contains("t.ron") && e.contains("`l`") && e.contains("g/km"), "{e}");
    let bad_order = MAP.replace("end_s: 20.0", "end_s: 5.0");
    let e = columns::parse("t.ron", &bad_order).unwrap_err().to_string();
    assert!(e.contains("phase 1") && e.contains("increasing"), "{e}");
    let bad_key = MAP.replace("to_s: 18.0", "to_s: 12.0");
    let e = columns::parse("t.ron", &bad_key).unwrap_err().to_string();
    assert!(e.contains("key-off") && e.contains("from_s < to_s"), "{e}");
    let no_col = MAP.replace(r#"spread_by: "load""#, r#"spread_by: "nope""#);
    let map = columns::parse("t.ron", &no_col).unwrap();
    let e = import_text("r", "r.csv", &csv(), &map, 0.5).unwrap_err().to_string();
    assert!(e.contains("r.csv:1") && e.contains("`nope`"), "{e}");
}

/// The FTP's soak: the Camry is keyed off from 1372 s to 1972 s and burns nothing.
#[test]
fn key_off_window_switches_the_engine_off() {
    let spec = spec("anl_camry");
    let make = factory("anl_camry", &spec);
    let m = map("anl_camry");
    let run = runs("anl_camry", &m, |f| f.starts_with("61811011")).remove(0);
    let s = replay(&spec, &run, &make, &RunEffects::default()).unwrap();
    let k = |t: f64| (t / run.dt_s) as usize;
    let fuel = &s.ch[&Channel::FuelRate];
    assert!(fuel[k(1380.0)..k(1970.0)].iter().all(|f| *f == 0.0));
    assert!(s.engine_on[k(1380.0)..k(1970.0)].iter().all(|x| *x == 0.0));
    // Idling again after the hot start, and running before the soak.
    assert!(s.engine_on[k(1990.0)] > 0.5 && s.engine_on[k(1360.0)] > 0.5);
}

/// With the measured split the model's battery energy follows the logged one
/// phase by phase and the engine runs when it ran.
#[test]
fn measured_split_follows_the_logged_battery_energy_and_engine() {
    let dt = CO2MPAS_DT;
    let spec = spec("co2mpas_hev");
    let make = factory_dt("co2mpas_hev", &spec, dt);
    let run = co2mpas_run();
    let fx = RunEffects {
        measured_split: true,
        ..Default::default()
    };
    let s = replay(&spec, &run, &make, &fx).unwrap();
    let bm = run.get(Channel::BatteryPower).unwrap();
    let bs = &s.ch[&Channel::BatteryPower];
    let we = run.get(Channel::EngineSpeed).unwrap();
    for (a, b) in run.block_ranges() {
        let wh = |x: &[f64]| x[a..b].iter().sum::<f64>() * dt / 3600.0;
        assert!(
            (wh(bm) - wh(bs)).abs() < 30.0,
            "phase {a}..{b}: {} vs {} Wh",
            wh(bm),
            wh(bs)
        );
        let on_m = we[a..b].iter().filter(|w| **w > 31.4).count() as f64 / (b - a) as f64;
        let on_s = s.engine_on[a..b].iter().sum::<f64>() / (b - a) as f64;
        assert!((on_m - on_s).abs() < 0.03, "phase {a}..{b}: engine on {on_m} vs {on_s}");
    }
}

/// Import one constant column `x` logged in `unit` (with `extra` fields of
/// its column-map entry) and return the channel's value.
fn import_unit(channel: &str, unit: &str, extra: &str, raw: f64) -> Result<f64, String> {
    let map = format!(
        r#"(dataset: "u", time: (column: "t", unit: "s"), align_max_lag_s: 0.0,
            channels: [(channel: speed, column: "v", unit: "km/h"),
                       (channel: {channel}, column: "x", unit: "{unit}"{extra})])"#
    );
    let map = columns::parse("u.ron", &map).map_err(|e| e.to_string())?;
    let csv: String = std::iter::once("t,v,x\n".to_string())
        .chain((0..5).map(|k| format!("{k},36,{raw}\n")))
        .collect();
    let run = import_text("u", "u.csv", &csv, &map, 1.0).map_err(|e| e.to_string())?;
    let ch = Channel::ALL.iter().copied().find(|c| c.name() == channel).unwrap();
    Ok(run.get(ch).unwrap()[2])
}

#[test]
fn every_unit_of_the_catalogue_converts_to_si() {
    let d = r#", density_g_per_cm3: 0.75"#;
    // (channel, unit as written, column-map extra, raw value, SI value computed by hand)
    let cases: &[(&str, &str, &str, f64, f64)] = &[
        ("fuel_rate", "g/s", "", 2.0, 2.0),
        ("fuel_rate", "kg/h", "", 3.6, 1.0),
        ("fuel_rate", "g/h", "", 3600.0, 1.0),
        // 3.6 l/h = 1 cm³/s; × 0.75 g/cm³ = 0.75 g/s.
        ("fuel_rate", "l/h", d, 3.6, 0.75),
        ("fuel_rate", "L/h", d, 7.2, 1.5),
        ("fuel_rate", "l/min", d, 0.06, 0.75),
        ("fuel_rate", "mL/s", d, 2.0, 1.5),
        ("fuel_rate", "cm3/s", d, 2.0, 1.5),
        ("fuel_rate", "cm³/s", d, 4.0, 3.0),
        ("co2_rate", "kg/h", "", 36.0, 10.0),
        ("engine_speed", "rpm", "", 3000.0, 100.0 * std::f64::consts::PI),
        ("engine_speed", "1/min", "", 60.0, 2.0 * std::f64::consts::PI),
        ("engine_speed", "RPM", "", 30.0, std::f64::consts::PI),
        ("battery_power", "kW", "", 1.5, 1500.0),
        ("battery_power", "KW", "", 2.0, 2000.0),
        ("coolant_temp", "K", "", 373.15, 100.0),
        ("coolant_temp", "degF", "", 212.0, 100.0),
        ("coolant_temp", "°C", "", 90.0, 90.0),
        ("soc", "%", "", 55.0, 0.55),
        ("accel_pedal", "%", "", 40.0, 0.4),
        ("accel_pedal", "1", "", 0.25, 0.25),
        ("grade", "%", "", 100.0, std::f64::consts::FRAC_PI_4),
        ("elevation", "ft", "", 1000.0, 304.8),
    ];
    for (ch, unit, extra, raw, want) in cases {
        let got = import_unit(ch, unit, extra, *raw).unwrap_or_else(|e| panic!("{ch} in {unit}: {e}"));
        assert!(
            (got - want).abs() <= 1e-9 * want.abs().max(1.0),
            "{ch} {raw} {unit}: {got}, want {want}"
        );
    }
    // Speed in the other units (the speed column itself).
    for (unit, raw, want) in [("mph", 10.0, 4.4704), ("m/s", 3.0, 3.0), ("kph", 36.0, 10.0)] {
        let map = format!(
            r#"(dataset: "u", time: (column: "t", unit: "s"), align_max_lag_s: 0.0,
                channels: [(channel: speed, column: "v", unit: "{unit}")])"#
        );
        let map = columns::parse("u.ron", &map).unwrap();
        let csv: String = std::iter::once("t,v\n".to_string())
            .chain((0..5).map(|k| format!("{k},{raw}\n")))
            .collect();
        let v = import_text("u", "u.csv", &csv, &map, 1.0)
            .unwrap()
            .get(Channel::Speed)
            .unwrap()[2];
        assert!((v - want).abs() < 1e-12, "{raw} {unit}: {v}");
    }
}

#[test]
fn a_volume_flow_without_a_density_and_an_unknown_unit_are_refused() {
    let e = import_unit("fuel_rate", "l/h", "", 1.0).unwrap_err();
    assert!(e.contains("density_g_per_cm3") && e.contains("fuel_rate"), "{e}");
    let e = import_unit("fuel_rate", "gal/h", "", 1.0).unwrap_err();
    assert!(e.contains("`gal/h`") && e.contains("l/h"), "{e}");
}

/// Implausible values are reported on import with the run, the channel,
/// the first time and value, and how many steps; plausible ones are not.
#[test]
fn implausible_values_are_warned_about() {
    let map = columns::parse(
        "p.ron",
        r#"(dataset: "p", time: (column: "t", unit: "s"), align_max_lag_s: 0.0, channels: [
            (channel: speed, column: "v", unit: "km/h"),
            (channel: battery_current, column: "i", unit: "A"),
            (channel: fuel_rate, column: "f", unit: "l/h", density_g_per_cm3: 0.745),
        ])"#,
    )
    .unwrap();
    let mut csv = String::from("t,v,i,f\n");
    for k in 0..=20 {
        let v = if k == 7 { 420.0 } else { 50.0 };
        let i = if k >= 12 { 2600.0 } else { 40.0 };
        csv += &format!("{k},{v},{i},5\n");
    }
    let run = import_text("r", "r.csv", &csv, &map, 1.0).unwrap();
    let w = run.warnings.join("\n");
    assert_eq!(run.warnings.len(), 2, "{w}");
    assert!(
        w.contains("`speed` reads 420.0 km/h at 7.0 s") && w.contains("(1 step out of 21)"),
        "{w}"
    );
    assert!(
        w.contains("`battery_current` reads 2600.0 A at 12.0 s") && w.contains("(9 steps out of 21)"),
        "{w}"
    );
    // 5 l/h of fuel is plausible.
    assert!(!w.contains("fuel_rate"));
}

/// A derived channel: accessory power = battery power − motor A − motor B,
/// computed per row before units and resampling; a term's missing column
/// and a map giving both or neither source are errors naming the channel.
#[test]
fn a_derived_channel_is_the_sum_of_its_scaled_columns() {
    let map = columns::parse(
        "d.ron",
        r#"(dataset: "d", time: (column: "t", unit: "s"), channels: [
            (channel: speed, column: "v", unit: "km/h"),
            (channel: battery_power, column: "p_batt", unit: "kW"),
            (channel: aux_power, sum: [("p_batt", 1.0), ("p_a", -1.0), ("p_b", -1.0)], unit: "kW"),
        ])"#,
    )
    .unwrap();
    let mut text = String::from("t,v,p_batt,p_a,p_b\n");
    for k in 0..20 {
        text += &format!("{k},{},{},{},{}\n", 30 + k, 10.0 + k as f64, 6.0, 2.5 + 0.1 * k as f64);
    }
    let run = import_text("d", "d.csv", &text, &map, 1.0).unwrap();
    let aux = run.get(Channel::AuxPower).unwrap();
    for (k, a) in aux.iter().enumerate() {
        // 10 + k − 6 − (2.5 + 0.1 k) kW = 1.5 + 0.9 k kW
        let want = (1.5 + 0.9 * k as f64) * 1000.0;
        assert!((a - want).abs() < 1e-6, "step {k}: {a} W, want {want} W");
    }
    let missing = import_text("d", "d.csv", &text.replace(",p_b\n", ",p_c\n"), &map, 1.0).unwrap_err();
    assert!(missing.to_string().contains("`p_b`"), "{missing}");
    for bad in [
        r#"(channel: aux_power, column: "p_a", sum: [("p_a", 1.0)], unit: "kW")"#,
        r#"(channel: aux_power, unit: "kW")"#,
        r#"(channel: aux_power, sum: [("", 1.0)], unit: "kW")"#,
    ] {
        let text = format!(
            r#"(dataset: "d", time: (column: "t", unit: "s"), channels: [(channel: speed, column: "v", unit: "km/h"), {bad}])"#
        );
        let e = columns::parse("d.ron", &text).unwrap_err();
        assert!(e.to_string().contains("aux_power"), "{bad}: {e}");
    }
}
