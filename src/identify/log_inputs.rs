//! A measured run turned into what the strategy would have read, step by
//! step (open loop): speed and acceleration from the log, the driver's wheel
//! request rebuilt from the road load, mass, measured acceleration and the
//! driveline efficiency, the
//! gear from engine speed over wheel speed (the vehicle's shift schedule
//! where the engine is off), SOC, battery energy and temperatures from the
//! log, component limits from the vehicle's maps. Also what the log says
//! the car decided: engine on from engine speed, the machines' electrical
//! power from the battery power.

use super::error::IdentifyError;
use crate::hcu::{HcuInputs, INPUTS};
use crate::measured::columns::Channel;
use crate::measured::import::Run;
use crate::physics::battery::BatteryState;
use crate::physics::transmission::GearboxState;
use crate::sim::Plant;

/// Engine counts as running above this share of its idle speed.
pub const RUNNING_SHARE_OF_IDLE: f64 = 0.5;
/// Half-width of the centred difference that gives the acceleration, s.
const ACCEL_HALF_WINDOW_S: f64 = 1.0;
/// A logged accelerator pedal above this (fraction) counts as pressed.
const PEDAL_PRESSED: f64 = 0.005;

/// One run ready for open-loop replay.
#[derive(Clone, Debug)]
pub struct LogRun {
    pub name: String,
    pub dt_s: f64,
    /// What the strategy reads at each step (the engine-running flag is
    /// filled in by the replay from the replica's own engine request).
    pub inputs: Vec<HcuInputs>,
    /// Engine running according to the log.
    pub engine_on: Vec<bool>,
    /// Electrical power of the machines according to the log (battery power
    /// minus the standstill baseline), W; `None` without a battery power channel.
    pub machine_power_w: Option<Vec<f64>>,
    /// The standstill baseline taken off the battery power, W.
    pub baseline_w: f64,
    /// Engine torque according to the log, N·m: the fuel map inverted at the
    /// logged engine speed and fuel rate (NaN where the engine is off or the
    /// rate is outside the map); `None` without a per-step fuel or CO2 rate.
    pub engine_torque_nm: Option<Vec<f64>>,
    /// Assumptions made for inputs the log does not hold.
    pub assumed: Vec<String>,
}

impl LogRun {
    pub fn n(&self) -> usize {
        self.inputs.len()
    }
}

fn need<'a>(run: &'a Run, c: Channel, purpose: &str) -> Result<&'a [f64], IdentifyError> {
    run.get(c).ok_or_else(|| IdentifyError::MissingChannel {
        run: run.name.clone(),
        channel: c.name(),
        purpose: purpose.to_string(),
    })
}

/// Centred difference over ±1 s (noise of a 1 Hz speed trace would swamp a
/// one-step difference).
fn acceleration(v: &[f64], dt: f64) -> Vec<f64> {
    let h = ((ACCEL_HALF_WINDOW_S / dt).round() as usize).max(1);
    let n = v.len();
    (0..n)
        .map(|k| {
            let (a, b) = (k.saturating_sub(h), (k + h).min(n - 1));
            if b > a {
                (v[b] - v[a]) / ((b - a) as f64 * dt)
            } else {
                0.0
            }
        })
        .collect()
}

/// Grade (rad) from a grade or elevation channel; flat without either.
fn grades(run: &Run, v: &[f64], assumed: &mut Vec<String>) -> Vec<f64> {
    if let Some(g) = run.get(Channel::Grade) {
        return g.to_vec();
    }
    if let Some(z) = run.get(Channel::Elevation) {
        let n = z.len();
        let dt = run.dt_s;
        let h = ((5.0 / dt).round() as usize).max(1);
        return (0..n)
            .map(|k| {
                let (a, b) = (k.saturating_sub(h), (k + h).min(n - 1));
                let s: f64 = v[a..b].iter().sum::<f64>() * dt;
                if s > 5.0 {
                    ((z[b] - z[a]) / s).atan()
                } else {
                    0.0
                }
            })
            .collect();
    }
    assumed.push("grade: no grade or elevation channel, flat road".into());
    vec![0.0; v.len()]
}

/// SOC by counting the logged battery current from the vehicle's initial
/// SOC, when the log has current but no SOC (`None` when it has SOC, or
/// neither).
fn derive_soc(run: &Run, plant: &Plant, assumed: &mut Vec<String>) -> Option<Vec<f64>> {
    if run.has(Channel::Soc) {
        return None;
    }
    let (i, b) = (run.get(Channel::BatteryCurrent)?, plant.battery.as_ref()?);
    assumed.push(format!(
        "soc: not logged, counted from the battery current starting at the vehicle's initial {:.1} %",
        100.0 * b.displayed_soc(plant.soc0)
    ));
    let mut soc = plant.soc0;
    Some(
        i.iter()
            .map(|&a| {
                let shown = b.displayed_soc(soc);
                soc -= a * run.dt_s / b.capacity_as;
                shown
            })
            .collect(),
    )
}

/// Whether the strategy reads the plant signal called `name`.
fn reads(read: &[usize], name: &str) -> bool {
    read.iter().any(|&i| INPUTS[i].name == name)
}

/// Build the open-loop inputs of `run` for a strategy reading the plant
/// signals `read` (indices into `hcu::INPUTS`).
pub fn prepare(run: &Run, plant: &Plant, read: &[usize]) -> Result<LogRun, IdentifyError> {
    let n = run.n;
    if (n as f64) * run.dt_s < 10.0 {
        return Err(IdentifyError::ShortRun {
            run: run.name.clone(),
            n,
        });
    }
    let dt = run.dt_s;
    let mut assumed = Vec::new();
    let v = need(run, Channel::Speed, "as the vehicle speed everything is rebuilt from")?;
    let n_eng = need(
        run,
        Channel::EngineSpeed,
        "to tell when the engine runs (the decisions the strategy is compared with) and which gear is engaged",
    )?;
    let a = acceleration(v, dt);
    let grade = grades(run, v, &mut assumed);
    let derived_soc = derive_soc(run, plant, &mut assumed);
    let soc =
        if reads(read, "soc") || reads(read, "u_ocv") || reads(read, "p_batt_dis_max") || reads(read, "p_batt_chg_max")
        {
            match &derived_soc {
                Some(s) => Some(s.as_slice()),
                None => Some(need(
                    run,
                    Channel::Soc,
                    "as the state of charge the strategy reads (or `battery_current` to integrate it)",
                )?),
            }
        } else {
            run.get(Channel::Soc).or(derived_soc.as_deref())
        };
    let p_batt = if reads(read, "e_batt_used") {
        Some(need(
            run,
            Channel::BatteryPower,
            "to integrate the battery energy used (`e_batt_used`)",
        )?)
    } else {
        run.get(Channel::BatteryPower)
    };
    let coolant = if reads(read, "t_cool") {
        Some(need(
            run,
            Channel::CoolantTemp,
            "as the coolant temperature the strategy reads (`t_cool`)",
        )?)
    } else {
        run.get(Channel::CoolantTemp)
    };
    let t_batt = run.get(Channel::BatteryTemp);
    if t_batt.is_none() && reads(read, "t_batt") {
        need(
            run,
            Channel::BatteryTemp,
            "as the battery temperature the strategy reads (`t_batt`)",
        )?;
    }
    let t_amb = run.get(Channel::AmbientTemp);
    let logged_gear = run.get(Channel::Gear);
    let logged_pedal = run.get(Channel::AccelPedal);
    if logged_pedal.is_some() {
        assumed.push(
            "driver's request: from the logged accelerator pedal over the vehicle's pedal map while it is pressed, from the road load and the acceleration while it is released"
                .into(),
        );
    }
    if reads(read, "user_mode") {
        assumed.push("user_mode: not logged, Hybrid (0) throughout".into());
    }
    if t_batt.is_none() && (reads(read, "p_batt_dis_max") || reads(read, "p_batt_chg_max")) {
        assumed.push(format!(
            "battery temperature for the power limits: not logged, {:.0} °C",
            plant.battery_temp0_c
        ));
    }

    let idle = plant
        .engine
        .as_ref()
        .map(|e| e.engine.idle_radps)
        .unwrap_or(f64::INFINITY);
    let engine_on: Vec<bool> = n_eng.iter().map(|&w| w > RUNNING_SHARE_OF_IDLE * idle).collect();

    let body = &plant.body;
    let r = body.wheel_radius_m;
    let gb = &plant.gearbox;
    let mut gst = GearboxState::default();
    let mut e_used = 0.0;
    let mut inputs = Vec::with_capacity(n);
    for k in 0..n {
        let vk = v[k].max(0.0);
        let road = body.road_forces(vk, grade[k]).total();
        let rebuilt = (body.m_eq_kg * a[k] + if vk > 0.05 || a[k] > 0.0 { road } else { 0.0 }) * r;
        let w_wheel = vk.max(1.0) / r;
        let full_load = plant.pedal_torque_nm.min(plant.pedal_power_w / w_wheel).max(1.0);
        // A logged pedal gives the driver's traction request as the plant's
        // driver makes it (full load × pedal², the losses included); released,
        // the request is the braking or coasting the road load implies.
        let pressed = logged_pedal.map(|p| p[k]).filter(|&p| p > PEDAL_PRESSED);
        // The plant driver's pedal map inverted: pedal² × full load.
        let pedal_for = |t: f64| (t / full_load).min(1.0).sqrt();
        let trq_req = match (logged_pedal, pressed) {
            (Some(_), Some(p)) => full_load * p.min(1.0) * p.min(1.0),
            (Some(_), None) => rebuilt.min(0.0),
            (None, _) => rebuilt,
        };
        let pedal = match pressed {
            Some(p) => p.min(1.0),
            None if logged_pedal.is_none() && trq_req > 0.0 => pedal_for(trq_req),
            None => 0.0,
        };
        let brake_pedal = if trq_req < 0.0 && plant.brake_capacity_nm > 0.0 {
            (-trq_req / plant.brake_capacity_nm).min(1.0)
        } else {
            0.0
        };
        let kickdown = trq_req > 0.0 && pedal >= plant.driver.p.kickdown_pedal;
        // Gear: logged; else the one whose ratio matches engine over wheel
        // speed while the engine turns; else the vehicle's shift schedule.
        let w_w = vk / r;
        let gear = if let Some(g) = logged_gear {
            g[k].round().clamp(0.0, gb.n_gears() as f64) as u8
        } else {
            gb.select(&mut gst, w_w, vk, pedal, trq_req, kickdown, 0, dt);
            // The plant counts the shift timer down each step; without it
            // a shift in progress never ends and no new one is made.
            gb.take_shift_factor(&mut gst, dt);
            if engine_on[k] && vk > 2.0 {
                let matched = (1..=gb.n_gears())
                    .map(|g| (g, (gb.ratio_total(g) * w_w / n_eng[k] - 1.0).abs()))
                    .min_by(|x, y| x.1.total_cmp(&y.1));
                if let Some((g, err)) = matched {
                    if err < 0.15 {
                        gst.gear = g;
                    }
                }
            }
            gst.gear
        };
        let ratio = gb.ratio_total(gear);
        let w_in = w_w * ratio;
        // The driver's request is what the powertrain must give at the
        // gearbox input: the wheels' need over the driveline efficiency in
        // traction, under it in braking (as the plant's driver ends up
        // asking in closed loop, compensating the losses).
        let eta = gb.eff_total(gear).clamp(0.5, 1.0);
        // A box with a spin loss asks its drag on top in traction. Braking,
        // the machines take at most the brakes' regenerative share and the
        // friction brakes make up the rest of the request, so the drag is
        // asked back only where the powertrain alone brakes (mild braking,
        // coasting), where the driver answers it, up to a touch of pedal.
        let spin = gb.spin_torque_nm(gear, w_in) * ratio;
        let uncompensated = trq_req;
        let trq_req = if pressed.is_some() {
            trq_req
        } else if trq_req > 0.0 {
            trq_req / eta + spin
        } else if spin > 0.0 {
            // Braking `need` with the machines at `share` of the request:
            // the powertrain gives (share·req − drag)/η at the wheels, and
            // where that falls short the friction brakes fill up to the
            // request itself.
            let need = trq_req;
            let share = plant.regen_share(need, vk, plant.regen_window_speed(w_in, w_in, w_in));
            let x = need * eta + spin;
            let asked = if x >= 0.0 {
                x // the drag alone brakes enough: a touch of pedal
            } else if share > 0.0 && x / share > need {
                x / share // the machines alone brake, with less asked
            } else {
                need // the friction brakes make up the rest
            };
            // A logged pedal that is released asks no traction.
            if logged_pedal.is_some() {
                asked.min(0.0)
            } else {
                asked
            }
        } else {
            trq_req * eta
        };
        // Where the drag turned a coast into a touch of traction, the driver's
        // pedal says so (as the plant's driver: pedal² × full load).
        let (pedal, brake_pedal) = if uncompensated <= 0.0 && trq_req > 0.0 {
            (pedal_for(trq_req), 0.0)
        } else {
            (pedal, brake_pedal)
        };
        let eng = plant.engine.as_ref();
        let w_e = if engine_on[k] { n_eng[k] } else { w_in.max(idle) };
        // Without any SOC (not read by the strategy, nor loggable) the
        // limits are taken at the vehicle's initial SOC.
        let soc_k = soc.map(|s| s[k]).unwrap_or_else(|| {
            plant
                .battery
                .as_ref()
                .map(|b| b.displayed_soc(plant.soc0))
                .unwrap_or(0.0)
        });
        let tb = t_batt
            .map(|t| t[k])
            .or_else(|| t_amb.map(|t| t[k]))
            .unwrap_or(plant.battery_temp0_c);
        let (ocv, lim) = match &plant.battery {
            Some(b) => {
                let st = BatteryState {
                    soc: b.true_soc_from_displayed(soc_k),
                    temp_c: tb,
                    peak_budget_s: 1.0,
                };
                (b.ocv_v(st.soc), Some(b.power_limits(&st, dt)))
            }
            None => (0.0, None),
        };
        let p2 = plant
            .p2
            .as_ref()
            .map(|m| m.limits(&crate::physics::motor::MotorState { peak_budget_s: 1.0 }, w_in));
        let (w_p0, p0) = match &plant.p0 {
            Some(u) => {
                // A power split's MG1 turns with the sun (Willis' equation).
                let w = match &plant.planetary {
                    Some(g) => g.sun_speed(n_eng[k], w_in),
                    None => n_eng[k] * u.belt_ratio,
                };
                (
                    w,
                    Some(
                        u.motor
                            .limits(&crate::physics::motor::MotorState { peak_budget_s: 1.0 }, w),
                    ),
                )
            }
            None => (0.0, None),
        };
        // The machines tied to the wheels (P3, P4) turn with them.
        let geared = |m: &Option<crate::sim::plant::GearedMachine>| match m {
            Some(u) => {
                let w = w_w * u.ratio;
                (
                    w,
                    Some(
                        u.motor
                            .limits(&crate::physics::motor::MotorState { peak_budget_s: 1.0 }, w),
                    ),
                )
            }
            None => (0.0, None),
        };
        let (w_p3, p3) = geared(&plant.p3);
        let (w_p4, p4) = geared(&plant.p4);
        let key_on = !run.key_off.iter().any(|&(x, y)| (x..y).contains(&(k as f64 * dt)));
        inputs.push(HcuInputs {
            time_s: k as f64 * dt,
            v_mps: vk,
            a_mps2: a[k],
            v_target_mps: vk,
            a_target_mps2: a[k],
            wheel_torque_req_nm: trq_req,
            wheel_power_req_w: trq_req * w_wheel,
            pedal,
            brake_pedal,
            kickdown,
            grade_rad: grade[k],
            soc: soc_k,
            battery_energy_used_j: e_used,
            battery_temp_c: tb,
            battery_ocv_v: ocv,
            battery_power_dis_max_w: lim.map(|l| l.discharge_w).unwrap_or(0.0),
            battery_power_chg_max_w: lim.map(|l| l.charge_w).unwrap_or(0.0),
            gear: gear as f64,
            ratio_total: ratio,
            engine_on: false,
            engine_speed_radps: n_eng[k],
            engine_torque_max_nm: eng.map(|e| e.engine.torque_max_nm(w_e)).unwrap_or(0.0),
            coolant_temp_c: coolant.map(|c| c[k]).unwrap_or(0.0),
            input_shaft_speed_radps: w_in,
            p0_speed_radps: w_p0,
            p0_torque_max_nm: p0.map(|l| l.max_nm).unwrap_or(0.0),
            p0_torque_min_nm: p0.map(|l| l.min_nm).unwrap_or(0.0),
            p2_speed_radps: w_in,
            p2_torque_max_nm: p2.map(|l| l.max_nm).unwrap_or(0.0),
            p2_torque_min_nm: p2.map(|l| l.min_nm).unwrap_or(0.0),
            p4_speed_radps: w_p4,
            p4_torque_max_nm: p4.map(|l| l.max_nm).unwrap_or(0.0),
            p4_torque_min_nm: p4.map(|l| l.min_nm).unwrap_or(0.0),
            p3_speed_radps: w_p3,
            p3_torque_max_nm: p3.map(|l| l.max_nm).unwrap_or(0.0),
            p3_torque_min_nm: p3.map(|l| l.min_nm).unwrap_or(0.0),
            user_mode: 0.0,
            key_on,
        });
        if let Some(p) = p_batt {
            e_used += p[k] * dt;
        }
    }
    // The machines' power: battery power less what it carries at standstill
    // with the engine off (auxiliaries, DC/DC), the median of those steps.
    let mut baseline_w = 0.0;
    let machine_power_w = p_batt.map(|p| {
        let mut still: Vec<f64> = (0..n).filter(|&k| v[k] < 0.1 && !engine_on[k]).map(|k| p[k]).collect();
        if still.is_empty() {
            // A car whose engine never stops: at its stops the machine may
            // charge, so the baseline is the model's own DC/DC draw.
            baseline_w = plant
                .dcdc
                .map(|c| plant.net12.aux_load_w / c.efficiency.max(0.1))
                .unwrap_or(0.0);
            assumed.push(format!(
                "no standstill with the engine off: the battery's baseline taken as the model's DC/DC draw ({baseline_w:.0} W)"
            ));
        } else {
            still.sort_by(f64::total_cmp);
            baseline_w = still[still.len() / 2];
        }
        p.iter().map(|x| x - baseline_w).collect()
    });
    let engine_torque_nm = engine_torque(run, plant, n_eng, &engine_on, coolant);
    Ok(LogRun {
        name: run.name.clone(),
        dt_s: dt,
        inputs,
        engine_on,
        machine_power_w,
        baseline_w,
        engine_torque_nm,
        assumed,
    })
}

/// The engine torque a logged fuel (or CO2) rate implies at the logged
/// engine speed: the torque at which the vehicle's fuel map gives that rate
/// (bisection; the map rises with torque). A rate known only per phase
/// (spread over it) says nothing per step and is not used.
fn engine_torque(run: &Run, plant: &Plant, n_eng: &[f64], on: &[bool], coolant: Option<&[f64]>) -> Option<Vec<f64>> {
    let unit = plant.engine.as_ref()?;
    let e = &unit.engine;
    let (rate, per_g) = [
        (Channel::FuelRate, 1.0),
        (Channel::Co2Rate, 1.0 / e.fuel.co2_per_fuel()),
    ]
    .into_iter()
    .find(|(c, _)| run.has(*c) && !run.is_coarse(*c))
    .and_then(|(c, k)| run.get(c).map(|x| (x, k)))?;
    let out = (0..run.n.min(n_eng.len()))
        .map(|k| {
            let (w, fuel) = (n_eng[k], rate[k] * per_g);
            if !on[k] || w.is_nan() || w <= 0.0 || !fuel.is_finite() {
                return f64::NAN;
            }
            let cw = coolant.map(|c| e.cold_weight(c[k])).unwrap_or(0.0);
            let (mut lo, mut hi) = (0.0f64, e.torque_max_nm(w));
            let at = |t: f64| e.fuel_rate_gps(w, t, cw);
            if hi.is_nan() || hi <= 0.0 || fuel < at(lo) || fuel > at(hi) {
                return f64::NAN;
            }
            for _ in 0..40 {
                let mid = 0.5 * (lo + hi);
                if at(mid) < fuel {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            0.5 * (lo + hi)
        })
        .collect();
    Some(out)
}
