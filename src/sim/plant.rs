//! The plant: every component model assembled from a [`VehicleSpec`], with
//! axes converted to SI once (rpm → rad/s, km/h → m/s) so the step loop does
//! no unit conversion.

use crate::physics::battery::{Battery, BatteryThermal, CurrentLimits, OcvParams};
use crate::physics::brakes::{Brakes, WindowBy};
use crate::physics::dcdc::{Converter, Net12V};
use crate::physics::driver::{Driver, DriverParams};
use crate::physics::engine::{Engine, Fuel, Start, StarterKind};
use crate::physics::map::{MapError, Table1, Table2};
use crate::physics::motor::Motor;
use crate::physics::thermal::EngineThermal;
use crate::physics::transmission::{ConverterError, Gearbox, GearboxKind, ShiftRule, TorqueConverter};
use crate::physics::vehicle::{Body, G_MPS2};
use crate::physics::RPM;
use crate::vehicle::spec::*;

/// Which coast-down set (and test mass) to use.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum RoadLoadSet {
    Nedc,
    #[default]
    Wltp,
}

#[derive(Clone, Debug, Default, PartialEq)]
pub struct PlantOptions {
    pub road_load: RoadLoadSet,
    /// Initial displayed SOC (0..1), overriding the vehicle file's `soc_initial`.
    pub soc0: Option<f64>,
    /// Ambient temperature, °C, overriding the vehicle file.
    pub ambient_c: Option<f64>,
}

/// Engine with its thermal model.
#[derive(Clone, Debug)]
pub struct EngineUnit {
    pub engine: Engine,
    pub thermal: EngineThermal,
    pub initial_temp_c: f64,
}

#[derive(Clone, Debug)]
pub struct P0Unit {
    pub motor: Motor,
    pub belt_ratio: f64,
}

/// A machine tied to the wheels through fixed reductions, so it turns with
/// them and is never cut off by a shift: a P4 e-axle (the axle the gearbox
/// does not drive, through its own reduction) or a P3 (the gearbox output,
/// through its own reduction and the final drive).
#[derive(Clone, Debug)]
pub struct GearedMachine {
    pub motor: Motor,
    /// Machine speed / wheel speed, all reductions.
    pub ratio: f64,
    /// Efficiency of the reductions, the same both ways.
    pub gear_eff: f64,
}

impl GearedMachine {
    /// Torque at the wheels of its axle for machine torque `t_nm`: the
    /// reductions lose the same share of power motoring and generating.
    #[inline]
    pub fn wheel_torque_nm(&self, t_nm: f64) -> f64 {
        if t_nm >= 0.0 {
            t_nm * self.ratio * self.gear_eff
        } else {
            t_nm * self.ratio / self.gear_eff
        }
    }

    /// Machine torque and its wheel torque for request `t_req` at the
    /// step's start speed `v_mps`: a request of exactly 0 means no current,
    /// and the machine drags.
    #[inline(always)]
    pub fn torques(&self, t_req: f64, v_mps: f64, wheel_radius_m: f64) -> (f64, f64) {
        let t = if t_req == 0.0 {
            -self.motor.drag_nm(v_mps / wheel_radius_m * self.ratio)
        } else {
            t_req
        };
        (t, self.wheel_torque_nm(t))
    }

    /// Shaft speed, mechanical and electrical power for torque `t` (request
    /// `t_req`; none drawn at zero current) at the step's mean wheel speed `w_w`.
    #[inline(always)]
    pub fn powers(&self, t: f64, t_req: f64, w_w: f64) -> (f64, f64, f64) {
        let w = w_w * self.ratio;
        let p_mech = t * w;
        let p_el = if t_req == 0.0 {
            0.0
        } else {
            self.motor.electrical_power_w(w, t, p_mech)
        };
        (w, p_mech, p_el)
    }
}

/// A power split's planetary gear set: engine on the carrier, MG1 (the `p0`
/// machine) on the sun, the ring on the output shaft (the reduction's input,
/// where the `p2` machine, MG2, sits). Willis: Zs·ω_s + Zr·ω_r = (Zs + Zr)·ω_c.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Planetary {
    pub sun_teeth: f64,
    pub ring_teeth: f64,
}

impl Planetary {
    /// Carrier torque / sun torque, (Zs + Zr)/Zs.
    pub fn carrier_per_sun(&self) -> f64 {
        (self.sun_teeth + self.ring_teeth) / self.sun_teeth
    }

    /// Share of the carrier torque that reaches the ring, Zr/(Zs + Zr).
    pub fn ring_share(&self) -> f64 {
        self.ring_teeth / (self.sun_teeth + self.ring_teeth)
    }

    /// Zr/Zs: how much the ring's speed takes off the sun's.
    pub fn ring_per_sun(&self) -> f64 {
        self.ring_teeth / self.sun_teeth
    }

    /// Sun speed for carrier speed `w_c` and ring speed `w_r` (Willis); the
    /// step loop has the same formula over precomputed ratios (`Prep::p0_speed`).
    pub fn sun_speed(&self, w_c: f64, w_r: f64) -> f64 {
        w_c * self.carrier_per_sun() - w_r * self.ring_per_sun()
    }
}

#[derive(Clone, Debug)]
pub struct Plant {
    pub name: String,
    pub architecture: Architecture,
    pub body: Body,
    pub driver: Driver,
    pub ambient_c: f64,
    pub engine: Option<EngineUnit>,
    pub p0: Option<P0Unit>,
    pub p2: Option<Motor>,
    /// A P3 on the gearbox output (its ratio and efficiency include the final drive).
    pub p3: Option<GearedMachine>,
    pub p4: Option<GearedMachine>,
    /// The engine has a clutch to the wheels (not in a series or power-split
    /// powertrain: their clutch requests are ignored).
    pub has_engine_clutch: bool,
    /// A power split's planetary gear set.
    pub planetary: Option<Planetary>,
    pub gearbox: Gearbox,
    /// Engine speed held while the launch clutch slips, rad/s.
    pub launch_radps: f64,
    pub battery: Option<Battery>,
    /// Initial true SOC.
    pub soc0: f64,
    pub battery_temp0_c: f64,
    pub net12: Net12V,
    pub dcdc: Option<Converter>,
    pub alternator: Option<Converter>,
    pub brakes: Brakes,
    /// Friction brake capacity at the wheels, N·m.
    pub brake_capacity_nm: f64,
    /// Model extensions of the gap tool (neutral unless set by [`Plant::with_effects`]).
    pub effects: super::effects::Effects,
    /// Pedal scale: the powertrain's full-load wheel torque is
    /// min(`pedal_torque_nm`, `pedal_power_w` / wheel speed), i.e. a pedal
    /// map over vehicle speed that does not jump with the engaged gear.
    pub pedal_torque_nm: f64,
    pub pedal_power_w: f64,
}

/// Peak torque and peak power of a torque curve (rpm, N·m).
fn curve_peaks(c: &TorqueCurve) -> (f64, f64) {
    c.speed_rpm
        .iter()
        .zip(&c.torque_nm)
        .fold((0.0f64, 0.0f64), |(t, p), (n, tq)| (t.max(*tq), p.max(tq * n * RPM)))
}

/// Why a plant could not be built from a (validated) spec: the vehicle, the
/// field of its file (a path such as `engine.fuel_map`) and what is wrong.
#[derive(Debug, thiserror::Error, miette::Diagnostic)]
#[error("vehicle `{vehicle}`: `{field}`: {reason}")]
#[diagnostic(code(emsc::vehicle::plant), help("fix `{field}` in the vehicle file"))]
pub struct PlantError {
    pub vehicle: String,
    /// The field's path in the vehicle file (`effects.…` for a gap effect).
    pub field: String,
    pub reason: PlantFault,
}

/// What is wrong with the field.
#[derive(Debug, thiserror::Error)]
pub enum PlantFault {
    #[error(transparent)]
    Map(#[from] MapError),
    #[error(transparent)]
    Converter(#[from] ConverterError),
    #[error("test mass {0} kg is not positive")]
    MassNotPositive(f64),
    #[error("{0} leaves no efficiency")]
    NoEfficiency(f64),
    #[error("a power-limit cut of {0} is not a share in [0, 1)")]
    PowerLimitCut(f64),
}

fn curve(c: &TorqueCurve, field: &str, v: &str) -> Result<Table1, PlantError> {
    let t = Table1::new(c.speed_rpm.iter().map(|n| n * RPM).collect(), c.torque_nm.clone());
    t.map_err(|e| err(v, field, e))
}

fn err(v: &str, field: &str, e: impl Into<PlantFault>) -> PlantError {
    PlantError {
        vehicle: v.to_string(),
        field: field.to_string(),
        reason: e.into(),
    }
}

fn rows(x: Vec<f64>, y: Vec<f64>, z: &[Vec<f64>], field: &str, v: &str) -> Result<Table2, PlantError> {
    Table2::from_rows(x, y, z).map_err(|e: MapError| err(v, field, e))
}

fn motor(m: &MotorSpec, field: &str, v: &str) -> Result<Motor, PlantError> {
    let peak = curve(&m.peak_torque, &format!("{field}.peak_torque"), v)?;
    let cont = curve(&m.cont_torque, &format!("{field}.cont_torque"), v)?;
    let peak_gen = match &m.peak_gen_torque {
        Some(c) => curve(c, &format!("{field}.peak_gen_torque"), v)?,
        None => peak.clone(),
    };
    let cont_gen = match &m.cont_gen_torque {
        Some(c) => curve(c, &format!("{field}.cont_gen_torque"), v)?,
        None => cont.clone(),
    };
    let e = &m.efficiency;
    Ok(Motor {
        max_speed_radps: m.max_speed_rpm * RPM,
        peak_motoring: peak,
        cont_motoring: cont,
        peak_generating: peak_gen,
        cont_generating: cont_gen,
        efficiency: rows(
            e.speed_rpm.iter().map(|n| n * RPM).collect(),
            e.torque_nm.clone(),
            &e.efficiency,
            &format!("{field}.efficiency"),
            v,
        )?,
        inverter_eff: m.inverter_efficiency,
        peak_time_s: m.peak_time_s,
        recovery_time_s: m.recovery_time_s,
        drag: curve(&m.drag_torque, &format!("{field}.drag_torque"), v)?,
    })
}

impl Plant {
    /// Assemble the plant, one component at a time. `spec` should have
    /// passed [`crate::vehicle::validate`]; whatever still cannot be built is
    /// reported, never a panic.
    pub fn from_spec(spec: &VehicleSpec, opts: &PlantOptions) -> Result<Plant, PlantError> {
        let v = spec.name.as_str();
        let (body, driver) = body_and_driver(spec, opts.road_load);
        let ambient_c = opts.ambient_c.unwrap_or(spec.ambient_temp_c);
        let engine = match &spec.engine {
            None => None,
            Some(e) => Some(engine_unit(e, ambient_c, v)?),
        };
        let p0 = match &spec.p0 {
            Some(p) => Some(P0Unit {
                motor: motor(&p.machine, "p0.machine", v)?,
                belt_ratio: p.belt_ratio,
            }),
            None => None,
        };
        let p2 = match &spec.p2 {
            Some(m) => Some(motor(m, "p2", v)?),
            None => None,
        };
        let p4 = match &spec.p4 {
            Some(p) => Some(GearedMachine {
                motor: motor(&p.machine, "p4.machine", v)?,
                ratio: p.ratio,
                gear_eff: p.gear_efficiency,
            }),
            None => None,
        };
        let gearbox = gearbox(spec, engine.as_ref(), p2.as_ref(), v)?;
        // The P3's torque goes on through the final drive of the gearbox's axle.
        let p3 = match &spec.p3 {
            Some(p) => Some(GearedMachine {
                motor: motor(&p.machine, "p3.machine", v)?,
                ratio: p.ratio * gearbox.final_ratio,
                gear_eff: p.gear_efficiency * gearbox.final_eff,
            }),
            None => None,
        };
        let launch_radps = spec
            .transmission
            .launch_speed_rpm
            .map(|n| n * RPM)
            .or(engine.as_ref().map(|e| e.engine.idle_radps))
            .unwrap_or(0.0);
        let (battery, soc0, battery_temp0_c) = match &spec.battery {
            None => (None, 0.0, ambient_c),
            Some(bs) => {
                let (bat, soc) = battery(bs, opts, v)?;
                (Some(bat), soc, bs.initial_temp_c.unwrap_or(ambient_c))
            }
        };
        let e = &spec.electrical;
        let conv = |c: &Option<ConverterSpec>| {
            c.as_ref().map(|c| Converter {
                efficiency: c.efficiency,
                max_power_w: c.max_power_w,
            })
        };
        let brakes = brakes(&spec.brakes, v)?;
        let br = &spec.brakes;
        let brake_capacity_nm = body.mass_kg * br.max_decel_mps2.min(body.mu * G_MPS2 * 1.2) * body.wheel_radius_m;
        let (pedal_torque_nm, pedal_power_w) = pedal_map(spec, &gearbox);
        Ok(Plant {
            name: spec.name.clone(),
            architecture: spec.architecture(),
            body,
            driver,
            ambient_c,
            engine,
            p0,
            p2,
            p3,
            p4,
            has_engine_clutch: spec.topology().engine_clutch(),
            planetary: spec.planetary.as_ref().map(|g| Planetary {
                sun_teeth: g.sun_teeth,
                ring_teeth: g.ring_teeth,
            }),
            gearbox,
            launch_radps,
            battery,
            soc0,
            battery_temp0_c,
            net12: Net12V {
                aux_load_w: e.aux_load_w,
                recharge_w: e.recharge_power_w,
            },
            dcdc: conv(&e.dcdc),
            alternator: conv(&e.alternator),
            brakes,
            brake_capacity_nm,
            pedal_torque_nm,
            pedal_power_w,
            effects: super::effects::Effects::default(),
        })
    }

    /// The machine columns its trace shows.
    pub fn trace_columns(&self) -> crate::sim::trace::MachineColumns {
        use crate::sim::trace::{MachineColumns, MachinePair};
        let pair = if self.p0.is_some() && self.p2.is_some() {
            MachinePair::Both
        } else {
            MachinePair::Single { p2: self.p0.is_none() }
        };
        MachineColumns {
            pair,
            p3: self.p3.is_some(),
            p4: self.p4.is_some(),
        }
    }

    /// A machine past the gearbox (P3, P4): it can recuperate in neutral.
    pub fn past_gearbox(&self) -> bool {
        self.p3.is_some() || self.p4.is_some()
    }

    /// The machine speed a regeneration window by motor speed reads, from
    /// the speeds of the P2, P3 and P0 shafts: the first machine present.
    #[inline(always)]
    pub fn regen_window_speed(&self, w_p2: f64, w_p3: f64, w_p0: f64) -> f64 {
        if self.p2.is_some() {
            w_p2
        } else if self.p3.is_some() {
            w_p3
        } else {
            w_p0
        }
    }

    /// The brakes' regenerative share of a braking request `req_nm` (wheel
    /// torque, < 0) at `v_mps`, the window read at machine speed `w_m`
    /// (`regen_window_speed`): the closed loop's blending and the
    /// identification's replay and request share it.
    #[inline(always)]
    pub fn regen_share(&self, req_nm: f64, v_mps: f64, w_m: f64) -> f64 {
        let decel = -req_nm / (self.body.wheel_radius_m * self.body.m_eq_kg);
        self.brakes.regen_fraction(decel, v_mps, w_m)
    }

    /// Number of electric machines.
    pub fn n_machines(&self) -> usize {
        [
            self.p0.is_some(),
            self.p2.is_some(),
            self.p3.is_some(),
            self.p4.is_some(),
        ]
        .into_iter()
        .filter(|b| *b)
        .count()
    }

    /// Fuel of the engine, if any.
    pub fn fuel(&self) -> Option<Fuel> {
        self.engine.as_ref().map(|e| e.engine.fuel)
    }
}

/// The body from the road-load set's coast-down, and the driver model.
fn body_and_driver(spec: &VehicleSpec, road_load: RoadLoadSet) -> (Body, Driver) {
    let rl = match road_load {
        RoadLoadSet::Nedc => &spec.road_load.nedc,
        RoadLoadSet::Wltp => &spec.road_load.wltp,
    };
    let b = &spec.body;
    let body = Body::from_coastdown(
        rl.test_mass_kg,
        b.rotating_mass_factor,
        b.wheel_radius_m,
        rl.f0_n,
        rl.f1_n_per_kmh,
        rl.f2_n_per_kmh2,
        b.driven_axle_load_share,
        b.tyre_road_friction,
    );
    let d = &spec.driver;
    let driver = Driver {
        p: DriverParams {
            tau_s: d.tau_s,
            ti_s: d.ti_s,
            brake_tau_s: d.brake_tau_s,
            brake_ti_s: d.brake_ti_s,
            reset_speed_mps: d.reset_speed_kmh / 3.6,
            kickdown_pedal: d.kickdown_pedal,
            integral_limit_n: d.integral_limit_n,
        },
        m_eq_kg: body.m_eq_kg,
        wheel_radius_m: body.wheel_radius_m,
    };
    (body, driver)
}

/// The engine, its start system and its thermal model.
fn engine_unit(e: &EngineSpec, ambient_c: f64, v: &str) -> Result<EngineUnit, PlantError> {
    let fm = |m: &FuelMap, f: &str| {
        rows(
            m.speed_rpm.iter().map(|n| n * RPM).collect(),
            m.torque_nm.clone(),
            &m.fuel_gps,
            f,
            v,
        )
    };
    let t = &e.thermal;
    Ok(EngineUnit {
        engine: Engine {
            fuel: match e.fuel {
                FuelKind::Diesel => Fuel::Diesel,
                FuelKind::Gasoline => Fuel::Gasoline,
            },
            idle_radps: e.idle_speed_rpm * RPM,
            max_radps: e.max_speed_rpm * RPM,
            full_load: curve(&e.full_load, "engine.full_load", v)?,
            drag: curve(&e.drag, "engine.drag", v)?,
            fuel_hot: fm(&e.fuel_map_hot, "engine.fuel_map_hot")?,
            fuel_cold: match &e.fuel_map_cold {
                Some(m) => Some(fm(m, "engine.fuel_map_cold")?),
                None => None,
            },
            cold_temp_c: e.cold_map_temp_c,
            hot_temp_c: e.hot_map_temp_c,
            start: Start {
                starter: match e.start.starter {
                    StarterSpec::Starter12v => StarterKind::Starter12V,
                    StarterSpec::P0 => StarterKind::P0,
                    StarterSpec::P2 => StarterKind::P2,
                },
                crank_time_s: e.start.crank_time_s,
                crank_torque_nm: e.start.crank_torque_nm,
                crank_speed_radps: e.start.crank_speed_rpm * RPM,
                starter_eff: e.start.starter_efficiency,
            },
            free_speed_rate_radps2: e.free_speed_rate_rpm_per_s * RPM,
        },
        thermal: EngineThermal {
            c_block_j_per_k: t.block_heat_capacity_j_per_k,
            c_coolant_j_per_k: t.coolant_heat_capacity_j_per_k,
            c_oil_j_per_k: t.oil_heat_capacity_j_per_k,
            h_block_coolant_w_per_k: t.block_coolant_w_per_k,
            h_block_coolant_off_w_per_k: t.block_coolant_pump_off_w_per_k,
            h_block_oil_w_per_k: t.block_oil_w_per_k,
            h_block_ambient_w_per_k: t.block_ambient_w_per_k,
            h_oil_ambient_w_per_k: t.oil_ambient_w_per_k,
            h_coolant_ambient_w_per_k: t.coolant_ambient_w_per_k,
            h_radiator_w_per_k: t.radiator_w_per_k,
            thermostat_open_c: t.thermostat_open_c,
            thermostat_full_c: t.thermostat_full_c,
            pump_on_block_c: t.pump_on_block_c,
            wall_heat_fraction: t.wall_heat_fraction,
        },
        initial_temp_c: e.initial_temp_c.unwrap_or(ambient_c),
    })
}

/// Gearbox, shift rule and torque converter.
fn gearbox(
    spec: &VehicleSpec,
    engine: Option<&EngineUnit>,
    p2: Option<&Motor>,
    v: &str,
) -> Result<Gearbox, PlantError> {
    let t = &spec.transmission;
    let rule = match &t.shift_rule {
        Some(r) => Some(ShiftRule {
            up: Table1::new(r.pedal.clone(), r.upshift_rpm.iter().map(|n| n * RPM).collect())
                .map_err(|e| err(v, "transmission.shift_rule.upshift_rpm", e))?,
            down: Table1::new(r.pedal.clone(), r.downshift_rpm.iter().map(|n| n * RPM).collect())
                .map_err(|e| err(v, "transmission.shift_rule.downshift_rpm", e))?,
            min_time_in_gear_s: r.min_time_in_gear_s,
        }),
        None => None,
    };
    let tc = match &t.torque_converter {
        Some(c) => {
            let k = Table1::new(
                c.speed_ratio.clone(),
                c.capacity_rpm_per_sqrt_nm.iter().map(|k| k * RPM).collect(),
            )
            .map_err(|e| err(v, "transmission.torque_converter.capacity_rpm_per_sqrt_nm", e))?;
            let tr = Table1::new(c.speed_ratio.clone(), c.torque_ratio.clone())
                .map_err(|e| err(v, "transmission.torque_converter.torque_ratio", e))?;
            Some(
                TorqueConverter::new(k, tr, c.lockup_min_gear, c.lockup_speed_rpm * RPM)
                    .map_err(|e| err(v, "transmission.torque_converter", e))?,
            )
        }
        None => None,
    };
    // The box lets its input reach the lowest of the engine and P2 speed limits.
    let mut max_in = f64::INFINITY;
    if let Some(e) = engine {
        max_in = max_in.min(e.engine.max_radps * 0.97);
    }
    if let Some(m) = p2 {
        max_in = max_in.min(m.max_speed_radps * 0.97);
    }
    Ok(Gearbox {
        kind: match t.kind {
            GearboxKindSpec::Manual => GearboxKind::Manual,
            GearboxKindSpec::Dct => GearboxKind::Dct,
            GearboxKindSpec::Automatic => GearboxKind::Automatic,
            GearboxKindSpec::SingleSpeed => GearboxKind::SingleSpeed,
        },
        ratios: t.gear_ratios.clone(),
        efficiency: t.gear_efficiency.clone(),
        spin: t.spin_loss.as_ref().map(|l| crate::physics::transmission::SpinLoss {
            torque_nm: l.torque_nm,
            nm_per_radps: l.per_1000rpm_nm / (1000.0 * std::f64::consts::PI / 30.0),
        }),
        final_ratio: t.final_drive_ratio,
        final_eff: t.final_drive_efficiency,
        shift_time_s: t.shift_time_s,
        shift_torque_factor: t.shift_torque_factor,
        use_cycle_gears: t.use_cycle_gears,
        rule,
        tc,
        max_input_radps: max_in,
        shaft_torque_max_nm: {
            let te = spec.engine.as_ref().map(|e| curve_peaks(&e.full_load).0).unwrap_or(0.0);
            let t0 = spec
                .p0
                .as_ref()
                .map(|p| curve_peaks(&p.machine.peak_torque).0 * p.belt_ratio)
                .unwrap_or(0.0);
            let t2 = spec.p2.as_ref().map(|m| curve_peaks(&m.peak_torque).0).unwrap_or(0.0);
            te + t0 + t2
        },
    })
}

/// The HV battery and the initial true SOC (`opts.soc0` is the displayed one).
fn battery(bs: &BatterySpec, opts: &PlantOptions, v: &str) -> Result<(Battery, f64), PlantError> {
    let rmap = |m: &ResistanceMap, f: &str| rows(m.soc.clone(), m.temp_c.clone(), &m.r_cell_ohm, f, v);
    let disp = bs.soc_display.as_ref().map(|d| (d.min, d.max)).unwrap_or((0.0, 1.0));
    let l = &bs.current_limits;
    let o = &bs.ocv;
    let mut bat = Battery::new(
        bs.cells_series as f64,
        bs.cells_parallel as f64,
        bs.cell_capacity_ah,
        OcvParams {
            a: o.a,
            b: o.b,
            c: o.c,
            d: o.d,
            m: o.m,
            n: o.n,
        },
        rmap(&bs.r_discharge, "battery.r_discharge")?,
        rmap(&bs.r_charge, "battery.r_charge")?,
        bs.coulombic_efficiency,
        CurrentLimits {
            discharge_peak_a: l.discharge_peak_a,
            discharge_cont_a: l.discharge_cont_a,
            charge_peak_a: l.charge_peak_a,
            charge_cont_a: l.charge_cont_a,
            peak_time_s: l.peak_time_s,
            recovery_time_s: l.recovery_time_s,
        },
        bs.cell_voltage_min_v,
        bs.cell_voltage_max_v,
        (bs.soc_window.min, bs.soc_window.max),
        disp,
        BatteryThermal {
            heat_capacity_j_per_k: bs.thermal.heat_capacity_j_per_k,
            h_w_per_k: bs.thermal.h_w_per_k,
            coolant_temp_c: bs.thermal.coolant_temp_c,
        },
    );
    if let Some(p) = bs.max_discharge_power_w {
        bat.p_dis_cap_w = p;
    }
    if let Some(p) = bs.max_charge_power_w {
        bat.p_chg_cap_w = p;
    }
    let soc = match opts.soc0 {
        Some(d) if d.is_finite() => bat.true_soc_from_displayed(d.clamp(0.0, 1.0)),
        _ => bs.soc_initial,
    }
    .clamp(bat.soc_min, bat.soc_max);
    Ok((bat, soc))
}

/// Friction brakes and the regeneration share and window.
fn brakes(br: &BrakesSpec, v: &str) -> Result<Brakes, PlantError> {
    let (window_by, window) = match &br.regen_window {
        RegenWindowSpec::VehicleSpeed(w) => (
            WindowBy::VehicleSpeed,
            Table1::new(w.speed_kmh.iter().map(|x| x / 3.6).collect(), w.factor.clone())
                .map_err(|e| err(v, "brakes.regen_window", e))?,
        ),
        RegenWindowSpec::MotorSpeed(w) => (
            WindowBy::MotorSpeed,
            Table1::new(w.speed_rpm.iter().map(|x| x * RPM).collect(), w.factor.clone())
                .map_err(|e| err(v, "brakes.regen_window", e))?,
        ),
    };
    Ok(Brakes {
        regen_share: rows(
            br.regen_share.decel_mps2.clone(),
            br.regen_share.speed_kmh.iter().map(|x| x / 3.6).collect(),
            &br.regen_share.share,
            "brakes.regen_share",
            v,
        )?,
        window_by,
        window,
        max_decel_mps2: br.max_decel_mps2,
    })
}

/// Pedal map: full-load wheel torque in first gear at low speed, the rated
/// powertrain power above (engine + machines at their peaks).
fn pedal_map(spec: &VehicleSpec, gearbox: &Gearbox) -> (f64, f64) {
    let (te, pe) = spec
        .engine
        .as_ref()
        .map(|e| curve_peaks(&e.full_load))
        .unwrap_or_default();
    let (t0, p0w) = spec
        .p0
        .as_ref()
        .map(|p| {
            let (t, w) = curve_peaks(&p.machine.peak_torque);
            (t * p.belt_ratio, w)
        })
        .unwrap_or_default();
    let (t2, p2w) = spec
        .p2
        .as_ref()
        .map(|m| curve_peaks(&m.peak_torque))
        .unwrap_or_default();
    let eta1 = gearbox.eff_total(1);
    let mut pedal_torque_nm = (te + t0 + t2) * gearbox.ratio_total(1) * eta1;
    let mut pedal_power_w = (pe + p0w + p2w) * eta1;
    if let Some(p) = &spec.p4 {
        // The e-axle adds at the wheels, past the gearbox.
        let (t4, p4w) = curve_peaks(&p.machine.peak_torque);
        pedal_torque_nm += t4 * p.ratio * p.gear_efficiency;
        pedal_power_w += p4w * p.gear_efficiency;
    }
    if let Some(p) = &spec.p3 {
        // The P3 adds past the gearbox, through the final drive.
        let (t3, p3w) = curve_peaks(&p.machine.peak_torque);
        let eff = p.gear_efficiency * gearbox.final_eff;
        pedal_torque_nm += t3 * p.ratio * gearbox.final_ratio * eff;
        pedal_power_w += p3w * eff;
    }
    (pedal_torque_nm.max(1.0), pedal_power_w.max(1.0))
}
