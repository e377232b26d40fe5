//! A run's energy in kWh, and the relative gaps of a set of runs.

use super::columns::Channel;
use super::import::Run;
use super::replay::Sim;
use super::report::{GapRun, GapSet};
use super::residual;

/// The fuel the vehicle's engine burns (gasoline without an engine).
fn fuel(spec: &crate::vehicle::VehicleSpec) -> crate::physics::engine::Fuel {
    use crate::physics::engine::Fuel;
    match spec.engine.as_ref().map(|e| e.fuel) {
        Some(crate::vehicle::spec::FuelKind::Diesel) => Fuel::Diesel,
        _ => Fuel::Gasoline,
    }
}

pub(super) fn lhv_j_per_g(spec: &crate::vehicle::VehicleSpec) -> f64 {
    fuel(spec).lhv_j_per_g()
}

pub(super) fn co2_per_fuel(spec: &crate::vehicle::VehicleSpec) -> f64 {
    fuel(spec).co2_per_fuel()
}

/// Energy of a run's primary channel in kWh.
fn kwh(c: Channel, integral: f64, spec: &crate::vehicle::VehicleSpec) -> f64 {
    match c {
        Channel::BatteryPower => integral / 3.6e6,
        Channel::FuelRate => integral * lhv_j_per_g(spec) / 3.6e6,
        _ => integral / co2_per_fuel(spec) * lhv_j_per_g(spec) / 3.6e6,
    }
}

pub(super) fn gap_set(runs: &[Run], sims: &[Sim], spec: &crate::vehicle::VehicleSpec) -> GapSet {
    let per_run: Vec<GapRun> = runs
        .iter()
        .zip(sims)
        .filter_map(|(r, s)| {
            let c = residual::primary(r, s)?;
            let m = kwh(c, residual::integral(r.get(c)?, r.dt_s), spec);
            let x = kwh(c, residual::integral(&s.ch[&c], r.dt_s), spec);
            Some(GapRun::new(r.name.clone(), m, x))
        })
        .collect();
    GapSet::new(per_run)
}
