//! The dual-motor BEV (`vehicles/bev_awd.ron`, composition `bev_p4`) with its
//! strategy (`strategies/bev_awd.ems`): the energy balance closes and the car
//! follows the cycles; the front machine drives alone at light load and the
//! rear e-axle joins above the power threshold with about the rear's load
//! share; both axles recuperate; and the second machine and its mass cost
//! energy against the single-motor car it is built from.

use crate::common::vehicles::{mutant, passes_and_rejects, run_bundled, run_vm, RunOpts};
use emsc::sim::trace::col;

const STEM: &str = "bev_awd";
const RPM: f64 = std::f64::consts::PI / 30.0;

#[test]
fn the_energy_balance_closes_and_it_follows_the_cycles() {
    for cycle in ["nedc", "wltc3b", "us06"] {
        let r = run_bundled(STEM, cycle, None);
        let s = &r.summary;
        println!(
            "{cycle}: {:.2} kWh/100 km, audit {:.1e}, {:.3} of {:.3} km",
            s.elec_kwh_per_100km, s.energy_audit.residual_rel, s.distance_km, s.target_distance_km
        );
        assert!(s.energy_audit.residual_rel < 0.005, "{cycle}");
        assert!((s.distance_km / s.target_distance_km - 1.0).abs() < 0.01, "{cycle}");
    }
}

/// Shares of positive machine work by the rear, below and above the
/// strategy's 30 kW threshold (wheel power request), and the rear's
/// recuperated energy, on `cycle`.
fn rear_shares(strategy: Option<&emsc::diag::SourceFile>, cycle: &str) -> (f64, f64, f64) {
    let r = run_vm(
        STEM,
        strategy,
        &emsc::cycle::bundled(cycle).unwrap(),
        &RunOpts::default(),
    );
    let t = &r.trace;
    let (mut lo, mut hi) = ([0.0f64; 2], [0.0f64; 2]);
    let mut rear_regen_j = 0.0;
    let wheel_r = 0.315;
    for k in 0..t.n {
        let at = |c| t.column(c)[k];
        let front = at(col::P2_TORQUE_NM) * at(col::P2_SPEED_RPM) * RPM;
        let rear = at(col::P4_TORQUE_NM) * at(col::P4_SPEED_RPM) * RPM;
        let p_req = at(col::WHEEL_TORQUE_REQ_NM) * at(col::SPEED_KMH) / 3.6 / wheel_r;
        if rear < 0.0 {
            rear_regen_j -= rear * 0.1;
        }
        let bin = if p_req < 25e3 {
            &mut lo
        } else if p_req > 36e3 {
            &mut hi
        } else {
            continue;
        };
        bin[0] += rear.max(0.0);
        bin[1] += front.max(0.0) + rear.max(0.0);
    }
    (lo[0] / lo[1], hi[0] / hi[1], rear_regen_j / 3.6e6)
}

#[test]
fn the_rear_joins_above_the_threshold_with_its_load_share_and_recuperates() {
    let (lo, hi, regen) = rear_shares(None, "us06");
    println!("US06: rear share of traction work {lo:.3} below 25 kW, {hi:.3} above 36 kW; rear regen {regen:.3} kWh");
    assert!(lo < 0.01, "the rear works below the threshold: {lo}");
    // 45 % of the wheel torque; the rear reduction's and machines' losses move it a little.
    assert!((0.38..0.52).contains(&hi), "rear share above the threshold {hi}");
    assert!(regen > 0.05, "rear regen {regen} kWh");
}

/// The share check above catches a strategy that never uses the rear, and
/// one that uses it at every load.
#[test]
fn the_share_check_rejects_mutants() {
    let check = |src: Option<&emsc::diag::SourceFile>| {
        let (lo, hi, _) = rear_shares(src, "us06");
        let seen = format!("rear share {lo:.3} below, {hi:.3} above");
        if lo < 0.01 && (0.38..0.52).contains(&hi) {
            Ok(seen)
        } else {
            Err(seen)
        }
    };
    passes_and_rejects(
        check,
        &[
            (
                "no rear traction",
                mutant(STEM, "param rear_share   : 1  = 0.45;", "param rear_share   : 1  = 0;"),
            ),
            (
                "the rear at every load",
                mutant(
                    STEM,
                    "param p_both       : kW = 30 kW;",
                    "param p_both       : kW = -1000 kW;",
                ),
            ),
        ],
    );
}

#[test]
fn the_second_machine_costs_energy_against_the_single_motor_car() {
    let c = emsc::cycle::bundled("wltc3b").unwrap();
    let awd = run_vm(STEM, None, &c, &RunOpts::default()).summary.elec_kwh_per_100km;
    let fwd = run_vm("bev_compact", None, &c, &RunOpts::default())
        .summary
        .elec_kwh_per_100km;
    println!(
        "WLTC: {awd:.2} kWh/100 km dual motor, {fwd:.2} single ({:+.1} %)",
        100.0 * (awd / fwd - 1.0)
    );
    // 90 kg more and a second machine's losses: more, but not a different car.
    assert!(awd > fwd && awd < 1.12 * fwd);
}
