//! `--procedure wltp-ovc`: charge-depleting cycles until the break-off, the
//! charge-sustaining test and the utility-factor weighting (docs/wltp.md).

use crate::common::vehicles::{compile, vehicle_and_strategy};
use emsc::sim::wltp::{ovc_procedure, utility_factor, REEC_LIMIT};

fn ovc(stem: &str) -> emsc::sim::wltp::OvcReport {
    let (v, src) = vehicle_and_strategy(stem);
    let mut vm = compile(&v, &src, 0.1);
    let plant = emsc::sim::Plant::from_spec(&v.spec, &Default::default())
        .unwrap()
        .with_initial_soc(1.0);
    ovc_procedure(&plant, &emsc::cycle::bundled("wltc3b").unwrap(), &mut vm, 0.1, None, 10).unwrap()
}

#[test]
fn v3_procedure_finds_the_break_off_and_weights_by_utility_factor() {
    let r = ovc("v3_p2_phev");
    print!("{}", r.to_text());
    assert!(r.break_off_reached);
    let conf = r.cd_test.last().unwrap();
    assert!(conf.reec < REEC_LIMIT, "confirmation cycle REEC {}", conf.reec);
    assert!(r.cd_test[..r.n_cd_cycles]
        .iter()
        .rev()
        .skip(1)
        .all(|c| c.reec >= REEC_LIMIT));
    // ≈ 9.3 kWh usable at ≈ 190 Wh/km: the engine first runs after 45-55 km.
    assert!(
        (40.0..=60.0).contains(&r.electric_range_km),
        "electric range {:.1} km",
        r.electric_range_km
    );
    assert!((r.uf_sum - utility_factor(r.cd_range_km)).abs() < 1e-12);
    assert!(r.weighted_co2_g_per_km < 0.5 * r.cs_co2_g_per_km);
    assert!(
        (110.0..=170.0).contains(&r.cs_co2_g_per_km),
        "CS CO2 {:.1}",
        r.cs_co2_g_per_km
    );
    assert!(
        r.cs_battery_kwh.abs() < 0.5,
        "CS test not charge-sustaining: {:+.3} kWh",
        r.cs_battery_kwh
    );
}

#[test]
fn v2_procedure_runs_and_is_consistent() {
    let r = ovc("v2_p0p2_phev");
    print!("{}", r.to_text());
    assert!(r.break_off_reached && r.n_cd_cycles >= 1);
    let w: f64 = r.cd_test[..r.n_cd_cycles]
        .iter()
        .map(|c| c.utility_factor * c.co2_g_per_km)
        .sum::<f64>()
        + (1.0 - r.uf_sum) * r.cs_co2_g_per_km;
    assert!((w - r.weighted_co2_g_per_km).abs() < 1e-9);
}

/// The series method (docs/wltp.md, "Battery balance"): V3's CS NEDC from
/// 13 %, which charges the battery, corrected to zero balance.
#[test]
fn cs_correction_moves_the_co2_along_the_battery_balance_to_zero() {
    use emsc::sim::cs_correction::{cs_correction, CsCorrectionError};
    let (v, src) = vehicle_and_strategy("v3_p2_phev");
    let mut vm = compile(&v, &src, 0.1);
    let opts = emsc::sim::PlantOptions {
        road_load: emsc::sim::RoadLoadSet::Nedc,
        ..Default::default()
    };
    let plant = emsc::sim::Plant::from_spec(&v.spec, &opts).unwrap();
    let cycle = emsc::cycle::bundled("nedc").unwrap().resample(0.1).unwrap();
    let c = cs_correction(&plant, &cycle, &mut vm, 13.0).unwrap();
    print!("{}", c.to_text());
    // The run's own figure is the plain run's.
    let own = emsc::sim::simulate(&plant.with_initial_soc(0.13), &cycle, &mut vm, &Default::default());
    assert_eq!(c.co2_uncorrected_g_per_km, own.summary.co2_g_per_km);
    assert!((c.ec_dc_wh_per_km - 10.0 * own.summary.elec_kwh_per_100km).abs() < 1e-12);
    // From 13 % the strategy charges towards its aim: corrected lower.
    assert!(c.ec_dc_wh_per_km < 0.0 && c.co2_corrected_g_per_km < c.co2_uncorrected_g_per_km);
    // What a battery Wh is worth in CO2: at least what an engine that
    // turned half the fuel's heat into extra work would burn for it (no car
    // engine's marginal efficiency reaches 50 %), at most three times the
    // engine's best point (202 g/kWh) through machine and battery.
    let diesel = emsc::physics::engine::Fuel::Diesel;
    let co2_per_wh = diesel.co2_per_fuel() * 3600.0 / diesel.lhv_j_per_g();
    let (lo, hi) = (co2_per_wh / 0.5, 3.0 * 0.202 * diesel.co2_per_fuel());
    assert!(
        (lo..hi).contains(&-c.k_co2),
        "K_CO2 {} outside {lo:.3}..{hi:.3}",
        c.k_co2
    );
    // Zero balance lies between the series' nearest charging and
    // discharging tests, and so does its CO2.
    assert!(c.straddles_zero && c.r2 > 0.99, "{c:?}");
    let charged = c
        .series
        .iter()
        .filter(|p| p.ec_dc_wh_per_km <= 0.0)
        .max_by(|a, b| a.ec_dc_wh_per_km.total_cmp(&b.ec_dc_wh_per_km))
        .unwrap();
    let drawn = c
        .series
        .iter()
        .filter(|p| p.ec_dc_wh_per_km > 0.0)
        .min_by(|a, b| a.ec_dc_wh_per_km.total_cmp(&b.ec_dc_wh_per_km))
        .unwrap();
    assert!(
        drawn.co2_g_per_km < c.co2_corrected_g_per_km && c.co2_corrected_g_per_km < charged.co2_g_per_km,
        "{} not between {} and {}",
        c.co2_corrected_g_per_km,
        drawn.co2_g_per_km,
        charged.co2_g_per_km
    );
    // V1's 0.15 kWh battery: ±2 points move its balance too little for a
    // slope, and it says so instead of dividing by almost nothing.
    let (v1, src1) = vehicle_and_strategy("v1_p0_mhev");
    let mut vm1 = compile(&v1, &src1, 0.1);
    let p1 = emsc::sim::Plant::from_spec(&v1.spec, &Default::default()).unwrap();
    let wltc = emsc::cycle::bundled("wltc3b").unwrap().resample(0.1).unwrap();
    let e = cs_correction(&p1, &wltc, &mut vm1, 50.0).unwrap_err();
    assert!(matches!(e, CsCorrectionError::FlatSeries { .. }), "{e}");
}

#[test]
fn cs_correction_of_the_ovc_procedure_weights_the_corrected_cs_test() {
    // At the default step: with 0.5 s steps V3's CS test starts at its 6 %
    // floor, where every start SOC of the series forces the engine alike and
    // there is no slope to correct along (refused, as it should be).
    let (v, src) = vehicle_and_strategy("v3_p2_phev");
    let mut vm = compile(&v, &src, 0.1);
    let plant = emsc::sim::Plant::from_spec(&v.spec, &Default::default())
        .unwrap()
        .with_initial_soc(1.0);
    let cycle = emsc::cycle::bundled("wltc3b").unwrap();
    let mut r = ovc_procedure(&plant, &cycle, &mut vm, 0.1, None, 10).unwrap();
    r.correct_cs(&plant, &cycle.resample(0.1).unwrap(), &mut vm).unwrap();
    let c = r.cs_correction.as_ref().unwrap();
    // The series' own run is the procedure's CS test.
    assert_eq!(c.co2_uncorrected_g_per_km, r.cs_co2_g_per_km);
    let w = r.weighted_co2_corrected_g_per_km.unwrap();
    let expect = r.weighted_co2_g_per_km + (1.0 - r.uf_sum) * (c.co2_corrected_g_per_km - r.cs_co2_g_per_km);
    assert!(
        (w - expect).abs() < 1e-9 && (w - r.weighted_co2_g_per_km).abs() < 2.0,
        "{w} vs {}",
        r.weighted_co2_g_per_km
    );
}

/// `emsc run VEHICLE --cycle nedc --cs-correction`: exit code, stdout empty,
/// stderr as one line of words (miette's frame characters dropped).
fn corrected_run(vehicle: &str) -> (Option<i32>, bool, String) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_emsc"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(["run", vehicle, "--cycle", "nedc", "--cs-correction"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr)
        .split_whitespace()
        .filter(|w| *w != "│")
        .collect::<Vec<_>>()
        .join(" ");
    (out.status.code(), out.stdout.is_empty(), err)
}

#[test]
fn cs_correction_without_a_traction_battery_or_an_engine_is_refused() {
    let (code, quiet, err) = corrected_run("vehicles/conv_gasoline.ron");
    assert_eq!((code, quiet), (Some(1), true), "{err}");
    assert!(
        err.contains("--cs-correction") && err.contains("no traction battery"),
        "{err}"
    );
    let (code, quiet, err) = corrected_run("vehicles/bev_compact.ron");
    assert_eq!((code, quiet), (Some(1), true), "{err}");
    assert!(err.contains("no engine"), "{err}");
}
