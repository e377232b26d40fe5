//! Replay of a hybrid with its *measured* torque split: the engine runs when
//! the logged engine speed says it ran, and the P2 machine's torque is set so
//! that the model's battery energy follows the logged one. The vehicle's own
//! strategy still drives everything else (electric drive, regen). This
//! separates the two sources of a hybrid's gap: a replica of the control
//! unit that decides differently (switched off here) and the powertrain
//! physics (engine fuel, losses), which is what is left.

use crate::hcu::{Controller, HcuInputs, HcuOutputs, Mode};

/// Engine speed above which a logged engine counts as running, rad/s (300 rpm).
pub const RUNNING_RADPS: f64 = 300.0 * std::f64::consts::PI / 30.0;
/// Time constant of the battery-energy tracking, s.
const TRACK_TAU_S: f64 = 5.0;
/// Efficiency assumed between P2 shaft and battery for the feed-forward.
const ETA_FF: f64 = 0.9;

pub struct MeasuredSplit {
    inner: Box<dyn Controller>,
    dt_s: f64,
    engine_on: Vec<bool>,
    /// Logged battery power, W (discharge +), and its running integral, J.
    batt_w: Vec<f64>,
    batt_j: Vec<f64>,
    /// Battery power the model draws besides the P2 machine (DC/DC), W.
    base_load_w: f64,
}

impl MeasuredSplit {
    pub fn new(inner: Box<dyn Controller>, dt_s: f64, engine_speed: &[f64], batt_w: &[f64], base_load_w: f64) -> Self {
        let mut acc = 0.0;
        let batt_j = batt_w
            .iter()
            .map(|p| {
                acc += p * dt_s;
                acc
            })
            .collect();
        MeasuredSplit {
            inner,
            dt_s,
            engine_on: engine_speed.iter().map(|w| *w > RUNNING_RADPS).collect(),
            batt_w: batt_w.to_vec(),
            batt_j,
            base_load_w,
        }
    }
}

impl Controller for MeasuredSplit {
    fn reset(&mut self) {
        self.inner.reset();
    }

    fn step(&mut self, i: &HcuInputs, o: &mut HcuOutputs) {
        self.inner.step(i, o);
        let n = self.engine_on.len();
        if n == 0 {
            return;
        }
        let k = ((i.time_s / self.dt_s).round().max(0.0) as usize).min(n - 1);
        let on = self.engine_on[k];
        o.engine_on_req = on;
        if !on {
            if o.clutch_closed_req {
                // The strategy wanted the engine: drive electrically instead.
                o.clutch_closed_req = false;
                o.engine_torque_req_nm = 0.0;
                o.p2_torque_req_nm = if i.ratio_total > 0.5 {
                    i.wheel_torque_req_nm / i.ratio_total
                } else {
                    0.0
                };
                o.mode = if i.wheel_torque_req_nm < 0.0 {
                    Mode::Regen
                } else {
                    Mode::Ev
                };
            }
            o.p0_torque_req_nm = 0.0;
            return;
        }
        let moving = i.v_mps > 1.0 && i.ratio_total > 0.5;
        o.p0_torque_req_nm = 0.0;
        if !moving || !i.engine_on {
            // Starting, or running at standstill: decoupled, idling; the P2
            // drives meanwhile, and launches the car (a log may show the
            // engine idling while the car drives off).
            o.clutch_closed_req = false;
            o.engine_torque_req_nm = 0.0;
            o.p2_torque_req_nm = if moving {
                i.wheel_torque_req_nm / i.ratio_total
            } else if i.ratio_total > 0.5 {
                (i.wheel_torque_req_nm / i.ratio_total).max(0.0)
            } else {
                0.0
            };
            o.mode = Mode::EngineStart;
            return;
        }
        let trq_in = i.wheel_torque_req_nm / i.ratio_total;
        if trq_in <= 0.0 {
            // Braking with the engine running: the strategy's regen, engine dragged.
            o.clutch_closed_req = true;
            o.engine_torque_req_nm = 0.0;
            o.mode = Mode::Regen;
            return;
        }
        // Battery power to draw: the logged one plus a correction of the energy gap.
        let gap_j = self.batt_j[k] - i.battery_energy_used_j;
        let p_el = self.batt_w[k] + gap_j / TRACK_TAU_S - self.base_load_w;
        let w = i.p2_speed_radps.max(1.0);
        let p_mech = if p_el >= 0.0 { p_el * ETA_FF } else { p_el / ETA_FF };
        let t_p2 = (p_mech / w).clamp(i.p2_torque_min_nm, i.p2_torque_max_nm);
        let t_eng = (trq_in - t_p2).clamp(0.0, i.engine_torque_max_nm.max(0.0));
        o.clutch_closed_req = true;
        o.engine_torque_req_nm = t_eng;
        o.p2_torque_req_nm = trq_in - t_eng;
        o.mode = if o.p2_torque_req_nm < -2.0 {
            Mode::Charge
        } else if o.p2_torque_req_nm > 2.0 {
            Mode::Boost
        } else {
            Mode::EngineOnly
        };
    }
}
