//! Open-loop replay: the compiled strategy runs on a log's signals instead
//! of the plant's. It reads what the car read (speed, request, SOC, gear,
//! coolant, …) and its engine-running input follows its own engine request
//! (running once requested for the engine's crank time), as in closed loop;
//! nothing it decides feeds back into the logged signals.

use super::log_inputs::LogRun;
use crate::hcu::{Controller, HcuOutputs, Mode};
use crate::physics::motor::Motor;
use crate::sim::Plant;
use crate::vm::Vm;

/// What the replica decided at each step of one run.
#[derive(Clone, Debug, Default)]
pub struct Decisions {
    pub engine_on: Vec<bool>,
    /// Electrical power of the machines for the torques it requested
    /// (clamped to their limits), W, discharge +.
    pub machine_power_w: Vec<f64>,
    pub mode: Vec<Mode>,
}

impl Decisions {
    /// Buffers for `n` steps (reused across replays: no allocation per step).
    pub fn with_capacity(n: usize) -> Decisions {
        Decisions {
            engine_on: Vec::with_capacity(n),
            machine_power_w: Vec::with_capacity(n),
            mode: Vec::with_capacity(n),
        }
    }
}

fn machine_power(m: Option<&Motor>, w: f64, t_req: f64, lo: f64, hi: f64) -> f64 {
    match m {
        Some(m) => {
            let t = t_req.clamp(lo.min(0.0), hi.max(0.0));
            m.electrical_power_w(w, t, t * w)
        }
        None => 0.0,
    }
}

/// Replay `log` through `vm` (reset first) into `out` (cleared first).
pub fn replay(vm: &mut Vm, plant: &Plant, log: &LogRun, out: &mut Decisions) {
    vm.reset();
    out.engine_on.clear();
    out.machine_power_w.clear();
    out.mode.clear();
    let crank_s = plant
        .engine
        .as_ref()
        .map(|e| e.engine.start.crank_time_s)
        .unwrap_or(0.0);
    let mut requested_s = 0.0f64;
    let mut o = HcuOutputs::default();
    for inp in &log.inputs {
        let mut i = *inp;
        i.engine_on = requested_s >= crank_s && requested_s > 0.0;
        vm.step(&i, &mut o);
        let on = o.engine_on_req && i.key_on;
        requested_s = if on { requested_s + log.dt_s } else { 0.0 };
        let p = machine_power(
            plant.p2.as_ref(),
            i.p2_speed_radps,
            o.p2_torque_req_nm,
            i.p2_torque_min_nm,
            i.p2_torque_max_nm,
        ) + machine_power(
            plant.p0.as_ref().map(|u| &u.motor),
            i.p0_speed_radps,
            o.p0_torque_req_nm,
            i.p0_torque_min_nm,
            i.p0_torque_max_nm,
        );
        out.engine_on.push(on);
        out.machine_power_w.push(p);
        out.mode.push(o.mode);
    }
}
