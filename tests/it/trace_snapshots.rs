//! Simulated traces of every bundled vehicle with its `.ems` strategy over
//! NEDC and WLTC 3b: the JSON summary and a decimated trace (≤ 200 rows,
//! 3 decimals) as insta snapshots, plus class plausibility of CO2 and
//! electric consumption. Review a change here like a change of results.

use crate::common::vehicles::run_bundled;
use emsc::sim::trace::col;
use std::fmt::Write;

const VEHICLES: [&str; 10] = [
    "v1_p0_mhev",
    "v2_p0p2_phev",
    "v3_p2_phev",
    "bev_compact",
    "conv_gasoline",
    "p2p4_phev",
    "series_rex",
    "prius_c_split",
    "bev_awd",
    "p0p3_phev",
];

/// Round every float of a JSON value to 3 decimals (stable snapshots).
fn round3(v: &mut serde_json::Value) {
    match v {
        serde_json::Value::Number(n) => {
            if let Some(x) = n.as_f64() {
                if !n.is_i64() && !n.is_u64() {
                    let r = (x * 1000.0).round() / 1000.0;
                    *v = serde_json::json!(if r == 0.0 { 0.0 } else { r });
                }
            }
        }
        serde_json::Value::Array(a) => a.iter_mut().for_each(round3),
        serde_json::Value::Object(o) => o.values_mut().for_each(round3),
        _ => {}
    }
}

fn decimated(t: &emsc::sim::trace::Trace) -> String {
    let mut cols: Vec<(&str, usize)> = vec![
        ("time_s", col::TIME_S),
        ("speed_kmh", col::SPEED_KMH),
        ("wheel_torque_req_nm", col::WHEEL_TORQUE_REQ_NM),
        ("engine_torque_nm", col::ENGINE_TORQUE_NM),
        ("engine_speed_rpm", col::ENGINE_SPEED_RPM),
        ("p0_torque_nm", col::P0_TORQUE_NM),
        ("p2_torque_nm", col::P2_TORQUE_NM),
        ("battery_current_a", col::BATTERY_CURRENT_A),
        ("soc_pct", col::SOC_PCT),
        ("co2_rate_gps", col::CO2_RATE_GPS),
        ("mode", col::MODE),
    ];
    if t.machines.p4 {
        cols.insert(7, ("p4_torque_nm", col::P4_TORQUE_NM));
    }
    let n = t.column(0).len();
    let stride = n.div_ceil(199);
    let mut out = cols.iter().map(|c| c.0).collect::<Vec<_>>().join(",");
    out.push('\n');
    for k in (0..n).step_by(stride) {
        let row: Vec<String> = cols
            .iter()
            .map(|&(name, c)| {
                if name == "mode" {
                    t.mode_at(k).name().to_string()
                } else {
                    let x = t.column(c)[k];
                    let s = format!("{x:.3}");
                    if s == "-0.000" {
                        "0.000".into()
                    } else {
                        s
                    }
                }
            })
            .collect();
        let _ = writeln!(out, "{}", row.join(","));
    }
    out
}

fn run(stem: &str, cycle: &str) -> emsc::sim::SimResult {
    run_bundled(stem, cycle, None)
}

#[test]
fn traces_of_every_vehicle_on_nedc_and_wltc() {
    for stem in VEHICLES {
        for cycle in ["nedc", "wltc3b"] {
            let r = run(stem, cycle);
            let mut summary = serde_json::to_value(&r.summary).unwrap();
            round3(&mut summary);
            let text = format!(
                "{}\n----- decimated trace\n{}",
                serde_json::to_string_pretty(&summary).unwrap(),
                decimated(&r.trace)
            );
            insta::assert_snapshot!(format!("{stem}__{cycle}"), text);
        }
    }
}

#[test]
fn consumption_is_plausible_for_each_class() {
    // (vehicle, cycle, CO2 g/km range, electric kWh/100 km range) from the default SOC.
    type Range = (f64, f64);
    let cases: [(&str, &str, Range, Range); 18] = [
        ("v1_p0_mhev", "nedc", (110.0, 160.0), (-2.0, 2.0)),
        ("v1_p0_mhev", "wltc3b", (120.0, 175.0), (-2.0, 2.0)),
        ("v2_p0p2_phev", "nedc", (0.0, 60.0), (8.0, 20.0)),
        ("v2_p0p2_phev", "wltc3b", (0.0, 80.0), (8.0, 22.0)),
        ("v3_p2_phev", "nedc", (0.0, 60.0), (12.0, 25.0)),
        ("v3_p2_phev", "wltc3b", (0.0, 80.0), (12.0, 27.0)),
        ("bev_compact", "nedc", (0.0, 0.0), (11.0, 18.0)),
        ("bev_compact", "wltc3b", (0.0, 0.0), (13.0, 21.0)),
        ("conv_gasoline", "nedc", (125.0, 180.0), (-0.1, 0.1)),
        ("conv_gasoline", "wltc3b", (130.0, 190.0), (-0.1, 0.1)),
        // A 2.1 t SUV from 90 % SOC: all-electric on both cycles.
        ("p2p4_phev", "nedc", (0.0, 60.0), (12.0, 24.0)),
        ("p2p4_phev", "wltc3b", (0.0, 80.0), (14.0, 27.0)),
        // The same SUV with its machine on the gearbox output: electric on the
        // NEDC, the engine only in the WLTC's extra-high phase.
        ("p0p3_phev", "nedc", (0.0, 60.0), (12.0, 24.0)),
        ("p0p3_phev", "wltc3b", (0.0, 80.0), (14.0, 27.0)),
        // A city car from 90 % SOC: a BEV until its range extender starts.
        ("series_rex", "nedc", (0.0, 0.0), (10.0, 18.0)),
        ("series_rex", "wltc3b", (0.0, 0.0), (11.0, 20.0)),
        // A full hybrid from its default SOC, started at 16 °C.
        ("prius_c_split", "nedc", (80.0, 130.0), (-3.0, 3.0)),
        ("prius_c_split", "wltc3b", (90.0, 140.0), (-3.0, 3.0)),
    ];
    for (stem, cycle, co2, el) in cases {
        let s = run(stem, cycle).summary;
        println!(
            "{stem:14} {cycle:7} CO2 {:6.1} g/km  electric {:6.2} kWh/100 km  max speed error {:.2} km/h",
            s.co2_g_per_km, s.elec_kwh_per_100km, s.max_speed_error_kmh
        );
        assert!(
            (co2.0..=co2.1).contains(&s.co2_g_per_km),
            "{stem} {cycle}: CO2 {:.1} g/km outside {co2:?}",
            s.co2_g_per_km
        );
        assert!(
            (el.0..=el.1).contains(&s.elec_kwh_per_100km),
            "{stem} {cycle}: {:.2} kWh/100 km outside {el:?}",
            s.elec_kwh_per_100km
        );
        assert!(
            s.max_speed_error_kmh <= 2.0,
            "{stem} {cycle}: max speed error {:.2} km/h",
            s.max_speed_error_kmh
        );
    }
}
