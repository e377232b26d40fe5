//! Open-loop replay: the compiled strategy runs on a log's signals instead
//! of the plant's. It reads what the car read (speed, request, SOC, gear,
//! coolant, …) and its engine-running input follows its own engine request
//! (running once requested for the engine's crank time), as in closed loop;
//! nothing it decides feeds back into the logged signals. A gear change in
//! the log interrupts the torque into the gearbox for the gearbox's shift
//! time, as the plant's shift does: the car's logged power holds that gap.

use super::log_inputs::LogRun;
use crate::hcu::{Controller, HcuOutputs, Mode};
use crate::physics::motor::Motor;
use crate::physics::transmission::GearboxState;
use crate::sim::Plant;
use crate::vm::Vm;

/// What the replica decided at each step of one run.
#[derive(Clone, Debug, Default)]
pub struct Decisions {
    pub engine_on: Vec<bool>,
    /// Electrical power of the machines for the torques it requested
    /// (clamped to their limits), W, discharge +.
    pub machine_power_w: Vec<f64>,
    /// Engine torque it requested, within the engine's full load, N·m.
    pub engine_torque_nm: Vec<f64>,
    pub mode: Vec<Mode>,
}

impl Decisions {
    /// Buffers for `n` steps (reused across replays: no allocation per step).
    pub fn with_capacity(n: usize) -> Decisions {
        Decisions {
            engine_on: Vec::with_capacity(n),
            machine_power_w: Vec::with_capacity(n),
            engine_torque_nm: Vec::with_capacity(n),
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

/// The machines' torques after the plant's regen blending: braking, they
/// may take only the brakes' regenerative share of the request (as
/// `Plant::blend_regen` does in closed loop).
/// Returns the torques of P0, P2, P3 and P4.
fn blend_regen(plant: &Plant, i: &crate::hcu::HcuInputs, o: &HcuOutputs) -> [f64; 4] {
    let (mut t_p0, mut t_p2) = (o.p0_torque_req_nm, o.p2_torque_req_nm);
    let (mut t_p3, mut t_p4) = (o.p3_torque_req_nm, o.p4_torque_req_nm);
    let req = i.wheel_torque_req_nm;
    if !(req < 0.0 && (i.ratio_total > 0.0 || plant.past_gearbox())) {
        return [t_p0, t_p2, t_p3, t_p4];
    }
    let w_m = plant.regen_window_speed(i.p2_speed_radps, i.p3_speed_radps, i.p0_speed_radps);
    let share = plant.regen_share(req, i.v_mps, w_m);
    let belt = plant.p0.as_ref().map(|u| u.belt_ratio).unwrap_or(0.0);
    let k0 = if o.clutch_closed_req { belt * i.ratio_total } else { 0.0 };
    let mut neg = t_p0.min(0.0) * k0 + t_p2.min(0.0) * i.ratio_total;
    for (m, t) in [(&plant.p3, t_p3), (&plant.p4, t_p4)] {
        if let Some(m) = m {
            neg += t.min(0.0) * m.ratio;
        }
    }
    let allowed = share * req;
    if neg < allowed {
        let sc = if neg < 0.0 { allowed / neg } else { 0.0 };
        for t in [&mut t_p0, &mut t_p2, &mut t_p3, &mut t_p4] {
            if *t < 0.0 {
                *t *= sc;
            }
        }
    }
    [t_p0, t_p2, t_p3, t_p4]
}

/// The requests with the torque into the gearbox scaled by `shift_f` (the
/// engine's, the P2's, the P0's with the clutch closed), as
/// `Act::interrupt_for_shift` does in closed loop.
fn cut_for_shift(mut o: HcuOutputs, shift_f: f64) -> HcuOutputs {
    if shift_f < 1.0 {
        o.engine_torque_req_nm *= shift_f;
        o.p2_torque_req_nm *= shift_f;
        if o.clutch_closed_req {
            o.p0_torque_req_nm *= shift_f;
        }
    }
    o
}

/// Replay `log` through `vm` (reset first) into `out` (cleared first).
pub fn replay(vm: &mut Vm, plant: &Plant, log: &LogRun, out: &mut Decisions) {
    vm.reset();
    out.engine_on.clear();
    out.machine_power_w.clear();
    out.engine_torque_nm.clear();
    out.mode.clear();
    let crank_s = plant
        .engine
        .as_ref()
        .map(|e| e.engine.start.crank_time_s)
        .unwrap_or(0.0);
    let mut requested_s = 0.0f64;
    let mut o = HcuOutputs::default();
    let mut gb = GearboxState::default();
    // Logged gears are whole numbers (`log_inputs`).
    let mut gear = log.inputs.first().map_or(0, |i| i.gear as u8);
    for inp in &log.inputs {
        let mut i = *inp;
        i.engine_on = requested_s >= crank_s && requested_s > 0.0;
        vm.step(&i, &mut o);
        let on = o.engine_on_req && i.key_on;
        requested_s = if on { requested_s + log.dt_s } else { 0.0 };
        // A logged gear change interrupts the torque into the box for the
        // gearbox's shift time, as in closed loop: the car's power holds
        // that gap.
        plant.gearbox.begin_shift(&mut gb, gear, i.gear as u8, i.v_mps);
        gear = i.gear as u8;
        let o = cut_for_shift(o, plant.gearbox.take_shift_factor(&mut gb, log.dt_s));
        let [t_p0, t_p2, t_p3, t_p4] = blend_regen(plant, &i, &o);
        let p = machine_power(
            plant.p2.as_ref(),
            i.p2_speed_radps,
            t_p2,
            i.p2_torque_min_nm,
            i.p2_torque_max_nm,
        ) + machine_power(
            plant.p0.as_ref().map(|u| &u.motor),
            i.p0_speed_radps,
            t_p0,
            i.p0_torque_min_nm,
            i.p0_torque_max_nm,
        ) + machine_power(
            plant.p3.as_ref().map(|u| &u.motor),
            i.p3_speed_radps,
            t_p3,
            i.p3_torque_min_nm,
            i.p3_torque_max_nm,
        ) + machine_power(
            plant.p4.as_ref().map(|u| &u.motor),
            i.p4_speed_radps,
            t_p4,
            i.p4_torque_min_nm,
            i.p4_torque_max_nm,
        );
        // What the battery lets through (the plant scales the machines to it).
        let p = if plant.battery.is_some() {
            p.clamp(-i.battery_power_chg_max_w, i.battery_power_dis_max_w)
        } else {
            p
        };
        out.engine_on.push(on);
        out.machine_power_w.push(p);
        out.engine_torque_nm
            .push(o.engine_torque_req_nm.clamp(0.0, i.engine_torque_max_nm.max(0.0)));
        out.mode.push(o.mode);
    }
}
