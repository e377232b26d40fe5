//! Vehicle 3 (P2 plug-in hybrid) with its `.ems` strategy reproduces the
//! behaviour observed on test (`docs/strategies.md` §3).

use crate::common::vehicles::{engine_on_below, mutant, passes_and_rejects, run_vm, RunOpts};
use emsc::diag::SourceFile;
use emsc::sim::trace::col;
use emsc::sim::RoadLoadSet;

fn wltc() -> emsc::cycle::Cycle {
    emsc::cycle::bundled("wltc3b").unwrap()
}

#[test]
fn charge_depleting_until_9_3_kwh_then_sustaining_6_to_15_pct() {
    // Consecutive WLTCs from a full battery until the engine first starts.
    let r = run_vm(
        "v3_p2_phev",
        None,
        &wltc().repeat(5),
        &RunOpts {
            soc0: Some(1.0),
            ..Default::default()
        },
    );
    let t = &r.trace;
    let on = t.column(col::ENGINE_ON);
    let first = on
        .iter()
        .position(|x| *x > 0.5)
        .expect("the engine never started in 5 WLTCs");
    let e_used = t.column(col::BATTERY_ENERGY_USED_KWH)[first];
    let soc = t.column(col::SOC_PCT);
    println!(
        "first engine start at t = {:.1} s, {e_used:.2} kWh used, SOC {:.1} %",
        t.column(col::TIME_S)[first],
        soc[first]
    );
    assert!(
        (e_used - 9.3).abs() <= 0.5,
        "first engine start after {e_used:.2} kWh, expected 9.3 ± 0.5"
    );
    let (lo, hi) = soc[first..]
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), x| (a.min(*x), b.max(*x)));
    println!("SOC after the first start: {lo:.2} .. {hi:.2} %");
    assert!(lo >= 6.0 && hi <= 15.0, "CS SOC left 6-15 %: {lo:.2} .. {hi:.2}");
}

#[test]
fn nedc_charge_depleting_from_66_pct_ends_near_45_pct_engine_off() {
    let r = run_vm(
        "v3_p2_phev",
        None,
        &emsc::cycle::bundled("nedc").unwrap(),
        &RunOpts {
            soc0: Some(0.66),
            road_load: RoadLoadSet::Nedc,
            ..Default::default()
        },
    );
    let end = r.summary.soc_end_pct;
    println!(
        "NEDC CD: SOC 66 → {end:.2} %, engine starts {}",
        r.summary.engine_starts
    );
    assert!(
        r.trace.column(col::ENGINE_ON).iter().all(|x| *x < 0.5),
        "engine ran in CD NEDC"
    );
    assert!((end - 45.0).abs() <= 4.0, "end SOC {end:.2} %, expected 45 ± 4");
}

/// A CS WLTC from the aim (13 %): the SOC back within 2 points at the end
/// and inside the CS window 6-15 % all the way; no engine below 20 km/h;
/// the engine charging the battery by load-point shift for 5 minutes at least.
fn charge_sustaining_wltc(strategy: Option<&SourceFile>) -> Result<String, String> {
    let r = run_vm(
        "v3_p2_phev",
        strategy,
        &wltc(),
        &RunOpts {
            soc0: Some(0.13),
            ..Default::default()
        },
    );
    let s = &r.summary;
    let d = s.soc_end_pct - s.soc_start_pct;
    let soc = r.trace.column(col::SOC_PCT);
    let (lo, hi) = soc
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), x| (a.min(*x), b.max(*x)));
    let (n, first) = engine_on_below(&r.trace, 20.0);
    // Load-point shift: the engine charging the battery while it drives.
    let dt = r.trace.column(col::TIME_S)[1] - r.trace.column(col::TIME_S)[0];
    let charging_s = r
        .trace
        .column(col::MODE)
        .iter()
        .filter(|m| emsc::hcu::Mode::from_code(**m) == Some(emsc::hcu::Mode::Charge))
        .count() as f64
        * dt;
    let seen = format!(
        "SOC {:.2} → {:.2} % (Δ {d:+.2}, {lo:.2} .. {hi:.2} %), {} engine starts, {n} steps with the engine on below 20 km/h, {charging_s:.0} s of load-point shift, CO2 {:.1} g/km",
        s.soc_start_pct, s.soc_end_pct, s.engine_starts, s.co2_g_per_km
    );
    if d.abs() > 2.0 {
        return Err(format!("ΔSOC over 2 points: {seen}"));
    }
    if lo < 6.0 || hi > 15.0 {
        return Err(format!("SOC left the CS window 6-15 %: {seen}"));
    }
    if n > 0 {
        return Err(format!("engine on below 20 km/h (first at {first:?} s): {seen}"));
    }
    // 712 s as shipped; a strategy without it still shows about 76 s of
    // "charge" in the one-step transients of the split.
    if charging_s < 300.0 {
        return Err(format!("under 5 minutes of load-point shift: {seen}"));
    }
    Ok(seen)
}

#[test]
fn charge_sustaining_wltc_keeps_soc_and_ev_below_20_kmh() {
    passes_and_rejects(
        charge_sustaining_wltc,
        &[
            (
                "no load-point shift",
                mutant(
                    "v3_p2_phev",
                    "clamp((soc_aim - soc) / 4 %, 0, 1.5)",
                    "clamp((soc_aim - soc) / 4 %, 0, 0)",
                ),
            ),
            (
                "the engine kept on when slow",
                mutant(
                    "v3_p2_phev",
                    "on prio 1 first_gear || too_slow -> EngineStop;",
                    "on prio 1 first_gear -> EngineStop;",
                ),
            ),
        ],
    );
}

/// A ramp test at constant speed: `v_kmh` on a grade rising slowly from 0
/// to `grade_max` (20 % for the V3 sweep), so the driver's pedal sweeps up
/// while the speed holds (or, when the powertrain runs out, falls).
pub fn pedal_sweep_cycle(v_kmh: f64, grade_max: f64) -> emsc::cycle::Cycle {
    let n = 401;
    let time: Vec<f64> = (0..n).map(|i| i as f64).collect();
    let speed: Vec<f64> = time.iter().map(|t| (v_kmh / 3.6) * (t / 30.0).min(1.0)).collect();
    let mut c = emsc::cycle::Cycle::from_speed_trace("pedal_sweep", time.clone(), speed);
    c.grade_rad = time
        .iter()
        .map(|t| (grade_max * ((t - 60.0) / 330.0).clamp(0.0, 1.0)).atan())
        .collect();
    c
}

/// V3 over the 80 km/h pedal sweep from 90 % SOC in `user_mode`.
fn pedal_sweep_run(strategy: Option<&SourceFile>, user_mode: f64) -> emsc::sim::SimResult {
    run_vm(
        "v3_p2_phev",
        strategy,
        &pedal_sweep_cycle(80.0, 0.20),
        &RunOpts {
            soc0: Some(0.9),
            user_mode,
            ..Default::default()
        },
    )
}

/// The pedal sweep in Hybrid: the engine starts between 50 and 70 % pedal,
/// then engine and motor share the load (both drive, together what the
/// gearbox input asks). Returns what it saw, or why it fails.
fn pedal_sweep_start_and_sharing(strategy: Option<&SourceFile>) -> Result<String, String> {
    let r = pedal_sweep_run(strategy, 0.0);
    let t = &r.trace;
    let on = t.column(col::ENGINE_ON);
    let k = on
        .iter()
        .position(|x| *x > 0.5)
        .ok_or("engine never started in the sweep")?;
    let pedal = t.column(col::PEDAL)[k] * 100.0;
    if !(50.0..=70.0).contains(&pedal) {
        return Err(format!("engine started at {pedal:.1} % pedal"));
    }
    // The last 60 s (grade 16-20 %, 80 km/h): the mean engine and motor
    // torques, and the input torque the driver asks of the gearbox.
    let n = on.len();
    let tail = n - 600..n;
    let mean = |c: usize| tail.clone().map(|k| t.column(c)[k]).sum::<f64>() / tail.len() as f64;
    let (eng, mot) = (mean(col::ENGINE_TORQUE_NM), mean(col::P2_TORQUE_NM));
    let seen = format!(
        "start at pedal {pedal:.1} % ({:.1} km/h); last 60 s: engine {eng:.0} Nm, motor {mot:.0} Nm, sum {:.0} Nm",
        t.column(col::SPEED_KMH)[k],
        eng + mot
    );
    if tail.clone().any(|k| on[k] < 0.5) {
        return Err(format!("the engine stopped on the grade: {seen}"));
    }
    // Sharing: the engine near its 400 Nm (the study's figure), the motor
    // carrying at least a fifth of the load.
    if (eng - 400.0).abs() > 40.0 || mot < 0.2 * (eng + mot) {
        return Err(format!("engine and motor do not share the load: {seen}"));
    }
    Ok(seen)
}

#[test]
fn constant_80_kmh_pedal_sweep_starts_engine_between_50_and_70_pct_then_shares_the_load() {
    passes_and_rejects(
        pedal_sweep_start_and_sharing,
        &[(
            "motor idle in Hybrid",
            mutant("v3_p2_phev", "p2_trq = trq_in - prev(eng_trq);", "p2_trq = 0 Nm;"),
        )],
    );
}

/// EV mode on the same sweep: electric until kick-down (pedal ≥ 95 %),
/// where Hybrid starts the engine near 60 % pedal.
fn ev_mode_electric_until_kickdown(strategy: Option<&SourceFile>) -> Result<String, String> {
    let r = pedal_sweep_run(strategy, 1.0);
    let t = &r.trace;
    let (on, crank, pedal) = (
        t.column(col::ENGINE_ON),
        t.column(col::ENGINE_CRANKING),
        t.column(col::PEDAL),
    );
    let Some(k) = (0..on.len()).find(|&k| on[k] > 0.5 || crank[k] > 0.5) else {
        return Ok("engine never started".into());
    };
    // The request that started it: within the second before the crank.
    let p = pedal[k.saturating_sub(10)..=k].iter().fold(0.0f64, |a, b| a.max(*b));
    if p < 0.95 {
        return Err(format!("EV mode started the engine at {:.1} % pedal", 100.0 * p));
    }
    Ok(format!("engine started at kick-down ({:.1} % pedal)", 100.0 * p))
}

#[test]
fn ev_mode_stays_electric_until_kick_down() {
    passes_and_rejects(
        ev_mode_electric_until_kickdown,
        &[("EV button ignored", mutant("v3_p2_phev", "&& !user_ev)", ")"))],
    );
}

#[test]
fn user_modes_esave_and_charge() {
    let c = wltc();
    let run = |mode: f64, soc: f64| {
        run_vm(
            "v3_p2_phev",
            None,
            &c,
            &RunOpts {
                soc0: Some(soc),
                user_mode: mode,
                ..Default::default()
            },
        )
    };
    // EV mode: `ev_mode_stays_electric_until_kick_down` (on a manoeuvre where
    // Hybrid starts the engine; on this WLTC from 60 % Hybrid never does).
    // E-Save: the SOC is held near where it was when E-Save was selected.
    let save = run(2.0, 0.6);
    let d = save.summary.soc_end_pct - save.summary.soc_start_pct;
    println!(
        "E-Save: SOC {:.1} → {:.1} % ({} starts, CO2 {:.1} g/km)",
        save.summary.soc_start_pct, save.summary.soc_end_pct, save.summary.engine_starts, save.summary.co2_g_per_km
    );
    assert!(d.abs() <= 4.0, "E-Save moved the SOC by {d:+.1} points");
    // Charge: the engine charges the battery while driving.
    let ch = run(3.0, 0.3);
    println!(
        "Charge: SOC {:.1} → {:.1} %",
        ch.summary.soc_start_pct, ch.summary.soc_end_pct
    );
    assert!(ch.summary.soc_end_pct > ch.summary.soc_start_pct + 3.0);
    // Hybrid (default) at the same SOC depletes.
    let hy = run(0.0, 0.6);
    assert!(hy.summary.soc_end_pct < 0.6 * 100.0 - 20.0);
}
