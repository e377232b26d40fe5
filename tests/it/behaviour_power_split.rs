//! The power-split Prius c (`vehicles/prius_c_split.ron`) with its strategy
//! (`strategies/prius_c_split.ems`): the planetary's speed constraint holds
//! every step, the energy balance closes, MG1 holds the engine on its line,
//! the car drives electrically at low power once warm; and on the bundled
//! road log (normal operation) its engine-on share and battery power range
//! against the car's.

use crate::common::vehicles::{mutant, passes_and_rejects, run_bundled, run_vm, RunOpts};
use emsc::diag::SourceFile;
use emsc::sim::trace::col;

const STEM: &str = "prius_c_split";
const ZS: f64 = 30.0;
const ZR: f64 = 78.0;

/// Largest |Zs·ω_s + Zr·ω_r − (Zs + Zr)·ω_c| over the run, relative to the
/// largest term of the step.
fn willis_error(t: &emsc::sim::trace::Trace) -> f64 {
    let (s, r, c) = (
        t.column(col::P0_SPEED_RPM),
        t.column(col::P2_SPEED_RPM),
        t.column(col::ENGINE_SPEED_RPM),
    );
    (0..s.len())
        .map(|k| {
            let (a, b, d) = (ZS * s[k], ZR * r[k], (ZS + ZR) * c[k]);
            (a + b - d).abs() / a.abs().max(b.abs()).max(d.abs()).max(1.0)
        })
        .fold(0.0, f64::max)
}

#[test]
fn willis_holds_every_step_and_the_energy_balance_closes() {
    for cycle in ["nedc", "wltc3b"] {
        let r = run_bundled(STEM, cycle, None);
        let s = &r.summary;
        let w = willis_error(&r.trace);
        println!(
            "{cycle}: CO2 {:.1} g/km, SOC {:.1} → {:.1} %, {} starts, Willis error {w:.1e}, audit {:.1e}",
            s.co2_g_per_km, s.soc_start_pct, s.soc_end_pct, s.engine_starts, s.energy_audit.residual_rel
        );
        assert!(w < 1e-9, "{cycle}: Willis error {w:e}");
        assert!(
            s.energy_audit.residual_rel < 0.005,
            "{cycle}: audit {:e}",
            s.energy_audit.residual_rel
        );
        assert!(
            (s.soc_end_pct - s.soc_start_pct).abs() < 5.0,
            "{cycle}: not charge sustaining"
        );
        // MG1 takes the sun's share of the engine torque, Zs/(Zs + Zr), when
        // the engine runs fired (not cranking) at a speed request.
        let t = &r.trace;
        let (on, crank, te, t1) = (
            t.column(col::ENGINE_ON),
            t.column(col::ENGINE_CRANKING),
            t.column(col::ENGINE_TORQUE_NM),
            t.column(col::P0_TORQUE_NM),
        );
        let mut n = 0;
        for k in 0..on.len() {
            if on[k] > 0.5 && crank[k] < 0.5 && te[k] > 1.0 {
                n += 1;
                let want = -te[k] * ZS / (ZS + ZR);
                assert!(
                    (t1[k] - want).abs() < 1e-9 * want.abs().max(1.0),
                    "step {k}: MG1 {} for {want}",
                    t1[k]
                );
            }
        }
        assert!(n > 1000, "{cycle}: the engine hardly ran ({n} steps)");
    }
}

/// Warm, at low power, the car drives on MG2 alone; a strategy that ignores
/// the power threshold runs the engine instead.
/// From the bottom of its SOC window the car still starts its engine (MG1
/// cranks it on the pack's reserve below the window) and drives WLTC,
/// charging back into the window.
#[test]
fn from_the_floor_of_its_window_it_starts_and_drives() {
    let r = run_vm(
        STEM,
        None,
        &emsc::cycle::bundled("wltc3b").unwrap(),
        &RunOpts {
            soc0: Some(0.0),
            ..Default::default()
        },
    );
    let s = &r.summary;
    println!(
        "from the floor: {:.2} of {:.2} km, {} starts, SOC {:.1} → {:.1} %",
        s.distance_km, s.target_distance_km, s.engine_starts, s.soc_true_start_pct, s.soc_true_end_pct
    );
    assert!((s.distance_km / s.target_distance_km - 1.0).abs() < 0.01);
    assert!(s.engine_starts >= 1 && s.soc_true_end_pct > s.soc_true_start_pct + 5.0);
    // The reserve serves starts only: the SOC dips below the floor by no more than a few starts' charge.
    let soc = r.trace.column(col::SOC_TRUE_PCT);
    let lowest = soc.iter().copied().fold(f64::INFINITY, f64::min);
    assert!(lowest > s.soc_true_start_pct - 0.5, "lowest SOC {lowest} %");
}

#[test]
fn warm_and_at_low_power_the_engine_is_off() {
    let check = |s: Option<&SourceFile>| -> Result<String, String> {
        let r = run_vm(STEM, s, &emsc::cycle::bundled("wltc3b").unwrap(), &RunOpts::default());
        let t = &r.trace;
        let (on, v, p, cool) = (
            t.column(col::ENGINE_ON),
            t.column(col::SPEED_KMH),
            t.column(col::WHEEL_TORQUE_REQ_NM),
            t.column(col::COOLANT_TEMP_C),
        );
        // Warm, moving, a light positive request (wheel torque < 300 N·m, below 40 km/h).
        let light: Vec<usize> = (0..on.len())
            .filter(|&k| cool[k] > 60.0 && v[k] > 5.0 && v[k] < 40.0 && p[k] > 0.0 && p[k] < 300.0)
            .collect();
        let share = light.iter().filter(|&&k| on[k] > 0.5).count() as f64 / light.len().max(1) as f64;
        let seen = format!(
            "{} warm light-load steps, engine on in {:.1} %",
            light.len(),
            100.0 * share
        );
        if light.len() < 300 || share > 0.5 {
            return Err(format!("not electric at low power: {seen}"));
        }
        Ok(seen)
    };
    passes_and_rejects(
        check,
        &[(
            "no power threshold",
            mutant(
                STEM,
                "param p_on       : kW   = 10 kW   fit in [2 kW, 30 kW];",
                "param p_on       : kW   = 0 kW;",
            ),
        )],
    );
}

/// The bundled road log (segments 2 and 3, warm, normal operation): the
/// power split follows the logged speed; its engine-on share and battery
/// power p5/p95 and fuel-free distance against the car's. The strategy's thresholds are round
/// numbers, not identified from this log, so the tolerances are wide: the
/// engine-on share within 20 points, each battery power percentile within
/// 8 kW (the pack's range is about −17 … +14 kW).
#[test]
fn on_the_road_log_engine_on_share_and_battery_power_are_the_cars() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let map_text = std::fs::read_to_string(root.join("measured/prius_c.ron")).unwrap();
    let map = emsc::measured::columns::parse("prius_c.ron", &map_text).unwrap();
    let spec_text = std::fs::read_to_string(root.join("vehicles/prius_c_split.ron")).unwrap();
    let spec = emsc::vehicle::parse(STEM, &spec_text).unwrap();
    let (_, src) = crate::common::vehicles::vehicle_and_strategy(STEM);
    let (mut on_sim, mut on_log, mut p_sim, mut p_log) = (0.0, 0.0, Vec::new(), Vec::new());
    // Distance driven with the engine off, m.
    let (mut ev_sim_m, mut ev_log_m, mut dist_m) = (0.0, 0.0, 0.0);
    let mut n_total = 0.0;
    for seg in ["segment2", "segment3"] {
        let run = emsc::measured::import::import(&root.join(format!("measured/prius_c/{seg}.csv.gz")), &map, 1.0)
            .unwrap_or_else(|e| panic!("{seg}: {e}"));
        let make = || -> Box<dyn emsc::hcu::Controller> {
            let setup = emsc::setup::load(
                emsc::setup::Vehicle::parse(emsc::diag::SourceFile::new(
                    "vehicles/prius_c_split.ron",
                    spec_text.clone(),
                ))
                .unwrap(),
                src.clone(),
                &emsc::setup::SetupOptions {
                    dt_s: 1.0,
                    ..Default::default()
                },
            )
            .unwrap();
            Box::new(setup.controller())
        };
        let sim = emsc::gap::replay::replay(&spec, &run, &make, &Default::default()).unwrap();
        let n = run.n as f64;
        let w_log = run.get(emsc::measured::columns::Channel::EngineSpeed).unwrap();
        let log_on = w_log.iter().filter(|w| **w > 50.0).count() as f64;
        let sim_on: f64 = sim.engine_on.iter().sum();
        let v_log = run.get(emsc::measured::columns::Channel::Speed).unwrap();
        for k in 0..run.n {
            dist_m += v_log[k] * run.dt_s;
            if w_log[k] <= 50.0 {
                ev_log_m += v_log[k] * run.dt_s;
            }
            if sim.engine_on[k] < 0.5 {
                ev_sim_m += sim.v[k] * run.dt_s;
            }
        }
        let pb_log = run.get(emsc::measured::columns::Channel::BatteryPower).unwrap();
        let pb_sim = &sim.ch[&emsc::measured::columns::Channel::BatteryPower];
        println!(
            "{seg}: {} s, engine on {:.0} % (log {:.0} %)",
            run.n,
            100.0 * sim_on / n,
            100.0 * log_on / n
        );
        on_sim += sim_on;
        on_log += log_on;
        n_total += n;
        p_sim.extend_from_slice(pb_sim);
        p_log.extend(pb_log.iter().copied().filter(|x| x.is_finite()));
    }
    let pct = |v: &mut Vec<f64>, q: f64| {
        v.sort_by(f64::total_cmp);
        v[((v.len() - 1) as f64 * q).round() as usize]
    };
    let (s5, s95) = (pct(&mut p_sim, 0.05), pct(&mut p_sim, 0.95));
    let (l5, l95) = (pct(&mut p_log, 0.05), pct(&mut p_log, 0.95));
    let (share_sim, share_log) = (100.0 * on_sim / n_total, 100.0 * on_log / n_total);
    println!(
        "segments 2+3: engine on {share_sim:.1} % (log {share_log:.1} %); battery power p5 {:.1} kW (log {:.1}), p95 {:.1} kW (log {:.1}); fuel-free distance {:.2} km (log {:.2}) of {:.2} km",
        s5 / 1e3,
        l5 / 1e3,
        s95 / 1e3,
        l95 / 1e3,
        ev_sim_m / 1e3,
        ev_log_m / 1e3,
        dist_m / 1e3
    );
    assert!(
        (share_sim - share_log).abs() <= 20.0,
        "engine-on share {share_sim:.1} % against {share_log:.1} %"
    );
    assert!(
        (s5 - l5).abs() <= 8e3 && (s95 - l95).abs() <= 8e3,
        "battery power percentiles off"
    );
}

/// With the derated pack of the log's segment 4 (Wout 1.5 kW, Win 2.5 kW)
/// the power split keeps its battery within both limits every step: MG1
/// turning backwards at speed motors with a negative torque, and the
/// limiter scales it by its power (it once drew up to 2.9 kW). The engine
/// then runs all the time, as in the car.
#[test]
fn a_derated_pack_stays_within_its_limits_and_keeps_the_engine_running() {
    use emsc::measured::columns::Channel;
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let map_text = std::fs::read_to_string(root.join("measured/prius_c.ron")).unwrap();
    let map = emsc::measured::columns::parse("prius_c.ron", &map_text).unwrap();
    let spec = crate::gap_support::spec(STEM);
    let make = crate::gap_support::factory(STEM, &spec);
    let run = emsc::measured::import::import(
        &root.join("measured/prius_c_derate/segment4.csv.gz"),
        &map,
        crate::gap_support::DT,
    )
    .unwrap();
    let (wout, win) = (1500.0, 2500.0);
    let mut fx = emsc::gap::replay::RunEffects::default();
    let (bd, bc) = (14000.0, 20160.0);
    fx.plant.battery_dis_cut = 1.0 - wout / bd;
    fx.plant.battery_chg_cut = 1.0 - win / bc;
    let sim = emsc::gap::replay::replay(&spec, &run, &make, &fx).unwrap();
    assert_eq!(sim.battery_limit_bounds_w, (bd, bc));
    let p = &sim.ch[&Channel::BatteryPower];
    let (lo, hi) = p.iter().fold((f64::MAX, f64::MIN), |(a, b), x| (a.min(*x), b.max(*x)));
    println!("battery power {lo:.0} … {hi:.0} W");
    assert!(hi <= wout + 1.0 && lo >= -win - 1.0, "{lo} … {hi} W");
    let on = sim.engine_on.iter().sum::<f64>() / sim.engine_on.len() as f64;
    assert!(on > 0.99, "engine on {on}");
}
