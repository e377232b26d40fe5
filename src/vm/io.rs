//! The plant signals a strategy may declare as `input`s and the actuator
//! requests it may declare as `output`s. A strategy names them; the binder
//! checks the declared unit's dimension against the signal's.

use crate::sim::hcu::{HcuInputs, HcuOutputs, Mode};
use crate::units::Dim;

/// Kind of value a signal carries.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SignalKind {
    Num(Dim),
    Bool,
    Mode,
}

pub struct InputSignal {
    pub name: &'static str,
    pub kind: SignalKind,
    pub doc: &'static str,
    pub read: fn(&HcuInputs) -> f64,
}

fn b(x: bool) -> f64 {
    if x {
        1.0
    } else {
        0.0
    }
}

macro_rules! num {
    ($name:literal, $dim:expr, $doc:literal, |$i:ident| $e:expr) => {
        InputSignal {
            name: $name,
            kind: SignalKind::Num($dim),
            doc: $doc,
            read: |$i| $e,
        }
    };
}

pub static INPUTS: &[InputSignal] = &[
    num!("time", Dim::TIME, "simulation time", |i| i.time_s),
    num!("v_veh", Dim::VELOCITY, "vehicle speed", |i| i.v_mps),
    num!("a_veh", Dim::ACCEL, "vehicle acceleration", |i| i.a_mps2),
    num!("v_target", Dim::VELOCITY, "cycle target speed", |i| i.v_target_mps),
    num!("a_target", Dim::ACCEL, "cycle target acceleration", |i| i.a_target_mps2),
    num!(
        "trq_whl_req",
        Dim::TORQUE,
        "driver wheel torque request (+ traction)",
        |i| i.wheel_torque_req_nm
    ),
    num!("p_whl_req", Dim::POWER, "driver wheel power request", |i| i
        .wheel_power_req_w),
    num!("pedal", Dim::NONE, "accelerator pedal equivalent 0..1", |i| i.pedal),
    num!("brake_pedal", Dim::NONE, "brake pedal equivalent 0..1", |i| i
        .brake_pedal),
    InputSignal {
        name: "kickdown",
        kind: SignalKind::Bool,
        doc: "kick-down flag",
        read: |i| b(i.kickdown),
    },
    num!("grade", Dim::NONE, "road grade angle (rad)", |i| i.grade_rad),
    num!("soc", Dim::NONE, "battery state of charge (fraction; write `%`)", |i| i
        .soc),
    num!(
        "e_batt_used",
        Dim::ENERGY,
        "net battery energy used since start (discharge +)",
        |i| i.battery_energy_used_j
    ),
    num!("t_batt", Dim::TEMPERATURE, "battery temperature", |i| i.battery_temp_c),
    num!("u_ocv", Dim::VOLTAGE, "battery open-circuit voltage", |i| i
        .battery_ocv_v),
    num!("p_batt_dis_max", Dim::POWER, "battery discharge power limit", |i| i
        .battery_power_dis_max_w),
    num!(
        "p_batt_chg_max",
        Dim::POWER,
        "battery charge power limit (magnitude)",
        |i| i.battery_power_chg_max_w
    ),
    num!("gear", Dim::NONE, "engaged gear (0 = neutral)", |i| i.gear),
    num!(
        "i_total",
        Dim::NONE,
        "gearbox input to wheel ratio (0 in neutral)",
        |i| i.ratio_total
    ),
    InputSignal {
        name: "eng_running",
        kind: SignalKind::Bool,
        doc: "engine is running",
        read: |i| b(i.engine_on),
    },
    num!("n_eng", Dim::FREQUENCY, "engine speed", |i| i.engine_speed_radps),
    num!(
        "trq_eng_max",
        Dim::TORQUE,
        "engine full-load torque at present speed",
        |i| i.engine_torque_max_nm
    ),
    num!("t_cool", Dim::TEMPERATURE, "engine coolant temperature", |i| i
        .coolant_temp_c),
    num!("n_in", Dim::FREQUENCY, "gearbox input shaft speed", |i| i
        .input_shaft_speed_radps),
    num!("n_p0", Dim::FREQUENCY, "P0 machine speed", |i| i.p0_speed_radps),
    num!("trq_p0_max", Dim::TORQUE, "P0 machine motoring torque limit", |i| i
        .p0_torque_max_nm),
    num!(
        "trq_p0_min",
        Dim::TORQUE,
        "P0 machine generating torque limit (≤ 0)",
        |i| i.p0_torque_min_nm
    ),
    num!("n_p2", Dim::FREQUENCY, "P2 machine speed", |i| i.p2_speed_radps),
    num!("trq_p2_max", Dim::TORQUE, "P2 machine motoring torque limit", |i| i
        .p2_torque_max_nm),
    num!(
        "trq_p2_min",
        Dim::TORQUE,
        "P2 machine generating torque limit (≤ 0)",
        |i| i.p2_torque_min_nm
    ),
    num!(
        "user_mode",
        Dim::NONE,
        "user mode: 0 Hybrid, 1 EV, 2 E-Save, 3 Charge",
        |i| i.user_mode
    ),
    InputSignal {
        name: "key_on",
        kind: SignalKind::Bool,
        doc: "ignition on (off in a key-off soak of the cycle)",
        read: |i| b(i.key_on),
    },
];

/// Which actuator an output drives.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Actuator {
    EngineOn,
    EngineTorque,
    P0Torque,
    P2Torque,
    ClutchClosed,
    Mode,
}

pub struct OutputSignal {
    pub name: &'static str,
    pub kind: SignalKind,
    pub actuator: Actuator,
    pub doc: &'static str,
}

pub static OUTPUTS: &[OutputSignal] = &[
    OutputSignal {
        name: "eng_on",
        kind: SignalKind::Bool,
        actuator: Actuator::EngineOn,
        doc: "engine run request",
    },
    OutputSignal {
        name: "eng_trq",
        kind: SignalKind::Num(Dim::TORQUE),
        actuator: Actuator::EngineTorque,
        doc: "engine torque request",
    },
    OutputSignal {
        name: "p0_trq",
        kind: SignalKind::Num(Dim::TORQUE),
        actuator: Actuator::P0Torque,
        doc: "P0 (BSG/HSG) torque request at its shaft",
    },
    OutputSignal {
        name: "p2_trq",
        kind: SignalKind::Num(Dim::TORQUE),
        actuator: Actuator::P2Torque,
        doc: "P2 / traction machine torque request at its shaft",
    },
    OutputSignal {
        name: "k0_close",
        kind: SignalKind::Bool,
        actuator: Actuator::ClutchClosed,
        doc: "separation clutch K0 closed",
    },
    OutputSignal {
        name: "mode",
        kind: SignalKind::Mode,
        actuator: Actuator::Mode,
        doc: "operating mode (#ev, #charge, …)",
    },
];

pub fn input_signal(name: &str) -> Option<usize> {
    INPUTS.iter().position(|s| s.name == name)
}

pub fn output_signal(name: &str) -> Option<usize> {
    OUTPUTS.iter().position(|s| s.name == name)
}

/// Write one output slot value into the HCU output record.
pub fn write_output(out: &mut HcuOutputs, act: Actuator, x: f64) {
    match act {
        Actuator::EngineOn => out.engine_on_req = x != 0.0,
        Actuator::EngineTorque => out.engine_torque_req_nm = x,
        Actuator::P0Torque => out.p0_torque_req_nm = x,
        Actuator::P2Torque => out.p2_torque_req_nm = x,
        Actuator::ClutchClosed => out.clutch_closed_req = x != 0.0,
        Actuator::Mode => out.mode = Mode::from_code(x).unwrap_or_default(),
    }
}
