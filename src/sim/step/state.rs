//! The plant state carried from one step to the next.

use crate::physics::battery::BatteryState;
use crate::physics::driver::DriverState;
use crate::physics::motor::MotorState;
use crate::physics::thermal::ThermalState;
use crate::physics::transmission::GearboxState;
use crate::sim::plant::Plant;

/// Where a run starts: a bundled cycle starts standing with the engine off;
/// a measured log may start on the move with its engine running.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct InitialState {
    /// Vehicle speed at the first step, m/s (finite, ≥ 0: the caller's input
    /// checks bound it).
    pub v_mps: f64,
    /// The engine runs at the first step (ignored without an engine).
    pub engine_on: bool,
}

/// Plant state between steps.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct State {
    pub v: f64,
    pub a: f64,
    pub s: f64,
    pub gb: GearboxState,
    pub drv: DriverState,
    pub eng_on: bool,
    pub crank_left_s: f64,
    /// Engine and P2/pump shaft speeds of the last step, rad/s.
    pub eng_w: f64,
    pub pump_w: f64,
    pub th: ThermalState,
    pub p0: MotorState,
    pub p2: MotorState,
    pub p3: MotorState,
    pub p4: MotorState,
    pub bat: BatteryState,
    pub deficit12_j: f64,
    pub pedal: f64,
    pub kickdown: bool,
    /// ∫U·i dt, J (discharge +).
    pub batt_used_j: f64,
    pub starts: u32,
}

impl State {
    /// The state at the first step: standing with the engine off, or as
    /// `init` says (a log that starts on the move, engine running).
    pub fn initial(p: &Plant, init: &InitialState) -> State {
        let v = init.v_mps;
        let gear = p.gearbox.settled_gear(v, p.body.wheel_radius_m);
        let w_g = v / p.body.wheel_radius_m * p.gearbox.ratio_total(gear);
        let eng_on = init.engine_on && p.engine.is_some();
        let idle = p.engine.as_ref().map(|e| e.engine.idle_radps).unwrap_or(0.0);
        State {
            v,
            a: 0.0,
            s: 0.0,
            gb: GearboxState {
                gear,
                ..GearboxState::default()
            },
            drv: DriverState::default(),
            eng_on,
            crank_left_s: 0.0,
            eng_w: if eng_on { w_g.max(idle) } else { 0.0 },
            pump_w: w_g,
            th: ThermalState::at(p.engine.as_ref().map(|e| e.initial_temp_c).unwrap_or(p.ambient_c)),
            p0: MotorState {
                peak_budget_s: p.p0.as_ref().map(|m| m.motor.peak_time_s).unwrap_or(0.0),
            },
            p2: MotorState {
                peak_budget_s: p.p2.as_ref().map(|m| m.peak_time_s).unwrap_or(0.0),
            },
            p3: MotorState {
                peak_budget_s: p.p3.as_ref().map(|m| m.motor.peak_time_s).unwrap_or(0.0),
            },
            p4: MotorState {
                peak_budget_s: p.p4.as_ref().map(|m| m.motor.peak_time_s).unwrap_or(0.0),
            },
            bat: BatteryState {
                soc: p.soc0,
                temp_c: p.battery_temp0_c,
                peak_budget_s: p.battery.as_ref().map(|b| b.limits.peak_time_s).unwrap_or(0.0),
            },
            deficit12_j: 0.0,
            pedal: 0.0,
            kickdown: false,
            batt_used_j: 0.0,
            starts: 0,
        }
    }
}
