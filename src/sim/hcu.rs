//! The interface between the physics loop and the hybrid control unit (HCU).
//!
//! The loop fills [`HcuInputs`] at the start of every step, calls
//! [`Controller::step`] once, then component controllers clamp the
//! [`HcuOutputs`] requests to physical limits. All quantities are SI
//! (m/s, N·m, rad/s, W, J); temperatures are °C; SOC is a fraction 0..1.
//! No hybrid control logic lives in Rust: the compiled `.ems` VM implements
//! [`Controller`]; tests may use small test-only controllers.

/// Signals the plant hands the HCU each step (DOMAIN.md §1 step 3).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct HcuInputs {
    /// Simulation time at the start of the step.
    pub time_s: f64,
    /// Actual vehicle speed.
    pub v_mps: f64,
    /// Actual vehicle acceleration over the last step.
    pub a_mps2: f64,
    /// Target speed of the cycle at this step.
    pub v_target_mps: f64,
    /// Target acceleration of the cycle at this step.
    pub a_target_mps2: f64,
    /// Driver's wheel torque request (sum over driven wheels), + = traction.
    pub wheel_torque_req_nm: f64,
    /// Driver's wheel power request = wheel torque request × wheel speed.
    pub wheel_power_req_w: f64,
    /// Accelerator pedal equivalent of the request, 0..1 (1 = full load of the powertrain).
    pub pedal: f64,
    /// Brake pedal equivalent, 0..1.
    pub brake_pedal: f64,
    /// Kick-down: the request exceeds the pedal-equivalent limit.
    pub kickdown: bool,
    /// Road grade (angle, rad).
    pub grade_rad: f64,
    /// Battery state of charge (as the vehicle defines/displays it), 0..1.
    pub soc: f64,
    /// Net battery energy used since the start of the run (discharge positive).
    pub battery_energy_used_j: f64,
    /// Battery temperature.
    pub battery_temp_c: f64,
    /// Battery open-circuit voltage.
    pub battery_ocv_v: f64,
    /// Present discharge power limit of the battery (≥ 0).
    pub battery_power_dis_max_w: f64,
    /// Present charge power limit of the battery (≥ 0, magnitude).
    pub battery_power_chg_max_w: f64,
    /// Engaged gear (0 = neutral / none).
    pub gear: f64,
    /// Total ratio from the gearbox input shaft to the wheels (gear × final drive); 0 in neutral.
    pub ratio_total: f64,
    /// Engine is running (fuelled).
    pub engine_on: bool,
    /// Engine crankshaft speed.
    pub engine_speed_radps: f64,
    /// Engine full-load torque at the present speed.
    pub engine_torque_max_nm: f64,
    /// Coolant temperature.
    pub coolant_temp_c: f64,
    /// Gearbox input shaft speed (where a P2 machine sits).
    pub input_shaft_speed_radps: f64,
    /// P0 machine shaft speed (belt side); 0 if there is none.
    pub p0_speed_radps: f64,
    /// P0 machine torque limits at present speed (max ≥ 0, min ≤ 0), at its shaft.
    pub p0_torque_max_nm: f64,
    pub p0_torque_min_nm: f64,
    /// P2 (or single traction) machine shaft speed; 0 if there is none.
    pub p2_speed_radps: f64,
    /// P2 machine torque limits at present speed (max ≥ 0, min ≤ 0), at its shaft.
    pub p2_torque_max_nm: f64,
    pub p2_torque_min_nm: f64,
    /// User-selected drive mode: 0 Hybrid, 1 EV, 2 E-Save, 3 Charge.
    pub user_mode: f64,
    /// Ignition on. Off in a key-off window of the cycle (a soak), where the
    /// plant also keeps the engine off whatever the strategy requests.
    pub key_on: bool,
}

/// Requests the HCU writes each step. Component controllers clamp them.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct HcuOutputs {
    /// Engine should run (start it if off; stop it if on and false).
    pub engine_on_req: bool,
    /// Engine brake torque request at the crankshaft (clamped to full load / drag).
    pub engine_torque_req_nm: f64,
    /// P0 machine torque request at its shaft (+ motoring, − generating).
    pub p0_torque_req_nm: f64,
    /// P2 / traction machine torque request at its shaft (+ motoring, − generating).
    pub p2_torque_req_nm: f64,
    /// Separation clutch K0 between engine and P2/gearbox closed.
    pub clutch_closed_req: bool,
    /// Operating mode the strategy reports (for time shares and energy by mode).
    pub mode: Mode,
}

/// The fixed vocabulary of operating modes, so that summaries are comparable
/// across strategies. In `.ems` they are written `#ev`, `#charge`, ...
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[repr(u8)]
pub enum Mode {
    #[default]
    Standstill = 0,
    Ev = 1,
    EngineStart = 2,
    EngineOnly = 3,
    Charge = 4,
    Boost = 5,
    Regen = 6,
    Sailing = 7,
    EngineStop = 8,
    Brake = 9,
}

impl Mode {
    pub const ALL: [Mode; 10] = [
        Mode::Standstill,
        Mode::Ev,
        Mode::EngineStart,
        Mode::EngineOnly,
        Mode::Charge,
        Mode::Boost,
        Mode::Regen,
        Mode::Sailing,
        Mode::EngineStop,
        Mode::Brake,
    ];

    /// Name used in `.ems` (`#ev`), traces and summaries.
    pub fn name(self) -> &'static str {
        match self {
            Mode::Standstill => "standstill",
            Mode::Ev => "ev",
            Mode::EngineStart => "engine_start",
            Mode::EngineOnly => "engine_only",
            Mode::Charge => "charge",
            Mode::Boost => "boost",
            Mode::Regen => "regen",
            Mode::Sailing => "sailing",
            Mode::EngineStop => "engine_stop",
            Mode::Brake => "brake",
        }
    }

    pub fn from_name(s: &str) -> Option<Mode> {
        Mode::ALL.iter().copied().find(|m| m.name() == s)
    }

    /// Decode the VM's slot value; anything that is not an exact code is `None`.
    pub fn from_code(x: f64) -> Option<Mode> {
        if x.is_finite() && x >= 0.0 && x.fract() == 0.0 && (x as usize) < Mode::ALL.len() {
            Some(Mode::ALL[x as usize])
        } else {
            None
        }
    }
}

/// A hybrid control unit: called exactly once per simulation step.
/// Implementations must not allocate in `step`.
pub trait Controller {
    /// Back to the state at step 0 (initial states, timers and memories cleared).
    fn reset(&mut self);
    /// One control step: read `inputs`, write every field of `outputs`.
    fn step(&mut self, inputs: &HcuInputs, outputs: &mut HcuOutputs);
}
