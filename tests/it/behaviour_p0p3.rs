//! The P0+P3 plug-in hybrid (`vehicles/p0p3_phev.ron`, composition `p0p3`)
//! with its strategy (`strategies/p0p3_phev.ems`): it follows the cycles and
//! its energy balance closes; E-drive is the P3 alone with the clutch open;
//! the P0 starts the engine while the P3 keeps the wheels driven; a shift
//! does not cut the P3; in charge sustaining the P3 takes the load-point
//! shift's charge and the SOC holds; at full load the P3 boosts. Each
//! strategy check is shown to reject a strategy that gets it wrong.

use crate::common::vehicles::{mutant, passes_and_rejects, run_bundled, run_vm, time_to_110, RunOpts};
use emsc::diag::SourceFile;
use emsc::sim::trace::col;

const STEM: &str = "p0p3_phev";
/// The P3's ratio to the wheels (`p3.ratio` × the final drive; the strategy's `i_p3`).
const I_P3: f64 = 3.4375 * 3.2;
/// Its reduction's and the final drive's efficiencies.
const ETA_P3: f64 = 0.96 * 0.98;

fn wltc() -> emsc::cycle::Cycle {
    emsc::cycle::bundled("wltc3b").unwrap()
}

/// Charge sustaining: WLTC from 15 % SOC.
fn cs_wltc(s: Option<&SourceFile>) -> emsc::sim::SimResult {
    run_vm(
        STEM,
        s,
        &wltc(),
        &RunOpts {
            soc0: Some(0.15),
            ..Default::default()
        },
    )
}

/// Wheel torque of the P3 for machine torque `t`.
fn p3_wheel(t: f64) -> f64 {
    if t >= 0.0 {
        t * I_P3 * ETA_P3
    } else {
        t * I_P3 / ETA_P3
    }
}

#[test]
fn it_follows_the_cycles_and_the_balance_closes() {
    for (cycle, soc0) in [
        ("nedc", None),
        ("wltc3b", None),
        ("wltc3b", Some(0.15)),
        ("us06", Some(0.15)),
    ] {
        let r = run_bundled(STEM, cycle, soc0);
        let s = &r.summary;
        println!(
            "{cycle} from {:.0} %: CO2 {:.1} g/km, {:.2} kWh/100 km, max speed error {:.2} km/h, audit {:.1e}, P3 loss {:?} kJ",
            s.soc_start_pct,
            s.co2_g_per_km,
            s.elec_kwh_per_100km,
            s.max_speed_error_kmh,
            s.energy_audit.residual_rel,
            s.energy_audit.losses.p3_motor_inverter_kj
        );
        assert!(s.energy_audit.residual_rel < 1e-4, "{cycle}");
        assert!(s.max_speed_error_kmh < 2.0, "{cycle}");
        assert!((s.distance_km / s.target_distance_km - 1.0).abs() < 0.005, "{cycle}");
        assert!(s.energy_audit.losses.p3_motor_inverter_kj.is_some_and(|l| l > 0.0));
    }
}

/// E-drive on a charge-depleting WLTC: with the engine off and the clutch
/// open the wheels get the P3's torque and nothing else, in every gear the
/// box happens to hold; braking, the P3 recuperates.
#[test]
fn e_drive_is_the_p3_alone_and_it_recuperates() {
    let check = |s: Option<&SourceFile>| -> Result<String, String> {
        let r = run_vm(STEM, s, &wltc(), &RunOpts::default());
        let t = &r.trace;
        let (on, k0, whl, t3, gear, p3) = (
            t.column(col::ENGINE_ON),
            t.column(col::CLUTCH_CLOSED),
            t.column(col::WHEEL_TORQUE_NM),
            t.column(col::P3_TORQUE_NM),
            t.column(col::GEAR),
            t.column(col::P3_ELEC_POWER_W),
        );
        let ev: Vec<usize> = (0..t.n)
            .filter(|&k| on[k] < 0.5 && k0[k] < 0.5 && whl[k] > 50.0)
            .collect();
        let exact = ev
            .iter()
            .filter(|&&k| (whl[k] - p3_wheel(t3[k])).abs() < 1e-9 * whl[k])
            .count();
        let mut gears: Vec<u8> = ev.iter().map(|&k| gear[k] as u8).collect();
        gears.sort();
        gears.dedup();
        let regen_kwh = -p3.iter().filter(|x| **x < 0.0).sum::<f64>() * 0.1 / 3.6e6;
        let seen = format!(
            "{} E-drive steps, {exact} with the wheel torque the P3's, gears {gears:?}; P3 recuperated {regen_kwh:.3} kWh; distance {:.3} of {:.3} km",
            ev.len(),
            r.summary.distance_km,
            r.summary.target_distance_km
        );
        if ev.len() < 5000 || exact != ev.len() || gears.len() < 4 {
            return Err(format!("E-drive is not the P3 alone: {seen}"));
        }
        if regen_kwh < 0.5 {
            return Err(format!("the P3 does not recuperate: {seen}"));
        }
        Ok(seen)
    };
    passes_and_rejects(
        check,
        &[
            (
                "no P3 in E-drive",
                mutant(
                    STEM,
                    "output p3_trq   : Nm   = p3_alone;",
                    "output p3_trq   : Nm   = 0 Nm;",
                ),
            ),
            (
                "no regeneration",
                mutant(
                    STEM,
                    "signal p3_alone   = clamp(trq_whl_req / i_p3, trq_p3_min, trq_p3_max);",
                    "signal p3_alone   = clamp(trq_whl_req / i_p3, 0 Nm, trq_p3_max);",
                ),
            ),
        ],
    );
}

/// Engine starts: the P0 cranks (the plant's starter is the P0) while the
/// P3 keeps giving the driver's request at the wheels.
#[test]
fn the_p0_starts_the_engine_while_the_p3_drives() {
    let check = |s: Option<&SourceFile>| -> Result<String, String> {
        let r = cs_wltc(s);
        let t = &r.trace;
        let (crank, t0, req, whl) = (
            t.column(col::ENGINE_CRANKING),
            t.column(col::P0_TORQUE_NM),
            t.column(col::WHEEL_TORQUE_REQ_NM),
            t.column(col::WHEEL_TORQUE_NM),
        );
        let cranking: Vec<usize> = (0..t.n).filter(|&k| crank[k] > 0.5).collect();
        let p0_cranks = cranking.iter().filter(|&&k| t0[k] > 5.0).count();
        let driving: Vec<usize> = cranking.iter().copied().filter(|&k| req[k] > 200.0).collect();
        let held = driving.iter().filter(|&&k| whl[k] > 0.9 * req[k]).count();
        let seen = format!(
            "{} starts, {} cranking steps, {p0_cranks} with the P0 cranking; {} with a request over 200 N·m, {held} of them with ≥ 90 % of it at the wheels",
            r.summary.engine_starts,
            cranking.len(),
            driving.len()
        );
        if r.summary.engine_starts < 5 || p0_cranks != cranking.len() {
            return Err(format!("the P0 does not start the engine: {seen}"));
        }
        if driving.len() < 10 || held * 10 < driving.len() * 9 {
            return Err(format!("the wheels lose their torque during starts: {seen}"));
        }
        Ok(seen)
    };
    passes_and_rejects(
        check,
        &[(
            "P3 off while the engine starts",
            mutant(
                STEM,
                "    mode = #engine_start;",
                "    mode = #engine_start;\n    p3_trq = 0 Nm;",
            ),
        )],
    );
}

/// A shift cuts the engine's torque through the box, not the P3's.
#[test]
fn shifts_do_not_cut_the_p3() {
    let r = cs_wltc(None);
    let t = &r.trace;
    let (f, t3, t3_req, te, te_req) = (
        t.column(col::SHIFT_FACTOR),
        t.column(col::P3_TORQUE_NM),
        t.column(col::P3_REQ_TORQUE_NM),
        t.column(col::ENGINE_TORQUE_NM),
        t.column(col::ENGINE_REQ_TORQUE_NM),
    );
    let shifting: Vec<usize> = (0..f.len())
        .filter(|&k| f[k] < 0.99 && t3_req[k].abs() > 5.0 && te_req[k] > 5.0)
        .collect();
    println!("{} steps shifting with engine and P3 torque", shifting.len());
    assert!(shifting.len() > 20, "too few shifts under load to judge");
    for &k in &shifting {
        assert!(
            (t3[k] - t3_req[k]).abs() < 1e-9 * t3_req[k].abs(),
            "step {k}: P3 {} of {} requested during a shift",
            t3[k],
            t3_req[k]
        );
        assert!(te[k] < 0.99 * te_req[k], "step {k}: the engine is not interrupted");
    }
}

/// Charge sustaining on a WLTC: the SOC holds near its aim with the P3
/// taking the load-point shift's charge, and the engine stays off below the
/// stop speed.
#[test]
fn charge_sustaining_holds_soc_with_the_p3_charging() {
    let check = |s: Option<&SourceFile>| -> Result<String, String> {
        let r = cs_wltc(s);
        let sm = &r.summary;
        let t = &r.trace;
        let (on, t3, soc) = (
            t.column(col::ENGINE_ON),
            t.column(col::P3_TORQUE_NM),
            t.column(col::SOC_PCT),
        );
        let lo = soc.iter().copied().fold(f64::MAX, f64::min);
        let charging = (0..t.n).filter(|&k| on[k] > 0.5 && t3[k] < -5.0).count() as f64 * 0.1;
        let (bad, first) = crate::common::vehicles::engine_on_below(t, 20.0);
        let seen = format!(
            "SOC {:.2} → {:.2} % (min {lo:.2}), P3 charging {charging:.0} s with the engine on, CO2 {:.1} g/km, engine on below 20 km/h {bad} steps (first {first:?} s)",
            sm.soc_start_pct, sm.soc_end_pct, sm.co2_g_per_km
        );
        if (sm.soc_end_pct - sm.soc_start_pct).abs() > 1.5 || lo < 10.0 {
            return Err(format!("the SOC is not sustained: {seen}"));
        }
        if charging < 100.0 {
            return Err(format!("the P3 does not take the load-point shift: {seen}"));
        }
        if bad > 0 {
            return Err(format!("the engine runs when slow: {seen}"));
        }
        Ok(seen)
    };
    passes_and_rejects(
        check,
        &[(
            "no load-point shift",
            mutant(
                STEM,
                "then clamp(trq_in + trq_lps(clamp(gear, 1, 8), min(trq_whl_req, 4000 Nm)) * clamp((soc_aim - soc) / 4 %, 0, 1.5), 0 Nm, trq_eng_max)",
                "then clamp(trq_in, 0 Nm, trq_eng_max)",
            ),
        )],
    );
}

/// Full load from 50 km/h: the engine runs and the P3 adds what the engine
/// cannot give, so the car gets to 110 km/h sooner than without the boost.
#[test]
fn the_p3_boosts_at_full_load() {
    let time_to = |s: Option<&SourceFile>| time_to_110(STEM, s, col::P3_TORQUE_NM);
    let (with, boost_s) = time_to(None);
    let (without, none_s) = time_to(Some(&mutant(
        STEM,
        "p3_trq = clamp((trq_whl_req - prev(eng_trq) * i_total) / i_p3, trq_p3_min, trq_p3_max);",
        "p3_trq = clamp((trq_whl_req - prev(eng_trq) * i_total) / i_p3, trq_p3_min, 0 Nm);",
    )));
    println!(
        "50 → 110 km/h: {with:.1} s with P3 boost ({boost_s:.1} s boosting), {without:.1} s without ({none_s:.1} s)"
    );
    assert!(boost_s > 2.0, "the P3 boosted only {boost_s:.1} s");
    assert!(none_s == 0.0, "the mutant still boosts");
    assert!(
        with < without - 0.5,
        "{with:.1} s with boost against {without:.1} s without"
    );
}
