//! The battery balance of a hybrid's replay against the car's. A replayed
//! strategy that ends a run with more energy in its battery than the car
//! burnt fuel to put it there; one that ends with less saved fuel by
//! drawing it. That part of a fuel gap is the strategy's charge decisions,
//! not the engine. So a hybrid replayed with its strategy's own decisions
//! has its fuel and CO2 compared at the car's balance: the model's rate less
//! the worth of the battery power it drew short of the car's, step by step
//! ([`to_car_balance`]); the balance and the gap as replayed are reported
//! beside it (docs/gap.md, "Battery balance").
//!
//! The energy is valued at the model's own margin, as the regulations'
//! charge-balance correction values it at the engine's: the fuel an extra
//! joule of shaft work costs at the engine's operating points of the run
//! (from its fuel map), and the machines' efficiency of the run in the
//! direction the energy went (generating to store it, motoring to spend it).
//! Battery losses are not counted: both balances are taken at the terminals.

use super::columns::Channel;
use super::import::Run;
use super::replay::Sim;
use super::report::GapSet;
use super::residual;
use crate::sim::trace::{col, Trace};
use crate::sim::Plant;

/// What a joule of battery energy is worth in fuel at a model's margin.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Margin {
    /// Fuel energy per joule of extra shaft work, time-averaged over the
    /// steps the engine delivers torque (the inverse of its marginal
    /// efficiency).
    pub fuel_per_shaft_j: f64,
    /// Machines' electrical over mechanical energy while generating.
    pub generating_eff: Option<f64>,
    /// Mechanical over electrical energy while motoring.
    pub motoring_eff: Option<f64>,
}

/// The model's margin over a replay; `None` without an engine, a battery or
/// a step with the engine delivering torque.
fn margin(plant: &Plant, tr: &Trace, lhv_j_per_g: f64) -> Option<Margin> {
    let unit = plant.engine.as_ref()?;
    plant.battery.as_ref()?;
    let e = &unit.engine;
    let rpm = std::f64::consts::PI / 30.0;
    let (mut sum, mut n) = (0.0, 0usize);
    for k in 0..tr.n {
        let (w, t) = (
            tr.column(col::ENGINE_SPEED_RPM)[k] * rpm,
            tr.column(col::ENGINE_TORQUE_NM)[k],
        );
        if tr.column(col::ENGINE_ON)[k] < 0.5 || t <= 1.0 || w <= 1.0 {
            continue;
        }
        let cw = e.cold_weight(tr.column(col::COOLANT_TEMP_C)[k]);
        let d = (0.02 * t).max(1.0);
        let lo = (t - d).max(0.5 * t);
        let slope = (e.fuel_rate_gps(w, t + d, cw) - e.fuel_rate_gps(w, lo, cw)) / ((t + d - lo) * w);
        if slope.is_finite() && slope > 0.0 {
            sum += slope;
            n += 1;
        }
    }
    if n == 0 {
        return None;
    }
    let (mut gen_el, mut gen_mech, mut mot_el, mut mot_mech) = (0.0, 0.0, 0.0, 0.0);
    let mut machines = vec![
        (col::P0_TORQUE_NM, col::P0_SPEED_RPM, col::P0_ELEC_POWER_W),
        (col::P2_TORQUE_NM, col::P2_SPEED_RPM, col::P2_ELEC_POWER_W),
    ];
    if tr.machines.p3 {
        machines.push((col::P3_TORQUE_NM, col::P3_SPEED_RPM, col::P3_ELEC_POWER_W));
    }
    if tr.machines.p4 {
        machines.push((col::P4_TORQUE_NM, col::P4_SPEED_RPM, col::P4_ELEC_POWER_W));
    }
    for (tq, sp, el) in machines {
        for k in 0..tr.n {
            let mech = tr.column(tq)[k] * tr.column(sp)[k] * rpm;
            let el = tr.column(el)[k];
            if mech < 0.0 && el < 0.0 {
                gen_el -= el;
                gen_mech -= mech;
            } else if mech > 0.0 && el > 0.0 {
                mot_el += el;
                mot_mech += mech;
            }
        }
    }
    let ratio = |a: f64, b: f64| (b > 0.0 && a > 0.0).then(|| (a / b).min(1.0));
    Some(Margin {
        fuel_per_shaft_j: sum / n as f64 * lhv_j_per_g,
        generating_eff: ratio(gen_el, gen_mech),
        motoring_eff: ratio(mot_mech, mot_el),
    })
}

/// How a replay's fuel was brought to the car's battery balance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Equivalence {
    /// Net energy drawn from the battery over the run (terminals), J.
    pub car_drawn_j: f64,
    pub model_drawn_j: f64,
    pub engine_marginal_eff: f64,
    /// The machines' efficiency in the direction of the net difference
    /// (generating when the model drew less than the car, motoring else).
    pub machine_eff: f64,
    /// Fuel per joule of battery energy the model drew short of the car's, g/J.
    pub fuel_g_per_j: f64,
    /// Fuel taken off the model's over the run, g (+ when it kept energy).
    pub worth_fuel_g: f64,
}

/// Brings the replay's fuel and CO2 rates (`ch`) to the car's battery
/// balance: each step's rate less `fuel_g_per_j` × (car's − model's battery
/// power). One factor for the whole run, chosen by the direction of the net
/// difference, so that the run's total moves by exactly the worth of the
/// net difference (a factor per step's sign would count the model's
/// timing differences, which cancel in energy, as fuel). `None` (rates
/// unchanged) without a logged battery power, a logged fuel or CO2, or a
/// machine efficiency in that direction.
pub fn to_car_balance(
    run: &Run,
    ch: &mut std::collections::BTreeMap<Channel, Vec<f64>>,
    plant: &Plant,
    tr: &Trace,
    lhv_j_per_g: f64,
    co2_per_fuel: f64,
) -> Option<Equivalence> {
    if !(run.has(Channel::FuelRate) || run.has(Channel::Co2Rate)) {
        return None;
    }
    let car = run.get(Channel::BatteryPower)?;
    let model = ch.get(&Channel::BatteryPower)?;
    let m = margin(plant, tr, lhv_j_per_g)?;
    let n = car.len().min(model.len());
    let diff: Vec<f64> = (0..n).map(|k| car[k] - model[k]).collect();
    let (car_j, model_j) = (
        residual::integral(&car[..n], run.dt_s),
        residual::integral(&model[..n], run.dt_s),
    );
    let kept = car_j >= model_j;
    let machine_eff = if kept { m.generating_eff } else { m.motoring_eff }?;
    let fuel_per_batt_j = if kept {
        m.fuel_per_shaft_j / machine_eff
    } else {
        m.fuel_per_shaft_j * machine_eff
    };
    let g_per_j = fuel_per_batt_j / lhv_j_per_g;
    if !g_per_j.is_finite() {
        return None;
    }
    for (c, scale) in [(Channel::FuelRate, 1.0), (Channel::Co2Rate, co2_per_fuel)] {
        if let Some(x) = ch.get_mut(&c) {
            for (xk, dk) in x.iter_mut().zip(&diff) {
                *xk -= scale * g_per_j * dk;
            }
        }
    }
    Some(Equivalence {
        car_drawn_j: car_j,
        model_drawn_j: model_j,
        engine_marginal_eff: 1.0 / m.fuel_per_shaft_j,
        machine_eff,
        fuel_g_per_j: g_per_j,
        worth_fuel_g: g_per_j * (car_j - model_j),
    })
}

/// One run's balance.
#[derive(Clone, Debug, serde::Serialize, schemars::JsonSchema)]
pub struct BalanceRun {
    pub run: String,
    /// Net energy drawn from the battery over the run (terminals; −
    /// stored), kWh: the car's (logged) and the model's.
    pub car_drawn_kwh: f64,
    pub model_drawn_kwh: f64,
    /// The model's marginal engine efficiency over the run (shaft work per
    /// fuel energy, at the margin), and the machines' efficiency in the
    /// direction the difference went (generating when the model stored more).
    pub engine_marginal_eff: f64,
    pub machine_eff: f64,
    /// Fuel energy the difference is worth at that margin, kWh: + the model
    /// burnt that much for the energy it kept, − it saved that much by the
    /// energy it drew beyond the car's.
    pub fuel_worth_kwh: f64,
    /// The primary channel's relative gap as replayed, and at the car's
    /// balance (the model's fuel less the worth of the difference: the gap
    /// the rest of the report works on).
    pub gap: f64,
    pub gap_at_car_balance: f64,
}

/// The balance over the target runs brought to the car's balance.
#[derive(Clone, Debug, serde::Serialize, schemars::JsonSchema)]
pub struct BatteryBalance {
    pub runs: Vec<BalanceRun>,
    /// Mean |relative gap| of those runs, as replayed and at the car's balance.
    pub gap_mean_abs: f64,
    pub gap_at_car_balance_mean_abs: f64,
}

/// The balance of each run whose replay was brought to the car's balance;
/// `None` when there is none. `gaps` are those runs' gaps (at the car's
/// balance) as the report gives them; `lhv_j_per_g` turns fuel into energy.
pub fn compare(runs: &[Run], sims: &[Sim], gaps: &GapSet, lhv_j_per_g: f64) -> Option<BatteryBalance> {
    let out: Vec<BalanceRun> = runs
        .iter()
        .zip(sims)
        .filter_map(|(r, s)| {
            let q = s.equivalence?;
            let g = gaps.per_run.iter().find(|g| g.run == r.name)?;
            let (measured, at_balance) = (g.measured_kwh, g.simulated_kwh);
            let worth = q.worth_fuel_g * lhv_j_per_g / 3.6e6;
            if !(measured > 0.0 && at_balance.is_finite()) {
                return None;
            }
            Some(BalanceRun {
                run: r.name.clone(),
                car_drawn_kwh: q.car_drawn_j / 3.6e6,
                model_drawn_kwh: q.model_drawn_j / 3.6e6,
                engine_marginal_eff: q.engine_marginal_eff,
                machine_eff: q.machine_eff,
                fuel_worth_kwh: worth,
                gap: (at_balance + worth) / measured - 1.0,
                gap_at_car_balance: at_balance / measured - 1.0,
            })
        })
        .collect();
    if out.is_empty() {
        return None;
    }
    let mean_abs = |f: fn(&BalanceRun) -> f64| out.iter().map(|b| f(b).abs()).sum::<f64>() / out.len() as f64;
    Some(BatteryBalance {
        gap_mean_abs: mean_abs(|b| b.gap),
        gap_at_car_balance_mean_abs: mean_abs(|b| b.gap_at_car_balance),
        runs: out,
    })
}
