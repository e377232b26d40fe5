//! Replay: the model drives the measured speed trace (and, with the `grade`
//! effect, the grade from the measured elevation); the simulated channels
//! are collected on the same grid as the measured ones.

use super::columns::Channel;
use super::import::Run;
use crate::cycle::Cycle;
use crate::hcu::Controller;
use crate::sim::trace::col;
use crate::sim::{simulate, Effects, InitialState, Plant, PlantOptions, SimOptions};
use crate::vehicle::VehicleSpec;
use std::collections::BTreeMap;

/// Makes a fresh controller (the compiled strategy) for one replay.
pub type ControllerFactory<'a> = dyn Fn() -> Box<dyn Controller> + Sync + 'a;

/// Everything a replay changes relative to the plain model.
#[derive(Clone, Debug, PartialEq)]
pub struct RunEffects {
    pub plant: Effects,
    /// Share of the measured-elevation grade applied (0 = flat road).
    pub grade_scale: f64,
    /// Measured SOC minus true SOC (fraction): the model starts at measured − bias.
    pub soc_bias: f64,
    /// Delay of the measured powertrain channels behind the model, s.
    pub delay_s: f64,
    /// Replay a hybrid with its measured torque split ([`super::split`]):
    /// engine on/off from the logged engine speed, battery energy as logged.
    pub measured_split: bool,
}

impl Default for RunEffects {
    fn default() -> Self {
        RunEffects {
            plant: Effects::default(),
            grade_scale: 0.0,
            soc_bias: 0.0,
            delay_s: 0.0,
            measured_split: false,
        }
    }
}

/// Simulated channels and the model signals the effect signatures use.
#[derive(Clone, Debug, Default)]
pub struct Sim {
    pub ch: BTreeMap<Channel, Vec<f64>>,
    /// Wheel power, W.
    pub wheel_w: Vec<f64>,
    /// Electrical power of the machines, W.
    pub motor_el_w: Vec<f64>,
    /// Vehicle acceleration, m/s².
    pub accel: Vec<f64>,
    /// Speed, m/s.
    pub v: Vec<f64>,
    /// Battery pack resistance, Ω, and OCV, V.
    pub r_ohm: Vec<f64>,
    pub ocv_v: Vec<f64>,
    /// dOCV/dSOC at the operating point, V per unit SOC.
    pub docv_dsoc: Vec<f64>,
    /// Model coolant and battery temperature, °C.
    pub coolant_c: Vec<f64>,
    pub battery_temp_c: Vec<f64>,
    /// HCU mode code, and engine start events (1 on the step a start begins).
    pub mode: Vec<u8>,
    pub start: Vec<f64>,
    pub engine_on: Vec<f64>,
    pub test_mass_kg: f64,
    /// Grade applied in the replay, rad.
    pub grade_rad: Vec<f64>,
    /// The plant's effect parameters as replayed (e.g. the `cold_start`
    /// warm-up temperatures of this engine).
    pub effects: crate::sim::Effects,
    /// Bounds of the pack's discharge and charge power limits before any
    /// `battery_power_limit` cut (`Battery::power_limit_bounds`), W; 0 without a battery.
    pub battery_limit_bounds_w: (f64, f64),
    /// Pack capacity, A·s (0 without a battery), and the span of true SOC
    /// the displayed SOC covers.
    pub capacity_as: f64,
    pub soc_display_range: f64,
    /// Replayed with the measured torque split: its battery channels follow
    /// the logged ones by construction (inputs, not predictions).
    pub measured_split: bool,
    /// How the fuel and CO2 rates were brought to the car's battery balance
    /// (a hybrid replayed with its strategy's own decisions; `None` else).
    pub equivalence: Option<super::balance::Equivalence>,
    /// Share of the steps whose driver request flipped sign right after a
    /// flip (`crate::sim::Summary::request_alternation_share`): above
    /// `crate::sim::checks::MAX_REQUEST_ALTERNATION` the closed loop
    /// oscillates at this step.
    pub request_alternation_share: f64,
}

impl Sim {
    /// A cross-fitted replay from two replays of one run: the samples of the
    /// even blocks (`parity` 0) from `self`, those of the odd blocks from
    /// `odd`. Each block is then judged by a model whose parameters were
    /// fitted on the other blocks only.
    pub fn spliced(mut self, odd: &Sim, parity: &[u8]) -> Sim {
        fn mix<T: Copy>(a: &mut [T], b: &[T], parity: &[u8]) {
            for (k, x) in a.iter_mut().enumerate() {
                if parity.get(k) == Some(&1) {
                    if let Some(y) = b.get(k) {
                        *x = *y;
                    }
                }
            }
        }
        for (c, v) in self.ch.iter_mut() {
            if let Some(o) = odd.ch.get(c) {
                mix(v, o, parity);
            }
        }
        for (a, b) in [
            (&mut self.wheel_w, &odd.wheel_w),
            (&mut self.motor_el_w, &odd.motor_el_w),
            (&mut self.accel, &odd.accel),
            (&mut self.v, &odd.v),
            (&mut self.r_ohm, &odd.r_ohm),
            (&mut self.ocv_v, &odd.ocv_v),
            (&mut self.docv_dsoc, &odd.docv_dsoc),
            (&mut self.coolant_c, &odd.coolant_c),
            (&mut self.battery_temp_c, &odd.battery_temp_c),
            (&mut self.start, &odd.start),
            (&mut self.engine_on, &odd.engine_on),
            (&mut self.grade_rad, &odd.grade_rad),
        ] {
            mix(a, b, parity);
        }
        mix(&mut self.mode, &odd.mode, parity);
        self
    }
}

/// Grade (rad) from an elevation trace over the distance driven: centred
/// difference over ±`half_m` of distance, clamped to ±15 %.
pub fn grade_from_elevation(v: &[f64], elev: &[f64], dt: f64, half_m: f64) -> Vec<f64> {
    let n = v.len().min(elev.len());
    let mut s = vec![0.0; n];
    for k in 1..n {
        s[k] = s[k - 1] + 0.5 * (v[k] + v[k - 1]) * dt;
    }
    let mut out = vec![0.0; n];
    let (mut lo, mut hi) = (0usize, 0usize);
    for k in 0..n {
        while lo < k && s[k] - s[lo] > half_m {
            lo += 1;
        }
        while hi + 1 < n && s[hi + 1] - s[k] <= half_m {
            hi += 1;
        }
        let ds = s[hi] - s[lo];
        out[k] = if ds > 0.5 * half_m {
            ((elev[hi] - elev[lo]) / ds).clamp(-0.15, 0.15).atan()
        } else {
            0.0
        };
    }
    out
}

/// Why a run cannot be replayed.
#[derive(Debug, thiserror::Error, miette::Diagnostic)]
pub enum ReplayError {
    #[error("{run}: no speed channel")]
    #[diagnostic(
        code(emsc::gap::no_speed),
        help("map the run's vehicle speed column in the column map")
    )]
    NoSpeed { run: String },
    #[error("{run}: {source}")]
    #[diagnostic(code(emsc::gap::replay_cycle))]
    Cycle {
        run: String,
        source: Box<crate::cycle::CycleError>,
    },
    /// The plant cannot be built with the run's settings (e.g. a fitted
    /// loss that leaves no efficiency): named with the run.
    #[error("{run}: {source}")]
    #[diagnostic(code(emsc::gap::replay_plant))]
    Plant {
        run: String,
        source: Box<crate::sim::PlantError>,
    },
}

/// Replay one run.
pub fn replay(
    spec: &VehicleSpec,
    run: &Run,
    make: &ControllerFactory<'_>,
    fx: &RunEffects,
) -> Result<Sim, ReplayError> {
    let dt = run.dt_s;
    let v = run
        .get(Channel::Speed)
        .ok_or_else(|| ReplayError::NoSpeed { run: run.name.clone() })?;
    let time: Vec<f64> = (0..run.n).map(|k| k as f64 * dt).collect();
    let mut cycle = Cycle::from_speed_trace(run.name.clone(), time, v.to_vec());
    cycle.key_off = run.key_off.clone();
    if fx.grade_scale != 0.0 {
        if let Some(g) = run.get(Channel::Grade) {
            cycle.grade_rad = g.iter().map(|x| x * fx.grade_scale).collect();
        } else if let Some(e) = run.get(Channel::Elevation) {
            cycle.grade_rad = grade_from_elevation(v, e, dt, 100.0)
                .iter()
                .map(|x| x * fx.grade_scale)
                .collect();
        }
    }
    let sampled = cycle.resample(dt).map_err(|e| ReplayError::Cycle {
        run: run.name.clone(),
        source: Box::new(e),
    })?;
    let amb = run.mean(Channel::AmbientTemp);
    let soc0 = run.get(Channel::Soc).map(|s| (s[0] - fx.soc_bias).clamp(0.0, 1.0));
    let opts = PlantOptions {
        soc0,
        ambient_c: amb.is_finite().then_some(amb),
        ..Default::default()
    };
    let plant_err = |e: crate::sim::PlantError| ReplayError::Plant {
        run: run.name.clone(),
        source: Box::new(e),
    };
    let mut plant = Plant::from_spec(spec, &opts).map_err(plant_err)?;
    if let Some(t) = run.get(Channel::BatteryTemp) {
        plant.battery_temp0_c = t[0];
    }
    if let (Some(e), Some(t)) = (plant.engine.as_mut(), run.get(Channel::CoolantTemp)) {
        e.initial_temp_c = t[0];
    }
    // The warm-up weight of `cold_start` ends where the thermostat opens.
    let mut pfx = fx.plant.clone();
    if let Some(e) = plant.engine.as_ref() {
        pfx.cold_start_hot_c = e.thermal.thermostat_open_c;
    }
    let battery_limit_bounds_w = plant
        .battery
        .as_ref()
        .map(|b| b.power_limit_bounds())
        .unwrap_or((0.0, 0.0));
    let plant = plant.with_effects(&pfx).map_err(plant_err)?;
    let mut ctrl = make();
    let mut split = false;
    if fx.measured_split && plant.engine.is_some() && plant.p2.is_some() {
        if let (Some(w), Some(p)) = (run.get(Channel::EngineSpeed), run.get(Channel::BatteryPower)) {
            let e = &spec.electrical;
            let base_load_w = e
                .dcdc
                .as_ref()
                .map(|d| e.aux_load_w / d.efficiency.max(0.1))
                .unwrap_or(0.0);
            ctrl = Box::new(super::split::MeasuredSplit::new(ctrl, dt, w, p, base_load_w));
            split = true;
        }
    }
    // The run's first sample is where the replay starts (a log or window
    // may begin on the move, engine running).
    let sim_opts = SimOptions {
        initial: InitialState {
            v_mps: sampled.v_mps.first().copied().unwrap_or(0.0).max(0.0),
            engine_on: run
                .get(Channel::EngineSpeed)
                .and_then(|w| w.first())
                .is_some_and(|w| *w > super::split::RUNNING_RADPS),
        },
        ..SimOptions::default()
    };
    let r = simulate(&plant, &sampled, ctrl.as_mut(), &sim_opts);
    let tr = &r.trace;
    let n = tr.n;
    let c = |i: usize| tr.column(i).to_vec();
    let mut ch = compared_channels(tr, &plant, fx, dt);
    // A hybrid on its strategy's own decisions: fuel at the car's balance.
    let lhv = super::energy::lhv_j_per_g(spec);
    let equivalence = if split {
        None
    } else {
        super::balance::to_car_balance(run, &mut ch, &plant, tr, lhv, super::energy::co2_per_fuel(spec))
    };
    let r_w = plant.body.wheel_radius_m;
    let wheel_w: Vec<f64> = (0..n)
        .map(|k| tr.column(col::WHEEL_TORQUE_NM)[k] * tr.column(col::SPEED_KMH)[k] / 3.6 / r_w)
        .collect();
    let motor_el_w: Vec<f64> = (0..n)
        .map(|k| {
            let mut p = tr.column(col::P0_ELEC_POWER_W)[k] + tr.column(col::P2_ELEC_POWER_W)[k];
            if plant.p3.is_some() {
                p += tr.column(col::P3_ELEC_POWER_W)[k];
            }
            if plant.p4.is_some() {
                p += tr.column(col::P4_ELEC_POWER_W)[k];
            }
            p
        })
        .collect();
    let eng_on = c(col::ENGINE_ON);
    let start: Vec<f64> = (0..n)
        .map(|k| {
            if tr.column(col::ENGINE_CRANKING)[k] > 0.5 && (k == 0 || tr.column(col::ENGINE_CRANKING)[k - 1] < 0.5) {
                1.0
            } else {
                0.0
            }
        })
        .collect();
    let docv: Vec<f64> = match &plant.battery {
        Some(b) => tr
            .column(col::SOC_TRUE_PCT)
            .iter()
            .map(|s| {
                let s = s / 100.0;
                (b.ocv_v((s + 0.01).min(1.0)) - b.ocv_v((s - 0.01).max(0.0))) / 0.02 * (b.disp_full - b.disp_zero)
            })
            .collect(),
        None => vec![0.0; n],
    };
    Ok(Sim {
        ch,
        wheel_w,
        motor_el_w,
        accel: c(col::ACCEL_MPS2),
        v: tr.column(col::SPEED_KMH).iter().map(|x| x / 3.6).collect(),
        r_ohm: c(col::BATTERY_R_OHM),
        ocv_v: c(col::BATTERY_OCV_V),
        docv_dsoc: docv,
        coolant_c: c(col::COOLANT_TEMP_C),
        battery_temp_c: c(col::BATTERY_TEMP_C),
        mode: tr.column(col::MODE).iter().map(|m| *m as u8).collect(),
        start,
        engine_on: eng_on,
        test_mass_kg: plant.body.mass_kg,
        grade_rad: sampled.grade_rad.clone(),
        effects: pfx,
        battery_limit_bounds_w,
        capacity_as: plant.battery.as_ref().map(|b| b.capacity_as).unwrap_or(0.0),
        soc_display_range: plant.battery.as_ref().map(|b| b.disp_full - b.disp_zero).unwrap_or(1.0),
        measured_split: split,
        equivalence,
        request_alternation_share: r.summary.request_alternation_share,
    })
}

/// The simulated channels compared with the measured ones, in the units of
/// the measurement; logged signals lag by `fx.delay_s` (signal_delay).
fn compared_channels(
    tr: &crate::sim::trace::Trace,
    plant: &Plant,
    fx: &RunEffects,
    dt: f64,
) -> BTreeMap<Channel, Vec<f64>> {
    let c = |i: usize| tr.column(i).to_vec();
    let mut ch = BTreeMap::new();
    ch.insert(
        Channel::Speed,
        tr.column(col::SPEED_KMH).iter().map(|x| x / 3.6).collect::<Vec<_>>(),
    );
    if plant.battery.is_some() {
        ch.insert(Channel::BatteryPower, c(col::BATTERY_POWER_W));
        ch.insert(Channel::BatteryCurrent, c(col::BATTERY_CURRENT_A));
        ch.insert(Channel::BatteryVoltage, c(col::BATTERY_VOLTAGE_V));
        ch.insert(
            Channel::Soc,
            tr.column(col::SOC_PCT)
                .iter()
                .map(|x| x / 100.0 + fx.soc_bias)
                .collect(),
        );
        ch.insert(Channel::BatteryTemp, c(col::BATTERY_TEMP_C));
    }
    if plant.engine.is_some() {
        ch.insert(Channel::FuelRate, c(col::FUEL_RATE_GPS));
        ch.insert(Channel::Co2Rate, c(col::CO2_RATE_GPS));
        ch.insert(
            Channel::EngineSpeed,
            tr.column(col::ENGINE_SPEED_RPM)
                .iter()
                .map(|x| x * std::f64::consts::PI / 30.0)
                .collect(),
        );
        ch.insert(Channel::CoolantTemp, c(col::COOLANT_TEMP_C));
    }
    if fx.delay_s != 0.0 {
        for k in [
            Channel::BatteryPower,
            Channel::BatteryCurrent,
            Channel::FuelRate,
            Channel::Co2Rate,
        ] {
            if let Some(x) = ch.get_mut(&k) {
                *x = delayed(x, fx.delay_s / dt);
            }
        }
    }
    ch
}

/// `x` delayed by `lag` steps (fractional, linear interpolation; ends held).
pub fn delayed(x: &[f64], lag: f64) -> Vec<f64> {
    let n = x.len();
    (0..n)
        .map(|k| {
            let t = (k as f64 - lag).clamp(0.0, (n - 1) as f64);
            let i = t.floor() as usize;
            let j = (i + 1).min(n - 1);
            x[i] + (t - i as f64) * (x[j] - x[i])
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sim(x: f64, n: usize) -> Sim {
        let mut s = Sim {
            v: vec![x; n],
            mode: vec![x as u8; n],
            ..Sim::default()
        };
        s.ch.insert(Channel::BatteryPower, vec![x; n]);
        s
    }

    #[test]
    fn a_spliced_replay_takes_each_block_from_the_replay_fitted_without_it() {
        let parity = [0, 0, 1, 1, 0, 1];
        let s = sim(1.0, 6).spliced(&sim(2.0, 6), &parity);
        let want = [1.0, 1.0, 2.0, 2.0, 1.0, 2.0];
        assert_eq!(s.ch[&Channel::BatteryPower], want);
        assert_eq!(s.v, want);
        assert_eq!(s.mode, [1, 1, 2, 2, 1, 2]);
    }
}
