//! The one list of plant↔HCU signals. Each entry declares a field of
//! [`HcuInputs`] / [`HcuOutputs`], the name a strategy binds it by, its kind
//! (unit dimension, bool or mode) and its meaning; the structs, the signal
//! tables the compiler binds names against ([`INPUTS`], [`OUTPUTS`]) and the
//! reference in `docs/semantics.md` (see [`super::reference`]) all come from
//! here, so they cannot drift apart.

use super::mode::Mode;
use crate::units::Dim;

/// Kind of value a signal carries.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SignalKind {
    Num(Dim),
    Bool,
    Mode,
}

/// A Rust field type that travels through an `f64` VM slot.
pub trait Slot: Copy {
    /// `None` for numbers (their dimension comes from the entry).
    const KIND: Option<SignalKind>;
    /// How the field is stored, for code that reads it in place.
    const REPR: FieldRepr;
    fn to_slot(self) -> f64;
    fn from_slot(x: f64) -> Self;
}

/// How an input field is stored in [`HcuInputs`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FieldRepr {
    F64,
    /// One byte, 0 or 1.
    Bool,
    /// Read it through [`InputSignal::read`].
    Other,
}

impl Slot for f64 {
    const KIND: Option<SignalKind> = None;
    const REPR: FieldRepr = FieldRepr::F64;
    #[inline]
    fn to_slot(self) -> f64 {
        self
    }
    #[inline]
    fn from_slot(x: f64) -> f64 {
        x
    }
}

impl Slot for bool {
    const KIND: Option<SignalKind> = Some(SignalKind::Bool);
    const REPR: FieldRepr = FieldRepr::Bool;
    #[inline]
    fn to_slot(self) -> f64 {
        if self {
            1.0
        } else {
            0.0
        }
    }
    #[inline]
    fn from_slot(x: f64) -> bool {
        x != 0.0
    }
}

impl Slot for Mode {
    const KIND: Option<SignalKind> = Some(SignalKind::Mode);
    const REPR: FieldRepr = FieldRepr::Other;
    #[inline]
    fn to_slot(self) -> f64 {
        self as u8 as f64
    }
    /// Anything that is not an exact mode code reads as the default mode.
    #[inline]
    fn from_slot(x: f64) -> Mode {
        Mode::from_code(x).unwrap_or_default()
    }
}

/// The kind of an entry: bool and mode fields by their type, numbers by the
/// dimension written in the entry. Evaluated at compile time (the tables are
/// statics), so a number without a dimension or a bool with one fails the build.
const fn kind_of<T: Slot>(dim: Option<Dim>) -> SignalKind {
    match (T::KIND, dim) {
        (Some(k), None) => k,
        (None, Some(d)) => SignalKind::Num(d),
        (None, None) => panic!("a numeric signal needs a dimension"),
        (Some(_), Some(_)) => panic!("a bool or mode signal takes no dimension"),
    }
}

macro_rules! opt_dim {
    () => {
        None
    };
    ($d:ident) => {
        Some(Dim::$d)
    };
}

/// The dimension's name as the entry writes it (`TORQUE`), "" for bool and mode.
macro_rules! dim_name {
    () => {
        ""
    };
    ($d:ident) => {
        stringify!($d)
    };
}

/// A plant signal a strategy may declare as `input`.
pub struct InputSignal {
    pub name: &'static str,
    pub kind: SignalKind,
    /// The dimension as named in the list (`TORQUE`; torque and energy share a `Dim`).
    pub dim_name: &'static str,
    pub doc: &'static str,
    pub read: fn(&HcuInputs) -> f64,
    /// Byte offset of the field in [`HcuInputs`] and its storage.
    pub offset: usize,
    pub repr: FieldRepr,
}

/// An actuator request a strategy may declare as `output`.
pub struct OutputSignal {
    pub name: &'static str,
    pub kind: SignalKind,
    pub dim_name: &'static str,
    pub actuator: Actuator,
    pub doc: &'static str,
}

macro_rules! inputs {
    ($( $(#[doc = $fdoc:literal])* $field:ident : $ty:ty = $name:literal [$($dim:ident)?] $doc:literal; )*) => {
        /// Signals the plant hands the HCU each step (`docs/physics.md`, "One
        /// step"). SI units; temperatures °C; SOC a fraction 0..1.
        #[derive(Clone, Copy, Debug, Default, PartialEq)]
        pub struct HcuInputs {
            $( $(#[doc = $fdoc])* pub $field: $ty, )*
        }

        /// Every plant input, in binding order (a strategy's input binds to an index here).
        pub static INPUTS: &[InputSignal] = &[
            $( InputSignal {
                name: $name,
                kind: kind_of::<$ty>(opt_dim!($($dim)?)),
                dim_name: dim_name!($($dim)?),
                doc: $doc,
                read: |i| Slot::to_slot(i.$field),
                offset: std::mem::offset_of!(HcuInputs, $field),
                repr: <$ty as Slot>::REPR,
            }, )*
        ];
    };
}

macro_rules! outputs {
    ($( $(#[doc = $fdoc:literal])* $field:ident : $ty:ty = $name:literal $act:ident [$($dim:ident)?] $doc:literal; )*) => {
        /// Requests the HCU writes each step. Component controllers clamp them.
        #[derive(Clone, Copy, Debug, Default, PartialEq)]
        pub struct HcuOutputs {
            $( $(#[doc = $fdoc])* pub $field: $ty, )*
        }

        /// Which actuator an output drives (one per [`HcuOutputs`] field).
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        pub enum Actuator {
            $( $act, )*
        }

        /// Every actuator request, in binding order.
        pub static OUTPUTS: &[OutputSignal] = &[
            $( OutputSignal {
                name: $name,
                kind: kind_of::<$ty>(opt_dim!($($dim)?)),
                dim_name: dim_name!($($dim)?),
                actuator: Actuator::$act,
                doc: $doc,
            }, )*
        ];

        /// Write one output slot value into the HCU output record.
        #[inline]
        pub fn write_output(out: &mut HcuOutputs, act: Actuator, x: f64) {
            match act {
                $( Actuator::$act => out.$field = Slot::from_slot(x), )*
            }
        }
    };
}

inputs! {
    /// Simulation time at the start of the step.
    time_s: f64 = "time" [TIME] "simulation time";
    /// Actual vehicle speed.
    v_mps: f64 = "v_veh" [VELOCITY] "vehicle speed";
    /// Actual vehicle acceleration over the last step.
    a_mps2: f64 = "a_veh" [ACCEL] "vehicle acceleration";
    /// Target speed of the cycle at this step.
    v_target_mps: f64 = "v_target" [VELOCITY] "cycle target speed";
    /// Target acceleration of the cycle at this step.
    a_target_mps2: f64 = "a_target" [ACCEL] "cycle target acceleration";
    /// Driver's wheel torque request (sum over driven wheels), + = traction.
    wheel_torque_req_nm: f64 = "trq_whl_req" [TORQUE] "driver wheel torque request (+ traction)";
    /// Driver's wheel power request = wheel torque request × wheel speed.
    wheel_power_req_w: f64 = "p_whl_req" [POWER] "driver wheel power request";
    /// Accelerator pedal equivalent of the request, 0..1 (1 = full load of the powertrain).
    pedal: f64 = "pedal" [NONE] "accelerator pedal equivalent 0..1";
    /// Brake pedal equivalent, 0..1.
    brake_pedal: f64 = "brake_pedal" [NONE] "brake pedal equivalent 0..1";
    /// Kick-down: the request exceeds the pedal-equivalent limit.
    kickdown: bool = "kickdown" [] "kick-down flag";
    /// Road grade (angle, rad).
    grade_rad: f64 = "grade" [NONE] "road grade angle (rad)";
    /// Battery state of charge (as the vehicle defines/displays it), 0..1.
    soc: f64 = "soc" [NONE] "battery state of charge (fraction; write `%`)";
    /// Net battery energy used since the start of the run (discharge positive).
    battery_energy_used_j: f64 = "e_batt_used" [ENERGY] "net battery energy used since start (discharge +)";
    /// Battery temperature.
    battery_temp_c: f64 = "t_batt" [TEMPERATURE] "battery temperature";
    /// Battery open-circuit voltage.
    battery_ocv_v: f64 = "u_ocv" [VOLTAGE] "battery open-circuit voltage";
    /// Present discharge power limit of the battery (≥ 0).
    battery_power_dis_max_w: f64 = "p_batt_dis_max" [POWER] "battery discharge power limit";
    /// Present charge power limit of the battery (≥ 0, magnitude).
    battery_power_chg_max_w: f64 = "p_batt_chg_max" [POWER] "battery charge power limit (magnitude)";
    /// Engaged gear (0 = neutral / none).
    gear: f64 = "gear" [NONE] "engaged gear (0 = neutral)";
    /// Total ratio from the gearbox input shaft to the wheels (gear × final drive); 0 in neutral.
    ratio_total: f64 = "i_total" [NONE] "gearbox input to wheel ratio (0 in neutral)";
    /// Engine is running (fuelled).
    engine_on: bool = "eng_running" [] "engine is running";
    /// Engine crankshaft speed.
    engine_speed_radps: f64 = "n_eng" [FREQUENCY] "engine speed";
    /// Engine full-load torque at the present speed.
    engine_torque_max_nm: f64 = "trq_eng_max" [TORQUE] "engine full-load torque at present speed";
    /// Coolant temperature.
    coolant_temp_c: f64 = "t_cool" [TEMPERATURE] "engine coolant temperature";
    /// Gearbox input shaft speed (where a P2 machine sits; a power split's ring).
    input_shaft_speed_radps: f64 = "n_in" [FREQUENCY] "gearbox input shaft speed (a power split's ring)";
    /// P0 machine shaft speed (belt side; a power split's MG1, on the sun); 0 if there is none.
    p0_speed_radps: f64 = "n_p0" [FREQUENCY] "P0 machine speed (a power split's MG1: the sun)";
    /// P0 machine motoring torque limit at present speed (≥ 0), at its shaft.
    p0_torque_max_nm: f64 = "trq_p0_max" [TORQUE] "P0 machine motoring torque limit";
    /// P0 machine generating torque limit at present speed (≤ 0), at its shaft.
    p0_torque_min_nm: f64 = "trq_p0_min" [TORQUE] "P0 machine generating torque limit (≤ 0)";
    /// P2 (or single traction) machine shaft speed; 0 if there is none.
    p2_speed_radps: f64 = "n_p2" [FREQUENCY] "P2 machine speed";
    /// P2 machine motoring torque limit at present speed (≥ 0), at its shaft.
    p2_torque_max_nm: f64 = "trq_p2_max" [TORQUE] "P2 machine motoring torque limit";
    /// P2 machine generating torque limit at present speed (≤ 0), at its shaft.
    p2_torque_min_nm: f64 = "trq_p2_min" [TORQUE] "P2 machine generating torque limit (≤ 0)";
    /// P4 e-axle machine shaft speed (tied to the wheels); 0 if there is none.
    p4_speed_radps: f64 = "n_p4" [FREQUENCY] "P4 e-axle machine speed";
    /// P4 machine motoring torque limit at present speed (≥ 0), at its shaft.
    p4_torque_max_nm: f64 = "trq_p4_max" [TORQUE] "P4 e-axle motoring torque limit";
    /// P4 machine generating torque limit at present speed (≤ 0), at its shaft.
    p4_torque_min_nm: f64 = "trq_p4_min" [TORQUE] "P4 e-axle generating torque limit (≤ 0)";
    /// P3 machine shaft speed (on the gearbox output, tied to the wheels); 0 if there is none.
    p3_speed_radps: f64 = "n_p3" [FREQUENCY] "P3 machine speed (gearbox output side)";
    /// P3 machine motoring torque limit at present speed (≥ 0), at its shaft.
    p3_torque_max_nm: f64 = "trq_p3_max" [TORQUE] "P3 machine motoring torque limit";
    /// P3 machine generating torque limit at present speed (≤ 0), at its shaft.
    p3_torque_min_nm: f64 = "trq_p3_min" [TORQUE] "P3 machine generating torque limit (≤ 0)";
    /// User-selected drive mode: 0 Hybrid, 1 EV, 2 E-Save, 3 Charge.
    user_mode: f64 = "user_mode" [NONE] "user mode: 0 Hybrid, 1 EV, 2 E-Save, 3 Charge";
    /// Ignition on. Off in a key-off window of the cycle (a soak), where the
    /// plant also keeps the engine off whatever the strategy requests.
    key_on: bool = "key_on" [] "ignition on (off in a key-off soak of the cycle)";
}

outputs! {
    /// Engine should run (start it if off; stop it if on and false).
    engine_on_req: bool = "eng_on" EngineOn [] "engine run request";
    /// Engine brake torque request at the crankshaft (clamped to full load / drag).
    engine_torque_req_nm: f64 = "eng_trq" EngineTorque [TORQUE] "engine torque request";
    /// P0 machine torque request at its shaft (+ motoring, − generating).
    /// A genset's or a power split's MG1 holds the engine speed instead.
    p0_torque_req_nm: f64 = "p0_trq" P0Torque [TORQUE] "P0 (BSG/HSG) torque request at its shaft (not used while it holds a genset's speed)";
    /// P2 / traction machine torque request at its shaft (+ motoring, − generating).
    p2_torque_req_nm: f64 = "p2_trq" P2Torque [TORQUE] "P2 / traction machine torque request at its shaft";
    /// P4 e-axle machine torque request at its shaft (+ motoring, − generating).
    p4_torque_req_nm: f64 = "p4_trq" P4Torque [TORQUE] "P4 e-axle machine torque request at its shaft";
    /// P3 machine torque request at its shaft (+ motoring, − generating).
    p3_torque_req_nm: f64 = "p3_trq" P3Torque [TORQUE] "P3 machine (gearbox output) torque request at its shaft";
    /// Separation clutch K0 between engine and P2/gearbox closed.
    clutch_closed_req: bool = "k0_close" ClutchClosed [] "separation clutch K0 closed";
    /// Speed of a decoupled engine (clutch open, or no mechanical path to the
    /// wheels): the crank-side machine holds it there and takes the engine's
    /// torque (a genset). 0 or below idle: the idle governor.
    engine_speed_req_radps: f64 = "eng_spd" EngineSpeed [FREQUENCY] "decoupled engine speed request (genset; 0 = idle)";
    /// Operating mode the strategy reports (for time shares and energy by mode).
    mode: Mode = "mode" Mode [] "operating mode (#ev, #charge, …)";
}

/// Index of the plant input called `name`.
pub fn input_signal(name: &str) -> Option<usize> {
    INPUTS.iter().position(|s| s.name == name)
}

/// Index of the actuator request called `name`.
pub fn output_signal(name: &str) -> Option<usize> {
    OUTPUTS.iter().position(|s| s.name == name)
}
