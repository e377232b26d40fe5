//! The vehicle file (`vehicles/*.ron`) as serde structs.
//!
//! Every struct denies unknown fields. Names carry units (`_rpm`, `_kmh`,
//! `_nm`, `_w`, `_c`); SOC values are fractions 0..1. 1-D curves are
//! `(x_unit: [...], y_unit: [...])`; 2-D maps are rows over the first axis:
//! `map[i][j]` belongs to `(first[i], second[j])`. Optional components are
//! written as a plain struct (the loader enables RON's `implicit_some`) or `None`.
//! Physical consistency is checked by `validate.rs`, not here.

pub use super::topology::{CouplingSpec, PartSpec, TopologySpec};
use crate::hcu::calibration::Calibration;
pub use crate::hcu::Architecture;
use serde::Deserialize;

#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct VehicleSpec {
    pub name: String,
    #[serde(default)]
    pub description: String,
    /// The powertrain's composition (docs/vehicle.md, section 2).
    #[serde(default)]
    pub topology: Option<TopologySpec>,
    /// A name for a composition (`p2`, `power_split`, ...): a shorthand for
    /// `topology`, or beside it a statement the checks hold it to.
    #[serde(default)]
    pub architecture: Option<Architecture>,
    /// Path of the default `.ems` strategy, relative to the vehicle file.
    pub strategy: String,
    #[serde(default)]
    pub calibration: Calibration,
    pub body: BodySpec,
    pub road_load: RoadLoads,
    #[serde(default = "default_ambient_c")]
    pub ambient_temp_c: f64,
    #[serde(default)]
    pub driver: DriverSpec,
    #[serde(default)]
    pub engine: Option<EngineSpec>,
    /// Belt starter-generator on the crankshaft.
    #[serde(default)]
    pub p0: Option<P0Spec>,
    /// P2 machine on the gearbox input (the traction motor of a BEV).
    #[serde(default)]
    pub p2: Option<MotorSpec>,
    /// P3: a machine on the gearbox output, through its own reduction and
    /// then the final drive.
    #[serde(default)]
    pub p3: Option<P3Spec>,
    /// P4 e-axle: a machine driving the other axle through its own reduction.
    #[serde(default)]
    pub p4: Option<P4Spec>,
    /// Power split: the planetary gear set joining engine (carrier), `p0`
    /// (MG1, sun) and the output (ring, the reduction's input, where `p2` sits).
    #[serde(default)]
    pub planetary: Option<PlanetarySpec>,
    pub transmission: TransmissionSpec,
    #[serde(default)]
    pub battery: Option<BatterySpec>,
    pub electrical: ElectricalSpec,
    pub brakes: BrakesSpec,
    /// Rated figures the marked map blocks are generated from (`emsc vehicle maps`).
    #[serde(default)]
    pub generate: Option<GenerateSpec>,
}

fn default_ambient_c() -> f64 {
    23.0
}

#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Drive {
    Fwd,
    Rwd,
    Awd,
}

#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct BodySpec {
    pub curb_mass_kg: f64,
    /// Dynamic rolling radius.
    pub wheel_radius_m: f64,
    #[serde(default = "default_rotating")]
    pub rotating_mass_factor: f64,
    pub drive: Drive,
    /// Static share of the test mass on the driven axle(s).
    pub driven_axle_load_share: f64,
    #[serde(default = "one")]
    pub tyre_road_friction: f64,
}

fn default_rotating() -> f64 {
    1.03
}
fn one() -> f64 {
    1.0
}

/// Test mass and coast-down coefficients for one regulation.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RoadLoad {
    pub test_mass_kg: f64,
    pub f0_n: f64,
    pub f1_n_per_kmh: f64,
    pub f2_n_per_kmh2: f64,
}

#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RoadLoads {
    pub nedc: RoadLoad,
    pub wltp: RoadLoad,
}

#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct DriverSpec {
    pub tau_s: f64,
    pub ti_s: f64,
    pub brake_tau_s: f64,
    pub brake_ti_s: f64,
    pub reset_speed_kmh: f64,
    pub kickdown_pedal: f64,
    pub integral_limit_n: f64,
}

impl Default for DriverSpec {
    fn default() -> Self {
        let d = crate::physics::driver::DriverParams::default();
        DriverSpec {
            tau_s: d.tau_s,
            ti_s: d.ti_s,
            brake_tau_s: d.brake_tau_s,
            brake_ti_s: d.brake_ti_s,
            reset_speed_kmh: d.reset_speed_mps * 3.6,
            kickdown_pedal: d.kickdown_pedal,
            integral_limit_n: d.integral_limit_n,
        }
    }
}

/// Torque over speed.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TorqueCurve {
    pub speed_rpm: Vec<f64>,
    pub torque_nm: Vec<f64>,
}

#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum FuelKind {
    Diesel,
    Gasoline,
}

/// Fuel rate over engine speed × brake torque: `fuel_gps[i][j]` at `(speed_rpm[i], torque_nm[j])`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FuelMap {
    pub speed_rpm: Vec<f64>,
    pub torque_nm: Vec<f64>,
    pub fuel_gps: Vec<Vec<f64>>,
}

#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum StarterSpec {
    Starter12v,
    P0,
    P2,
}

#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct StartSpec {
    pub starter: StarterSpec,
    pub crank_time_s: f64,
    pub crank_torque_nm: f64,
    pub crank_speed_rpm: f64,
    /// Electrical → mechanical efficiency of a 12 V starter.
    #[serde(default = "half")]
    pub starter_efficiency: f64,
}

fn half() -> f64 {
    0.5
}

#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct EngineThermalSpec {
    pub block_heat_capacity_j_per_k: f64,
    pub coolant_heat_capacity_j_per_k: f64,
    pub oil_heat_capacity_j_per_k: f64,
    pub block_coolant_w_per_k: f64,
    pub block_coolant_pump_off_w_per_k: f64,
    pub block_oil_w_per_k: f64,
    pub block_ambient_w_per_k: f64,
    pub oil_ambient_w_per_k: f64,
    pub coolant_ambient_w_per_k: f64,
    pub radiator_w_per_k: f64,
    pub thermostat_open_c: f64,
    pub thermostat_full_c: f64,
    pub pump_on_block_c: f64,
    pub wall_heat_fraction: f64,
}

#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct EngineSpec {
    pub fuel: FuelKind,
    pub displacement_l: f64,
    pub idle_speed_rpm: f64,
    pub max_speed_rpm: f64,
    pub full_load: TorqueCurve,
    /// Motoring torque (≤ 0) over speed.
    pub drag: TorqueCurve,
    pub fuel_map_hot: FuelMap,
    #[serde(default)]
    pub fuel_map_cold: Option<FuelMap>,
    #[serde(default = "cold_c")]
    pub cold_map_temp_c: f64,
    #[serde(default = "hot_c")]
    pub hot_map_temp_c: f64,
    pub start: StartSpec,
    pub thermal: EngineThermalSpec,
    /// Initial temperature of block, coolant and oil; ambient when absent (cold start).
    #[serde(default)]
    pub initial_temp_c: Option<f64>,
    /// How fast a decoupled engine follows a speed request (a genset held by
    /// its crank-side machine), rpm per second.
    #[serde(default = "free_speed_rate")]
    pub free_speed_rate_rpm_per_s: f64,
}

fn free_speed_rate() -> f64 {
    2000.0
}

fn cold_c() -> f64 {
    20.0
}
fn hot_c() -> f64 {
    70.0
}

/// Efficiency over speed × signed shaft torque: `efficiency[i][j]` at `(speed_rpm[i], torque_nm[j])`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct EfficiencyMap {
    pub speed_rpm: Vec<f64>,
    pub torque_nm: Vec<f64>,
    pub efficiency: Vec<Vec<f64>>,
}

#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MotorSpec {
    #[serde(default)]
    pub kind: String,
    pub max_speed_rpm: f64,
    /// Motoring peak torque (≥ 0) over shaft speed.
    pub peak_torque: TorqueCurve,
    pub cont_torque: TorqueCurve,
    /// Generating limits as magnitudes (≥ 0); the motoring curves when absent.
    #[serde(default)]
    pub peak_gen_torque: Option<TorqueCurve>,
    #[serde(default)]
    pub cont_gen_torque: Option<TorqueCurve>,
    pub peak_time_s: f64,
    pub recovery_time_s: f64,
    pub efficiency: EfficiencyMap,
    pub inverter_efficiency: f64,
    /// Zero-current drag torque magnitude over speed.
    pub drag_torque: TorqueCurve,
}

#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct P0Spec {
    /// Machine speed / crankshaft speed.
    pub belt_ratio: f64,
    pub machine: MotorSpec,
}

/// A simple planetary gear set: engine on the carrier, MG1 on the sun, the
/// ring on the output shaft.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PlanetarySpec {
    pub sun_teeth: f64,
    pub ring_teeth: f64,
}

/// A machine tied to the wheels through a fixed reduction of its own: a P3
/// on the gearbox output, or a P4 e-axle on the axle the gearbox does not
/// drive ("through the road").
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct GearedMachineSpec {
    /// Machine speed / the speed of the shaft it drives: for a P4 the
    /// wheels (the e-axle's reduction and differential), for a P3 the
    /// gearbox output (the final drive follows).
    pub ratio: f64,
    /// Efficiency of that reduction, the same both ways (0..1].
    pub gear_efficiency: f64,
    pub machine: MotorSpec,
}

/// A P3: a machine on the gearbox output shaft.
pub type P3Spec = GearedMachineSpec;
/// A P4 e-axle.
pub type P4Spec = GearedMachineSpec;

#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum GearboxKindSpec {
    Manual,
    Dct,
    Automatic,
    SingleSpeed,
}

#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ShiftRuleSpec {
    pub pedal: Vec<f64>,
    /// Gearbox input speed above which to shift up, per pedal point.
    pub upshift_rpm: Vec<f64>,
    pub downshift_rpm: Vec<f64>,
    #[serde(default = "one")]
    pub min_time_in_gear_s: f64,
}

#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TorqueConverterSpec {
    pub speed_ratio: Vec<f64>,
    pub capacity_rpm_per_sqrt_nm: Vec<f64>,
    pub torque_ratio: Vec<f64>,
    pub lockup_min_gear: u8,
    /// Turbine speed above which the lock-up clutch closes.
    pub lockup_speed_rpm: f64,
}

/// Gearbox drag torque at the input: `torque_nm` + `per_1000rpm_nm` per
/// 1000 rpm of input speed, whatever the torque carried.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SpinLossSpec {
    pub torque_nm: f64,
    pub per_1000rpm_nm: f64,
}

#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TransmissionSpec {
    pub kind: GearboxKindSpec,
    pub gear_ratios: Vec<f64>,
    pub gear_efficiency: Vec<f64>,
    /// Load-independent drag at the gearbox input (pump, clutch and bearing
    /// drag); `gear_efficiency` is then the torque-proportional part only.
    #[serde(default)]
    pub spin_loss: Option<SpinLossSpec>,
    pub final_drive_ratio: f64,
    pub final_drive_efficiency: f64,
    #[serde(default)]
    pub shift_time_s: f64,
    #[serde(default)]
    pub shift_torque_factor: f64,
    /// Follow the cycle's gear profile where it has one.
    #[serde(default)]
    pub use_cycle_gears: bool,
    #[serde(default)]
    pub shift_rule: Option<ShiftRuleSpec>,
    /// Engine speed held while the launch clutch slips; idle when absent.
    #[serde(default)]
    pub launch_speed_rpm: Option<f64>,
    #[serde(default)]
    pub torque_converter: Option<TorqueConverterSpec>,
}

#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct OcvSpec {
    pub a: f64,
    pub b: f64,
    pub c: f64,
    pub d: f64,
    pub m: f64,
    pub n: f64,
}

/// Cell resistance over SOC × temperature: `r_cell_ohm[i][j]` at `(soc[i], temp_c[j])`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ResistanceMap {
    pub soc: Vec<f64>,
    pub temp_c: Vec<f64>,
    pub r_cell_ohm: Vec<Vec<f64>>,
}

#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CurrentLimitsSpec {
    pub discharge_peak_a: f64,
    pub discharge_cont_a: f64,
    pub charge_peak_a: f64,
    pub charge_cont_a: f64,
    pub peak_time_s: f64,
    pub recovery_time_s: f64,
}

#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SocRange {
    pub min: f64,
    pub max: f64,
}

#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct BatteryThermalSpec {
    pub heat_capacity_j_per_k: f64,
    pub h_w_per_k: f64,
    /// Coolant temperature for a liquid-cooled pack; ambient air when absent.
    #[serde(default)]
    pub coolant_temp_c: Option<f64>,
}

#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct BatterySpec {
    #[serde(default)]
    pub chemistry: String,
    pub cells_series: u32,
    pub cells_parallel: u32,
    pub cell_capacity_ah: f64,
    pub ocv: OcvSpec,
    pub r_discharge: ResistanceMap,
    pub r_charge: ResistanceMap,
    pub coulombic_efficiency: f64,
    pub current_limits: CurrentLimitsSpec,
    pub cell_voltage_min_v: f64,
    pub cell_voltage_max_v: f64,
    #[serde(default)]
    pub max_discharge_power_w: Option<f64>,
    #[serde(default)]
    pub max_charge_power_w: Option<f64>,
    /// True-SOC window the BMS keeps.
    pub soc_window: SocRange,
    /// True SOC shown as 0 % and 100 % (the displayed SOC the HCU reads); 0..1 when absent.
    #[serde(default)]
    pub soc_display: Option<SocRange>,
    /// Initial true SOC.
    pub soc_initial: f64,
    pub thermal: BatteryThermalSpec,
    #[serde(default)]
    pub initial_temp_c: Option<f64>,
}

#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ConverterSpec {
    pub efficiency: f64,
    pub max_power_w: f64,
}

#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ElectricalSpec {
    /// 12 V auxiliary load.
    pub aux_load_w: f64,
    /// Most the supply adds to recharge the 12 V battery after a deficit.
    #[serde(default = "recharge_w")]
    pub recharge_power_w: f64,
    /// DC/DC from the traction battery (hybrids, BEV).
    #[serde(default)]
    pub dcdc: Option<ConverterSpec>,
    /// Engine-driven alternator (conventional).
    #[serde(default)]
    pub alternator: Option<ConverterSpec>,
}

fn recharge_w() -> f64 {
    300.0
}

#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RegenShareSpec {
    pub decel_mps2: Vec<f64>,
    pub speed_kmh: Vec<f64>,
    /// `share[i][j]` at `(decel_mps2[i], speed_kmh[j])`.
    pub share: Vec<Vec<f64>>,
}

#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct VehicleSpeedWindow {
    pub speed_kmh: Vec<f64>,
    pub factor: Vec<f64>,
}

#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MotorSpeedWindow {
    pub speed_rpm: Vec<f64>,
    pub factor: Vec<f64>,
}

#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(rename_all = "snake_case")]
pub enum RegenWindowSpec {
    VehicleSpeed(VehicleSpeedWindow),
    MotorSpeed(MotorSpeedWindow),
}

#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct BrakesSpec {
    pub regen_share: RegenShareSpec,
    pub regen_window: RegenWindowSpec,
    #[serde(default = "max_decel")]
    pub max_decel_mps2: f64,
}

fn max_decel() -> f64 {
    9.81
}

/// Rated figures for the generated maps (docs/vehicle.md, "Generated maps").
/// Fuel, displacement, idle and maximum speed come from `engine`; a machine's
/// maximum speed from its own `max_speed_rpm`.
#[derive(Clone, Debug, Default, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct GenerateSpec {
    #[serde(default)]
    pub engine: Option<EngineRatingSpec>,
    #[serde(default)]
    pub p0: Option<MotorRatingSpec>,
    #[serde(default)]
    pub p2: Option<MotorRatingSpec>,
    #[serde(default)]
    pub p3: Option<MotorRatingSpec>,
    #[serde(default)]
    pub p4: Option<MotorRatingSpec>,
    #[serde(default)]
    pub battery: Option<BatteryRatingSpec>,
}

#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct EngineRatingSpec {
    pub rated_power_kw: f64,
    pub rated_speed_rpm: f64,
    pub max_torque_nm: f64,
    pub max_torque_from_rpm: f64,
    pub max_torque_to_rpm: f64,
    pub best_bsfc_g_per_kwh: f64,
    /// Turbocharged: less torque at idle (turbo lag).
    pub turbo: bool,
    /// Also generate `fuel_map_cold` (friction × 1.6).
    pub cold_map: bool,
}

#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MotorRatingSpec {
    pub peak_power_kw: f64,
    pub peak_torque_nm: f64,
    pub gen_peak_power_kw: f64,
    pub gen_peak_torque_nm: f64,
    /// Continuous torque / peak torque.
    pub cont_share: f64,
    pub peak_efficiency: f64,
}

#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct BatteryRatingSpec {
    /// Cell resistance at 25 °C and SOC ≥ 20 %, discharging.
    pub r_cell_25c_ohm: f64,
}
