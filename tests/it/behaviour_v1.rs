//! Vehicle 1 (48 V P0 mild hybrid) with its `.ems` strategy (`docs/strategies.md` §1).

use crate::common::vehicles::{mutant, passes_and_rejects, run_vm, RunOpts};
use emsc::diag::SourceFile;
use emsc::sim::trace::col;

/// The strategy's charge-sustaining SOC target over speed (strategies/v1_p0_mhev.ems).
fn soc_target_pct(v_kmh: f64) -> f64 {
    let (x, y) = (
        [0.0, 40.0, 60.0, 90.0, 100.0, 120.0, 300.0],
        [45.0, 39.0, 39.0, 18.0, 18.0, 9.0, 9.0],
    );
    emsc::sema::ops::lookup1(&x, &y, v_kmh, false)
}

fn wltc() -> emsc::sim::SimResult {
    wltc_with(None)
}

fn wltc_with(strategy: Option<&SourceFile>) -> emsc::sim::SimResult {
    run_vm(
        "v1_p0_mhev",
        strategy,
        &emsc::cycle::bundled("wltc3b").unwrap(),
        &RunOpts {
            soc0: Some(0.4),
            ..Default::default()
        },
    )
}

/// Over the WLTC the BSG recuperates, the strategy asks it to down to the
/// calibrated 10 km/h and never below (where it acts as a plain brake and the
/// friction brakes stop the car). The request is what is judged: the
/// vehicle's own regen window fades the BSG out below 15 km/h as well, so
/// the delivered torque alone would not tell a strategy without the cut-off.
fn regen_only_above_the_calibrated_speed(strategy: Option<&SourceFile>) -> Result<String, String> {
    let r = wltc_with(strategy);
    let t = &r.trace;
    let (v, req, p0, p0_req) = (
        t.column(col::SPEED_KMH),
        t.column(col::WHEEL_TORQUE_REQ_NM),
        t.column(col::P0_TORQUE_NM),
        t.column(col::P0_REQ_TORQUE_NM),
    );
    let regen = (0..v.len()).filter(|&k| req[k] < 0.0 && p0[k] < -0.5).count();
    let asks = |k: usize| req[k] < 0.0 && p0_req[k] < -0.5;
    let low: Vec<usize> = (0..v.len()).filter(|&k| asks(k) && v[k] < 10.0).collect();
    // Just above the cut-off it does ask (the vehicle's window fades it in).
    let near = (0..v.len())
        .filter(|&k| asks(k) && (10.0..15.0).contains(&v[k]))
        .count();
    let seen = format!(
        "{regen} regen steps, {} steps asking regen below 10 km/h, {near} at 10-15 km/h",
        low.len()
    );
    if regen == 0 {
        return Err(format!("the BSG never recuperated: {seen}"));
    }
    if near == 0 {
        return Err(format!("no regen asked just above the 10 km/h cut-off: {seen}"));
    }
    if let Some(&k) = low.first() {
        return Err(format!(
            "BSG regen asked below 10 km/h from t = {:.1} s: {seen}",
            t.column(col::TIME_S)[k]
        ));
    }
    Ok(seen)
}

#[test]
fn no_regen_below_the_calibrated_speed() {
    passes_and_rejects(
        regen_only_above_the_calibrated_speed,
        &[
            (
                "no cut-off speed",
                mutant(
                    "v1_p0_mhev",
                    "param v_regen_min    : km/h = 10 km/h;",
                    "param v_regen_min    : km/h = 0 km/h;",
                ),
            ),
            (
                "cut-off at 30 km/h",
                mutant(
                    "v1_p0_mhev",
                    "param v_regen_min    : km/h = 10 km/h;",
                    "param v_regen_min    : km/h = 30 km/h;",
                ),
            ),
            (
                "no recuperation",
                mutant(
                    "v1_p0_mhev",
                    "param v_regen_min    : km/h = 10 km/h;",
                    "param v_regen_min    : km/h = 300 km/h;",
                ),
            ),
        ],
    );
}

#[test]
fn boost_only_above_40_pct_pedal_and_at_steady_speed_only_up_to_40_kmh() {
    let r = wltc();
    let t = &r.trace;
    let (v, vt, pedal, p0, mode) = (
        t.column(col::SPEED_KMH),
        t.column(col::TARGET_SPEED_KMH),
        t.column(col::PEDAL),
        t.column(col::P0_TORQUE_NM),
        t.column(col::MODE),
    );
    let dt = t.column(col::TIME_S)[1] - t.column(col::TIME_S)[0];
    let mut boost_steps = 0;
    for k in 1..v.len() - 1 {
        if p0[k] > 0.5 {
            boost_steps += 1;
            if t.column(col::ENGINE_CRANKING)[k] > 0.5 {
                continue; // the BSG starting the engine is not a boost
            }
            assert_eq!(
                emsc::hcu::Mode::from_code(mode[k]),
                Some(emsc::hcu::Mode::Boost),
                "BSG motoring outside boost at step {k}"
            );
            assert!(
                pedal[k] > 0.40 - 1e-9 || pedal[k - 1] > 0.40,
                "boost at {:.0} % pedal, t = {:.1} s",
                pedal[k] * 100.0,
                k as f64 * dt
            );
            let a_target = (vt[k + 1] - vt[k]) / 3.6 / dt;
            let steady = a_target.abs() < 0.1;
            assert!(!steady || v[k] <= 40.5, "boost at constant {:.1} km/h", v[k]);
        }
    }
    println!("V1 WLTC: {boost_steps} boost steps");
    assert!(boost_steps > 0, "the BSG never boosted over the WLTC");
}

/// Boost steps at the constant target speed of the pedal sweep up to a 45 %
/// grade (steep enough that the engine alone cannot hold the speed), and
/// those of them above 42 km/h (the strategy's limit is on the vehicle's
/// speed: a car that slows below 40 km/h on the grade may boost again).
fn steady_boost_steps(strategy: Option<&SourceFile>, v_kmh: f64) -> (usize, usize) {
    let r = run_vm(
        "v1_p0_mhev",
        strategy,
        &crate::behaviour_v3::pedal_sweep_cycle(v_kmh, 0.45),
        &RunOpts {
            soc0: Some(0.4),
            ..Default::default()
        },
    );
    let t = &r.trace;
    let (mode, vt, v) = (
        t.column(col::MODE),
        t.column(col::TARGET_SPEED_KMH),
        t.column(col::SPEED_KMH),
    );
    let boost: Vec<usize> = (0..mode.len())
        .filter(|&k| vt[k] >= v_kmh - 1e-9 && emsc::hcu::Mode::from_code(mode[k]) == Some(emsc::hcu::Mode::Boost))
        .collect();
    let fast = boost.iter().filter(|&&k| v[k] > 42.0).count();
    (boost.len(), fast)
}

#[test]
fn at_steady_speed_boost_only_up_to_40_kmh() {
    // Up a rising grade at a constant 30 km/h the BSG helps the engine; at a
    // constant 60 km/h it does not (the study: boost at constant speed only
    // up to about 40 km/h).
    let ((at30, _), (at60, at60_fast)) = (steady_boost_steps(None, 30.0), steady_boost_steps(None, 60.0));
    println!(
        "steep ramp at steady speed: {at30} boost steps at 30 km/h; at 60 km/h {at60_fast} above 42 km/h ({at60} in all, once slowed below 40 km/h)"
    );
    assert!(at30 > 0, "no boost up the grade at a steady 30 km/h");
    assert_eq!(at60_fast, 0, "boost at a steady 60 km/h");
    // A strategy whose steady-speed limit is gone (100 km/h) boosts at 60 km/h.
    let no_limit = mutant(
        "v1_p0_mhev",
        "v_boost_steady : km/h = 40 km/h;",
        "v_boost_steady : km/h = 100 km/h;",
    );
    let (_, m) = steady_boost_steps(Some(&no_limit), 60.0);
    println!("mutant (steady-speed boost limit 100 km/h): {m} boost steps above 42 km/h");
    assert!(m > 0);
}

/// The SOC stays within the BSG's usable window over the WLTC. (Whether it
/// follows the speed-dependent target is `soc_settles_on_the_speed_target`:
/// over the WLTC a SOC held flat at 40 % is closer to the target on
/// average than the strategy's, so the mean deviation decides nothing.)
#[test]
fn soc_stays_within_its_window_over_the_wltc() {
    let r = wltc();
    let t = &r.trace;
    let (v, soc) = (t.column(col::SPEED_KMH), t.column(col::SOC_PCT));
    let n = v.len();
    let dev: f64 = (0..n).map(|k| (soc[k] - soc_target_pct(v[k])).abs()).sum::<f64>() / n as f64;
    let (lo, hi) = soc
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), x| (a.min(*x), b.max(*x)));
    println!(
        "V1 WLTC: SOC {lo:.1} .. {hi:.1} %, mean |SOC − target| = {dev:.1} points, CO2 {:.1} g/km",
        r.summary.co2_g_per_km
    );
    assert!(lo > 5.0 && hi < 75.0, "SOC left 5-75 %: {lo:.1} .. {hi:.1}");
}

/// Steady driving from 25 % SOC, long enough for the SOC to settle: at
/// 50 km/h (target 39 %) the BSG charges up to the target and holds it; at
/// 120 km/h (target 9 %) it does not charge. A SOC held anywhere, or a
/// target that does not fall with speed, fails one of the two.
fn soc_settles_on_the_speed_target(strategy: Option<&SourceFile>) -> Result<String, String> {
    let end = |v_kmh: f64, dur: f64| {
        let c = emsc::cycle::constant_speed("steady", v_kmh / 3.6, dur, 30.0);
        let r = run_vm(
            "v1_p0_mhev",
            strategy,
            &c,
            &RunOpts {
                soc0: Some(0.25),
                ..Default::default()
            },
        );
        (r.summary.soc_start_pct, r.summary.soc_end_pct)
    };
    let (s50, e50) = end(50.0, 900.0);
    let (s120, e120) = end(120.0, 300.0);
    let seen = format!("50 km/h: SOC {s50:.1} → {e50:.1} % (target 39); 120 km/h: {s120:.1} → {e120:.1} % (target 9)");
    if (e50 - 39.0).abs() > 3.0 {
        return Err(format!("SOC does not settle on the 50 km/h target: {seen}"));
    }
    if e120 > s120 + 0.5 {
        return Err(format!("SOC charged above the 120 km/h target: {seen}"));
    }
    Ok(seen)
}

#[test]
fn soc_settles_on_the_speed_dependent_target_at_steady_speed() {
    passes_and_rejects(
        soc_settles_on_the_speed_target,
        &[
            (
                "target 40 % at every speed",
                mutant(
                    "v1_p0_mhev",
                    "data = [45, 39, 39, 18, 18, 9, 9];",
                    "data = [40, 40, 40, 40, 40, 40, 40];",
                ),
            ),
            (
                "no charge torque",
                mutant(
                    "v1_p0_mhev",
                    "trq_charge_max : Nm   = 12 Nm;",
                    "trq_charge_max : Nm   = 0 Nm;",
                ),
            ),
        ],
    );
}
