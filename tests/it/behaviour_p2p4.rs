//! The P2+P4 plug-in hybrid with its `.ems` strategy
//! (`strategies/p2p4_phev.ems`): the rear e-axle launches the car, shares
//! E-drive and regeneration with the P2, boosts in Hybrid, is not cut off by
//! shifts, and every run's energy balance closes with it. Each check is
//! shown to reject a strategy that gets that behaviour wrong.

use crate::common::vehicles::{mutant, passes_and_rejects, run_vm, time_to_110, RunOpts};
use emsc::diag::SourceFile;
use emsc::sim::trace::col;

const STEM: &str = "p2p4_phev";
/// The e-axle ratio of the vehicle file (and the strategy's `i_p4`).
const I_P4: f64 = 11.0;
const ETA_P4: f64 = 0.96;

fn wltc() -> emsc::cycle::Cycle {
    emsc::cycle::bundled("wltc3b").unwrap()
}

fn cd_wltc(strategy: Option<&SourceFile>) -> emsc::sim::SimResult {
    run_vm(STEM, strategy, &wltc(), &RunOpts::default())
}

/// Wheel torque of the e-axle for machine torque `t`.
fn p4_wheel(t: f64) -> f64 {
    if t >= 0.0 {
        t * I_P4 * ETA_P4
    } else {
        t * I_P4 / ETA_P4
    }
}

/// Driving steps in E-drive with a real request that neither machine
/// saturates: (speed, P4 share of the powertrain wheel torque).
fn ev_shares(r: &emsc::sim::SimResult) -> Vec<(f64, f64)> {
    let t = &r.trace;
    let (v, on, whl, t4, t4_req, t2, t2_req) = (
        t.column(col::SPEED_KMH),
        t.column(col::ENGINE_ON),
        t.column(col::WHEEL_TORQUE_NM),
        t.column(col::P4_TORQUE_NM),
        t.column(col::P4_REQ_TORQUE_NM),
        t.column(col::P2_TORQUE_NM),
        t.column(col::P2_REQ_TORQUE_NM),
    );
    (0..v.len())
        .filter(|&k| {
            on[k] < 0.5
                && whl[k] > 150.0
                && v[k] > 1.0
                && (t4[k] - t4_req[k]).abs() < 0.5
                && (t2[k] - t2_req[k]).abs() < 0.5
        })
        .map(|k| (v[k], p4_wheel(t4[k]) / whl[k]))
        .collect()
}

#[test]
fn the_rear_axle_launches_alone_then_shares_e_drive() {
    let check = |s: Option<&SourceFile>| -> Result<String, String> {
        let r = cd_wltc(s);
        let shares = ev_shares(&r);
        let launch: Vec<f64> = shares.iter().filter(|(v, _)| *v < 18.0).map(|x| x.1).collect();
        let cruise: Vec<f64> = shares.iter().filter(|(v, _)| *v > 25.0).map(|x| x.1).collect();
        let mean = |x: &[f64]| x.iter().sum::<f64>() / x.len().max(1) as f64;
        let seen = format!(
            "launch below 18 km/h: {} steps, P4 share {:.3}; E-drive above 25 km/h: {} steps, P4 share {:.3}",
            launch.len(),
            mean(&launch),
            cruise.len(),
            mean(&cruise)
        );
        // The gearbox path loses a few per cent, so the P4 share of the
        // wheel torque sits a little above its share of the request.
        if launch.len() < 300 || mean(&launch) < 0.95 {
            return Err(format!("the rear axle does not launch alone: {seen}"));
        }
        if cruise.len() < 1000 || !(0.45..=0.6).contains(&mean(&cruise)) {
            return Err(format!("E-drive is not shared half and half: {seen}"));
        }
        Ok(seen)
    };
    passes_and_rejects(
        check,
        &[
            (
                "no rear-axle launch",
                mutant(
                    STEM,
                    "param v_rear_launch   : km/h = 20 km/h;",
                    "param v_rear_launch   : km/h = 0 km/h;",
                ),
            ),
            (
                "front-only E-drive",
                mutant(
                    STEM,
                    "param rear_share_ev   : 1    = 0.5;",
                    "param rear_share_ev   : 1    = 0;",
                ),
            ),
        ],
    );
}

#[test]
fn both_axles_recuperate_and_the_balance_closes() {
    let check = |s: Option<&SourceFile>| -> Result<String, String> {
        let r = cd_wltc(s);
        let t = &r.trace;
        let dt = 0.1;
        let (p2, p4) = (t.column(col::P2_ELEC_POWER_W), t.column(col::P4_ELEC_POWER_W));
        let regen = |p: &[f64]| -p.iter().filter(|x| **x < 0.0).sum::<f64>() * dt / 3.6e6;
        let (r2, r4) = (regen(p2), regen(p4));
        let a = &r.summary.energy_audit;
        let seen = format!(
            "recuperated P2 {r2:.3} kWh, P4 {r4:.3} kWh; P4 loss {:?} kJ; audit residual {:.1e}",
            a.losses.p4_motor_inverter_kj, a.residual_rel
        );
        if a.residual_rel > 1e-4 {
            return Err(format!("the energy balance does not close: {seen}"));
        }
        if !matches!(a.losses.p4_motor_inverter_kj, Some(l) if l > 0.0) {
            return Err(format!("no P4 loss in the audit: {seen}"));
        }
        if r4 < 0.3 * (r2 + r4) {
            return Err(format!("the rear axle recuperates little: {seen}"));
        }
        Ok(seen)
    };
    passes_and_rejects(
        check,
        &[(
            "front-only regeneration",
            mutant(
                STEM,
                "param rear_share_regen: 1    = 0.5;",
                "param rear_share_regen: 1    = 0;",
            ),
        )],
    );
}

/// A shift interrupts the torque into the gearbox, not the e-axle's.
#[test]
fn shifts_do_not_interrupt_the_e_axle() {
    let r = cd_wltc(None);
    let t = &r.trace;
    let (f, t4, t4_req, t2, t2_req) = (
        t.column(col::SHIFT_FACTOR),
        t.column(col::P4_TORQUE_NM),
        t.column(col::P4_REQ_TORQUE_NM),
        t.column(col::P2_TORQUE_NM),
        t.column(col::P2_REQ_TORQUE_NM),
    );
    let shifting: Vec<usize> = (0..f.len())
        .filter(|&k| f[k] < 0.99 && t4_req[k] > 5.0 && t2_req[k] > 5.0)
        .collect();
    println!("{} steps shifting under load", shifting.len());
    assert!(shifting.len() > 20, "too few shifts under load to judge");
    for &k in &shifting {
        assert!(
            (t4[k] - t4_req[k]).abs() < 1e-9 * t4_req[k].abs().max(1.0),
            "step {k}: P4 {} of {} requested during a shift",
            t4[k],
            t4_req[k]
        );
        assert!(t2[k] < 0.99 * t2_req[k], "step {k}: the P2 is not interrupted");
    }
}

/// Full load from 50 km/h: the engine runs and the rear axle drives too
/// (all-wheel boost). Here the battery's power limit, not the P2, bounds the
/// electric share, so the rear axle mostly moves that power to the other
/// axle: the car is no slower with it, and only a little faster.
#[test]
fn the_rear_axle_boosts_at_full_load() {
    let time_to = |s: Option<&SourceFile>| time_to_110(STEM, s, col::P4_TORQUE_NM);
    let (with, boost_s) = time_to(None);
    let (without, none_s) = time_to(Some(&mutant(
        STEM,
        "else clamp((trq_whl_req - trq_eng_max * i_total) / i_p4, 0 Nm, trq_p4_max);",
        "else 0 Nm;",
    )));
    println!(
        "50 → 110 km/h: {with:.1} s with rear boost ({boost_s:.1} s boosting), {without:.1} s without ({none_s:.1} s)"
    );
    assert!(boost_s > 2.0, "the rear axle boosted only {boost_s:.1} s");
    assert!(none_s == 0.0, "the mutant still boosts");
    assert!(with <= without, "{with:.1} s with boost against {without:.1} s without");
}

/// Charge sustaining on a WLTC: the SOC stays near its aim and the engine
/// stays off below the stop speed (away from a kick-down).
#[test]
fn charge_sustaining_wltc_holds_soc_and_stops_the_engine_when_slow() {
    let r = run_vm(
        STEM,
        None,
        &wltc(),
        &RunOpts {
            soc0: Some(0.15),
            ..Default::default()
        },
    );
    let s = &r.summary;
    let soc = r.trace.column(col::SOC_PCT);
    let lo = soc.iter().copied().fold(f64::MAX, f64::min);
    println!(
        "CS WLTC: SOC {:.2} → {:.2} % (min {lo:.2}), CO2 {:.1} g/km, {} starts",
        s.soc_start_pct, s.soc_end_pct, s.co2_g_per_km, s.engine_starts
    );
    assert!((s.soc_end_pct - s.soc_start_pct).abs() < 2.0);
    assert!(lo > 7.0, "SOC fell to {lo:.2} %");
    let (bad, first) = crate::common::vehicles::engine_on_below(&r.trace, 20.0);
    assert_eq!(bad, 0, "engine on below 20 km/h for {bad} steps (first at {first:?} s)");
}
