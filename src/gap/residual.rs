//! Residuals (measured − simulated) of the compared channels, the primary
//! energy channel of a run and trip energies.

use super::columns::Channel;
use super::import::Run;
use super::replay::Sim;
use std::collections::BTreeMap;

/// Channels the diagnosis compares, when both measured and simulated.
pub const COMPARED: [Channel; 5] = [
    Channel::BatteryPower,
    Channel::FuelRate,
    Channel::Co2Rate,
    Channel::BatteryVoltage,
    Channel::Soc,
];

/// The channel whose integral is the run's energy: fuel (else CO2) for a car
/// with an engine whose fuel or CO2 is logged (the energy it buys), else the
/// battery power of a car with a traction battery.
pub fn primary(run: &Run, sim: &Sim) -> Option<Channel> {
    [Channel::FuelRate, Channel::Co2Rate, Channel::BatteryPower]
        .into_iter()
        .find(|c| run.has(*c) && sim.ch.contains_key(c))
}

/// The channels fitted: the primary one, plus battery power (when it is not
/// the primary one), voltage and SOC when logged. Fuel and CO2 are never both
/// fitted (the same information). A replay with the measured split follows
/// the logged battery energy by construction: its battery channels are not fitted.
pub fn fit_channels(run: &Run, sim: &Sim) -> Vec<Channel> {
    let prim = primary(run, sim);
    let mut out: Vec<Channel> = prim.into_iter().collect();
    if sim.measured_split && prim != Some(Channel::BatteryPower) {
        return out;
    }
    for c in [Channel::BatteryPower, Channel::BatteryVoltage, Channel::Soc] {
        if Some(c) == prim {
            continue;
        }
        if run.has(c) && sim.ch.contains_key(&c) {
            out.push(c);
        }
    }
    out
}

pub fn residuals(run: &Run, sim: &Sim) -> BTreeMap<Channel, Vec<f64>> {
    let mut out = BTreeMap::new();
    for c in COMPARED {
        if let (Some(m), Some(s)) = (run.get(c), sim.ch.get(&c)) {
            out.insert(c, m.iter().zip(s).map(|(a, b)| a - b).collect());
        }
    }
    out
}

/// ∫x dt.
pub fn integral(x: &[f64], dt: f64) -> f64 {
    x.iter().sum::<f64>() * dt
}

/// Unit conversion of an energy-like integral for reports: battery J → kWh,
/// fuel / CO2 stay g.
pub fn energy_unit(c: Channel) -> (&'static str, f64) {
    match c {
        Channel::BatteryPower => ("kWh", 1.0 / 3.6e6),
        _ => ("g", 1.0),
    }
}

/// Window means of `x` (windows of `l` steps; the last one may be shorter).
pub fn window_means(x: &[f64], l: usize) -> Vec<f64> {
    let l = l.max(1);
    x.chunks(l).map(|c| c.iter().sum::<f64>() / c.len() as f64).collect()
}
