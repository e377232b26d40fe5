//! Vehicle 2 (P0-P2 plug-in hybrid) with its `.ems` strategy (`docs/strategies.md` §2).

use crate::common::vehicles::{engine_on_below, mutant, passes_and_rejects, run_vm, RunOpts};
use emsc::diag::SourceFile;
use emsc::sim::trace::col;

/// A CS WLTC from the aim (10.75 %): the SOC stays in a band around the
/// aim all the way through (not only at the end), its mean near the aim;
/// EV only below 25 km/h; the speed followed.
fn charge_sustaining_wltc(strategy: Option<&SourceFile>) -> Result<String, String> {
    let r = run_vm(
        "v2_p0p2_phev",
        strategy,
        &emsc::cycle::bundled("wltc3b").unwrap(),
        &RunOpts {
            soc0: Some(0.1075),
            ..Default::default()
        },
    );
    let s = &r.summary;
    let d = s.soc_end_pct - s.soc_start_pct;
    let soc = r.trace.column(col::SOC_PCT);
    let (lo, hi) = soc
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), x| (a.min(*x), b.max(*x)));
    let mean = soc.iter().sum::<f64>() / soc.len() as f64;
    let seen = format!(
        "SOC {:.2} → {:.2} % (Δ {d:+.2}), {lo:.2} .. {hi:.2} %, mean {mean:.2} %; {} engine starts, CO2 {:.1} g/km, max speed error {:.2} km/h",
        s.soc_start_pct, s.soc_end_pct, s.engine_starts, s.co2_g_per_km, s.max_speed_error_kmh
    );
    if d.abs() > 2.0 {
        return Err(format!("ΔSOC over 2 points: {seen}"));
    }
    // The band the replica keeps (its electric low phase draws the SOC to
    // 5.7 %; the car is reported "around 10.5-11 %", see docs/strategies.md).
    if lo < 5.0 || hi > 10.75 + 3.0 {
        return Err(format!("SOC left the CS band 5.0 .. 13.75 %: {seen}"));
    }
    if (mean - 10.75).abs() > 2.5 {
        return Err(format!("mean SOC over 2.5 points from the aim: {seen}"));
    }
    let (n, first) = engine_on_below(&r.trace, 25.0);
    if n > 0 {
        return Err(format!("engine on below 25 km/h for {n} steps (first at {first:?} s)"));
    }
    if s.max_speed_error_kmh > 2.0 {
        return Err(format!("speed not followed: {seen}"));
    }
    Ok(seen)
}

#[test]
fn charge_sustaining_wltc_keeps_soc_in_its_band_and_ev_below_25_kmh() {
    // A strategy without SOC feedback in hybrid, or whose hybrid threshold
    // is a full battery's at every SOC, drains the battery.
    passes_and_rejects(
        charge_sustaining_wltc,
        &[
            (
                "no SOC feedback",
                mutant(
                    "v2_p0p2_phev",
                    "k_soc        : Nm/% = 15 Nm/%;",
                    "k_soc        : Nm/% = 0 Nm/%;",
                ),
            ),
            (
                "the full-battery thresholds at every SOC",
                mutant(
                    "v2_p0p2_phev",
                    "soc  = [0, 11, 20, 40, 100];",
                    "soc  = [0, 0.01, 0.02, 0.03, 0.04];",
                ),
            ),
        ],
    );
}

#[test]
fn steady_120_kmh_at_cs_engine_about_90_nm_motor_about_zero() {
    // The study's steady-speed measurement used the vehicle's (NEDC-era) road load.
    let c = emsc::cycle::constant_speed("120", 120.0 / 3.6, 240.0, 40.0);
    let r = run_vm(
        "v2_p0p2_phev",
        None,
        &c,
        &RunOpts {
            soc0: Some(0.1075),
            road_load: emsc::sim::RoadLoadSet::Nedc,
            ..Default::default()
        },
    );
    let t = &r.trace;
    let n = t.column(0).len();
    let tail = (n * 3 / 4)..n; // the last minute, settled
    let mean = |c: usize| tail.clone().map(|k| t.column(c)[k]).sum::<f64>() / tail.len() as f64;
    let (e, m, gear) = (mean(col::ENGINE_TORQUE_NM), mean(col::P2_TORQUE_NM), mean(col::GEAR));
    println!(
        "V2 120 km/h: engine {e:.1} Nm at {:.0} rpm, P2 {m:.1} Nm, P0 {:.1} Nm, gear {gear:.1}",
        mean(col::ENGINE_SPEED_RPM),
        mean(col::P0_TORQUE_NM)
    );
    assert!((e - 90.0).abs() <= 15.0, "engine {e:.1} Nm, expected 90 ± 15");
    assert!(m.abs() <= 10.0, "P2 motor {m:.1} Nm, expected ≈ 0");
}
