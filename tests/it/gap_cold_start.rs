//! Cold start on the ANL D3 2018 Camry (measured/anl_camry): base = the hot
//! UDDS, target = the cold FTP-75 (bags 1-2 are a UDDS from a 22 °C start,
//! bag 3 a hot start after the 10-minute soak).
//!
//! The vehicle models its engine hot (no cold map, vehicles/anl_camry.ron)
//! and the 10-minute soak is a key-off window of the column map. The fuel
//! gap must be localised to the warm-up window (coolant < 70 °C) and
//! `cold_start` selected first, judged on alternate 60 s blocks of the one
//! cold run (never on the blocks it was fitted on).
//!
//! Second case: the CO2MPAS demo hybrid (below).
use crate::gap_support::*;
use emsc::gap::{diagnose, Config, Input};

#[test]
fn anl_camry_cold_ftp_against_hot_udds() {
    let spec = spec("anl_camry");
    let make = factory("anl_camry", &spec);
    let m = map("anl_camry");
    let base = runs("anl_camry", &m, |f| f.starts_with("61811012"));
    let target = runs("anl_camry", &m, |f| f.starts_with("61811011"));
    assert_eq!((base.len(), target.len()), (1, 1));
    let input = Input {
        spec: &spec,
        make: &make,
        base,
        target,
        holdout: vec![],
    };
    let r = sound(diagnose(&input, &Config::default()).unwrap());
    assert_base_fit_physical(&r);
    println!("{}", r.to_text());
    assert_eq!(r.primary_channel, "fuel_rate");
    let warm_up = r
        .r#where
        .iter()
        .find(|w| w.channel == "fuel_rate" && w.dimension == "warm_up" && w.bin.starts_with("warm-up"))
        .expect("a warm-up bin");
    let warm = r
        .r#where
        .iter()
        .find(|w| w.channel == "fuel_rate" && w.dimension == "warm_up" && w.bin == "warm")
        .expect("a warm bin");
    let cs = r
        .effects
        .iter()
        .find(|e| e.name == "cold_start")
        .expect("cold_start evaluated");
    println!(
        "ANL Camry cold FTP vs hot UDDS: base (UDDS) |error| {:.1} % -> {:.1} %; FTP gap before {:+.1} %, after {:+.1} %; \
         warm-up (coolant < 70 °C) residual {:+.1} g (share {:+.0} %, time {:.0} %), warm {:+.1} g (share {:+.0} %); \
         cold_start: selected {}, held-out gain {:.1} %, c = {:.3} g/s ({:.1} g over the FTP); selected {:?}",
        r.base_fit.before.energy_rel_error_mean_abs * 100.0,
        r.base_fit.after.energy_rel_error_mean_abs * 100.0,
        r.gap.target.before.mean_rel_error * 100.0,
        r.gap.target.after.mean_rel_error * 100.0,
        warm_up.residual,
        warm_up.share_of_error * 100.0,
        warm_up.share_of_time * 100.0,
        warm.residual,
        warm.share_of_error * 100.0,
        cs.selected,
        cs.cv_gain * 100.0,
        cs.params[0].1,
        cs.per_run.first().map(|p| p.value).unwrap_or(f64::NAN),
        r.selected
    );
    // Where: the measured fuel exceeds the model in the warm-up window, which
    // holds most of the FTP's fuel residual in a sixth of its time.
    assert!(warm_up.residual > 20.0, "{warm_up:?}");
    assert!(warm_up.share_of_error > 0.5, "{warm_up:?}");
    assert!(warm_up.share_of_time < 0.3, "{warm_up:?}");
    // Why: cold_start is named first, with a plausible cold excess (g/s at
    // 20 °C coolant; the engine's hot idle burns ≈ 0.15 g/s).
    assert_eq!(
        r.selected.first().map(String::as_str),
        Some("cold_start"),
        "{:?}",
        r.selected
    );
    // It removes 40 % of the held-out residual on 60 s windows (51 % at 0.1 s).
    assert!(cs.cv_gain > 0.3, "{cs:?}");
    assert!((0.05..1.0).contains(&cs.params[0].1), "{:?}", cs.params);
    // How much: the held-out FTP fuel gap, each 60 s block replayed with the
    // c fitted on the other blocks only, shrinks 2.7 % → 2.0 % (5.8 → 4.3 %
    // at 0.1 s). What is left is mostly the warm part, where the model burns
    // 14 g more than the car: no cold effect can remove that. (At 0.5 s,
    // where this replay oscillates, it read 4.6 → 2.4 %. Replaying every
    // block with the mean of the two block fits, i.e. close to the all-data
    // fit, gave 0.4 % there: the lower bound fails if that leak returns.)
    let (before, after) = target_gap(&r);
    assert!(after <= 0.8 * before, "{before} -> {after}");
    assert!(
        after > 0.3 * before,
        "held-out figure as good as in-sample: {before} -> {after}"
    );
}

/// The CO2MPAS demo hybrid (measured/co2mpas_hev): one cold WLTC, CO2 known
/// per phase only (spread over each phase by the engine-load reference),
/// replayed with its measured torque split so that the hybrid's control
/// decisions (which the strategy file only approximates) do not mask the
/// engine's warm-up.
#[test]
fn co2mpas_hybrid_cold_wltc() {
    let dt = CO2MPAS_DT;
    let spec = spec("co2mpas_hev");
    let make = factory_dt("co2mpas_hev", &spec, dt);
    let run = co2mpas_run();
    // Base: the warm phases (high, extra-high: coolant 83-97 °C) of the same test.
    let warm = run.window(1022.0, f64::INFINITY).unwrap();
    let input = Input {
        spec: &spec,
        make: &make,
        base: vec![warm],
        target: vec![run],
        holdout: vec![],
    };
    let cfg = Config {
        measured_split: true,
        ..Config::default()
    };
    let r = sound(diagnose(&input, &cfg).unwrap());
    assert_base_fit_physical(&r);
    // The measured split imposes the car's engine state: no decision channel.
    assert!(r.decisions.is_none());
    println!("{}", r.to_text());
    let bin = |b: &str| {
        r.r#where
            .iter()
            .find(|w| w.channel == "co2_rate" && w.dimension == "warm_up" && w.bin.starts_with(b))
            .unwrap_or_else(|| panic!("a {b} bin"))
            .clone()
    };
    let (warm_up, warm) = (bin("warm-up"), bin("warm"));
    let cs = r
        .effects
        .iter()
        .find(|e| e.name == "cold_start")
        .expect("cold_start evaluated");
    println!(
        "CO2MPAS HEV cold WLTC (measured split): base (high + extra-high phases) |error| {:.1} % -> {:.1} % \
         (engine_efficiency {:+.3}); WLTC gap before {:+.1} %, after {:+.1} %; warm-up (coolant < 70 °C) residual \
         {:+.1} g CO2 (share {:+.0} %, time {:.0} %), warm {:+.1} g; cold_start: held-out gain {:.1} %, \
         c = {:.3} g/s; selected {:?}",
        r.base_fit.before.energy_rel_error_mean_abs * 100.0,
        r.base_fit.after.energy_rel_error_mean_abs * 100.0,
        r.base_fit
            .params
            .iter()
            .find(|p| p.effect == "engine_efficiency")
            .map(|p| p.value)
            .unwrap_or(f64::NAN),
        r.gap.target.before.mean_rel_error * 100.0,
        r.gap.target.after.mean_rel_error * 100.0,
        warm_up.residual,
        warm_up.share_of_error * 100.0,
        warm_up.share_of_time * 100.0,
        warm.residual,
        cs.cv_gain * 100.0,
        cs.params[0].1,
        r.selected
    );
    // Where: the CO2 the hot model misses lies in the warm-up window.
    assert!(warm_up.share_of_error > 0.7, "{warm_up:?}");
    assert!(warm_up.residual > 5.0 * warm.residual.abs(), "{warm_up:?} {warm:?}");
    // Why: cold_start first, judged on alternate phases (low + high against
    // medium + extra-high), never on the phases it was fitted on.
    assert_eq!(
        r.selected.first().map(String::as_str),
        Some("cold_start"),
        "{:?}",
        r.selected
    );
    assert!(cs.cv_gain > 0.05, "{cs:?}");
    // How much: the held-out CO2 gap shrinks by at least half (4.8 % → 0.3 %
    // with each block replayed with the value fitted on the other blocks).
    // The warm-up excess is steady enough here that an honest held-out
    // figure comes close to an in-sample one, so this case cannot guard the
    // cross-fitting: the Camry case above does (same code path, fewer than
    // three runs), and `replay::tests` checks the splice itself.
    let (before, after) = target_gap(&r);
    assert!(after <= 0.5 * before, "{before} -> {after}");
    // The replay follows the log: the P2 launches while the engine idles.
    let follow = r
        .import
        .iter()
        .find(|i| i.run == r.runs.target[0])
        .and_then(|i| i.follow.as_ref())
        .expect("a follow check of the target");
    assert!(follow.followed, "{follow:?}");
}

/// The target runs' held-out mean |energy error| before and after the chosen effects.
fn target_gap(r: &emsc::gap::report::Report) -> (f64, f64) {
    (
        r.gap.target.before.energy_rel_error_mean_abs,
        r.gap.target.after.energy_rel_error_mean_abs,
    )
}
