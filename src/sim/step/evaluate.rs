//! One pure evaluation of the powertrain and the vehicle for clamped
//! requests: torques through the clutch or converter, shaft speeds over the
//! step, fuel and machine power. The limiters call it several times a step.

use super::prep::Prep;
use crate::physics::brakes::Brakes;
use crate::physics::engine::StarterKind;
use crate::physics::vehicle::{Motion, RoadForces};
use crate::sim::plant::Plant;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum EngMode {
    Off,
    Cranking,
    On,
}

/// Start-of-step context the evaluation needs.
#[derive(Clone, Copy, Debug)]
pub(super) struct Ctx {
    pub(super) v: f64,
    pub(super) dt: f64,
    pub(super) gear: u8,
    pub(super) ratio: f64,
    /// Gearbox input (turbine) speed at the start, rad/s.
    pub(super) w_g: f64,
    pub(super) tc_open: bool,
    pub(super) eng_mode: EngMode,
    /// Share of the crank torque/time falling into this step.
    pub(super) crank_frac: f64,
    pub(super) req_nm: f64,
    pub(super) road: RoadForces,
    pub(super) cold_w: f64,
    /// Alternator shaft power (conventional), W.
    pub(super) alt_mech_w: f64,
}

/// Clamped actuator requests.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct Act {
    pub(super) t_e: f64,
    pub(super) t_p0: f64,
    pub(super) t_p2: f64,
    /// P3 machine torque (0 without one).
    pub(super) t_p3: f64,
    /// P4 e-axle machine torque (0 without one).
    pub(super) t_p4: f64,
    pub(super) coupled: bool,
    pub(super) crank: bool,
    /// Speed of a decoupled engine held by the P0 machine (a genset), rad/s;
    /// 0: the idle governor.
    pub(super) genset_w: f64,
}

/// Everything a step produces before the battery and the 12 V net settle.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct Eval {
    pub(super) t_e: f64,
    pub(super) t_p0: f64,
    pub(super) t_p2: f64,
    pub(super) t_p3: f64,
    pub(super) t_p4: f64,
    /// Powertrain torque at the wheels, both axles.
    pub(super) t_wheel: f64,
    /// Of which on the gearbox's axle, through the gearbox and from a P3
    /// (the axle its traction limit applies to).
    pub(super) t_wheel_gearbox: f64,
    pub(super) t_fric: f64,
    pub(super) motion: Motion,
    pub(super) w_e: f64,
    pub(super) w_p0: f64,
    pub(super) w_p2: f64,
    pub(super) w_p3: f64,
    pub(super) w_p4: f64,
    pub(super) w_w_mid: f64,
    pub(super) fuel_gps: f64,
    pub(super) p_fuel: f64,
    pub(super) p_eng_shaft: f64,
    pub(super) p_mech_p0: f64,
    pub(super) p_mech_p2: f64,
    pub(super) p_el_p0: f64,
    pub(super) p_el_p2: f64,
    pub(super) p_mech_p3: f64,
    pub(super) p_el_p3: f64,
    pub(super) p_mech_p4: f64,
    pub(super) p_el_p4: f64,
    /// Gearbox and final drive, and the P3's and the e-axle's reductions.
    pub(super) p_trans_loss: f64,
    pub(super) p_clutch_loss: f64,
    pub(super) p_tc_loss: f64,
    pub(super) p_crank_mech: f64,
    pub(super) p_starter12_el: f64,
    pub(super) coupled: bool,
}

impl Eval {
    pub(super) fn p_motors(&self) -> f64 {
        self.p_el_p0 + self.p_el_p2 + self.p_el_p3 + self.p_el_p4
    }
}

#[inline]
pub(super) fn zero_current(t: f64) -> bool {
    t == 0.0
}

/// Torques through the driveline before cranking and the road.
#[derive(Clone, Copy, Debug)]
struct Torques {
    t_e: f64,
    t_p0: f64,
    t_p2: f64,
    /// Into the gearbox input (turbine), N·m.
    t_in: f64,
    /// Converter pump speed (open converter), rad/s.
    w_pump: f64,
    /// The launch clutch slips.
    slip: bool,
    /// Through the launch clutch, N·m.
    t_k: f64,
    /// On the converter pump, N·m.
    t_pump: f64,
    coupled: bool,
    dragged: bool,
}

impl Plant {
    /// Evaluate the powertrain and the vehicle for clamped requests (pure).
    pub(super) fn evaluate(&self, k: &Prep, c: &Ctx, a: &Act) -> Eval {
        let mut ev = Eval::default();
        let belt = k.belt;
        let eng = self.engine.as_ref();
        let idle = k.idle;
        let launch = k.launch;
        let crank = eng.map(|e| e.engine.start).filter(|_| a.crank);

        let Torques {
            t_e,
            mut t_p0,
            t_p2,
            mut t_in,
            w_pump,
            slip,
            t_k,
            t_pump,
            coupled,
            dragged,
        } = self.driveline_torques(k, c, a);
        // Cranking: the starter's torque (on top of any traction request for the P2).
        let mut t_crank_p0 = 0.0;
        let mut t_crank_p2 = 0.0;
        // A power split's ring holds the share of the crank torque the sun does not.
        let mut t_crank_ring = 0.0;
        if let Some(s) = crank {
            let t = s.crank_torque_nm * c.crank_frac;
            match s.starter {
                StarterKind::P0 => {
                    t_crank_p0 = if belt > 0.0 { t / belt } else { 0.0 };
                    t_p0 = 0.0;
                    if k.split {
                        t_crank_ring = t * k.ring_share;
                        t_in -= t_crank_ring;
                    }
                }
                StarterKind::P2 => t_crank_p2 = t,
                StarterKind::Starter12V => {
                    ev.p_starter12_el = t * s.crank_speed_radps / s.starter_eff;
                }
            }
        }

        let t_gb = self.gearbox.to_wheel_at(c.gear, t_in, c.w_g);
        let r = self.body.wheel_radius_m;
        // The e-axle adds at its wheels, a P3 on the gearbox's axle past the
        // gearbox (a shift does not cut either); at zero current they drag.
        let (t_p4, t_w4) = self.p4.as_ref().map_or((0.0, 0.0), |p| p.torques(a.t_p4, c.v, r));
        let (t_p3, t_w3) = self.p3.as_ref().map_or((0.0, 0.0), |p| p.torques(a.t_p3, c.v, r));
        let t_axle = if self.p3.is_some() { t_gb + t_w3 } else { t_gb };
        let t_w = if self.p4.is_some() { t_axle + t_w4 } else { t_axle };
        let t_fric = Brakes::friction_torque_nm(c.req_nm, t_w, self.brake_capacity_nm);
        let m = self.body.advance(c.v, t_w / r, t_fric / r, &c.road, c.dt);
        let v_mid = m.ds_m / c.dt;
        let w_w = v_mid / r;
        let w_g = w_w * c.ratio;

        // Shaft speeds over the step.
        let w_p2 = if c.tc_open { w_pump } else { w_g };
        let w_e = if c.tc_open && coupled {
            w_pump
        } else if coupled {
            if slip {
                launch.max(w_g)
            } else {
                w_g
            }
        } else if dragged {
            w_g
        } else if c.eng_mode == EngMode::On {
            if a.genset_w > 0.0 {
                a.genset_w
            } else {
                idle
            }
        } else {
            0.0
        };
        let w_crank = crank.map(|s| s.crank_speed_radps).unwrap_or(0.0);
        let w_p0 = if c.eng_mode == EngMode::Cranking {
            k.p0_speed(w_crank, w_g)
        } else {
            k.p0_speed(w_e, w_g)
        };

        // Engine.
        if let Some(e) = eng {
            let e = &e.engine;
            if c.eng_mode == EngMode::On {
                let w = w_e.max(1e-6);
                let t_alt = c.alt_mech_w / w;
                ev.fuel_gps = e.fuel_rate_gps_with(w_e, t_e + t_alt, c.cold_w, k.eng_axes);
                ev.p_fuel = ev.fuel_gps * k.lhv_j_per_g;
                ev.p_eng_shaft = (t_e + t_alt) * w_e;
            } else if dragged {
                ev.p_eng_shaft = t_e * w_e;
            }
        }
        // Machines.
        if let Some(p) = &self.p0 {
            let t_tot = t_p0 + t_crank_p0;
            ev.p_mech_p0 = t_tot * w_p0;
            let req_zero = zero_current(a.t_p0) && t_crank_p0 == 0.0;
            ev.p_el_p0 = if req_zero {
                0.0
            } else {
                p.motor.electrical_power_w(w_p0, t_tot, ev.p_mech_p0)
            };
        }
        if let Some(m2) = &self.p2 {
            let w_cr = w_p2.max(w_crank);
            ev.p_mech_p2 = t_p2 * w_p2 + t_crank_p2 * w_cr;
            let t_tot = t_p2 + t_crank_p2;
            let w_map = if t_crank_p2 > 0.0 { w_cr } else { w_p2 };
            ev.p_el_p2 = if zero_current(a.t_p2) && t_crank_p2 == 0.0 {
                0.0
            } else {
                m2.electrical_power_w(w_map, t_tot, ev.p_mech_p2)
            };
            if t_crank_p2 > 0.0 {
                ev.p_crank_mech += t_crank_p2 * w_cr;
            }
        }
        if let Some(p) = &self.p3 {
            (ev.w_p3, ev.p_mech_p3, ev.p_el_p3) = p.powers(t_p3, a.t_p3, w_w);
            ev.t_p3 = t_p3;
        }
        if let Some(p) = &self.p4 {
            (ev.w_p4, ev.p_mech_p4, ev.p_el_p4) = p.powers(t_p4, a.t_p4, w_w);
            ev.t_p4 = t_p4;
        }
        if t_crank_p0 > 0.0 {
            ev.p_crank_mech += t_crank_p0 * w_p0;
            if t_crank_ring > 0.0 {
                ev.p_crank_mech += t_crank_ring * w_g;
            }
        }
        if ev.p_starter12_el > 0.0 {
            ev.p_crank_mech += ev.p_starter12_el;
        }
        // Driveline losses.
        ev.p_trans_loss = t_in * w_g - t_gb * w_w;
        if self.p3.is_some() {
            ev.p_trans_loss += ev.p_mech_p3 - t_w3 * w_w;
        }
        if self.p4.is_some() {
            ev.p_trans_loss += ev.p_mech_p4 - t_w4 * w_w;
        }
        if c.tc_open {
            ev.p_tc_loss = t_pump.max(0.0) * w_pump - t_in * w_g;
        } else if coupled && slip {
            ev.p_clutch_loss = t_k * (w_e - w_g);
        }
        ev.t_e = t_e;
        ev.t_p0 = t_p0 + t_crank_p0;
        ev.t_p2 = t_p2 + t_crank_p2;
        ev.t_wheel = t_w;
        ev.t_wheel_gearbox = t_axle;
        ev.t_fric = t_fric;
        ev.motion = m;
        ev.w_e = if c.eng_mode == EngMode::Cranking { w_crank } else { w_e };
        ev.w_p0 = w_p0;
        ev.w_p2 = w_p2;
        ev.w_w_mid = w_w;
        ev.coupled = coupled;
        ev
    }
    /// Torques into the gearbox input (turbine) and on the engine shaft for
    /// the clamped requests: machine drag at zero current, the idle governor,
    /// the launch clutch slipping below the launch speed, an open converter.
    #[inline(always)]
    fn driveline_torques(&self, k: &Prep, c: &Ctx, a: &Act) -> Torques {
        let belt = k.belt;
        let eng = self.engine.as_ref();
        let idle = k.idle;
        let launch = k.launch;
        let mut t_e = 0.0;
        let mut t_p0 = a.t_p0;
        let mut t_p2 = a.t_p2;
        // P2 speed at the start of the step (for zero-current drag).
        let w_in0 = if c.tc_open { c.w_g.max(0.0) } else { c.w_g };
        if zero_current(t_p2) {
            if let Some(m) = &self.p2 {
                t_p2 = -m.drag_nm(w_in0);
            }
        }
        let coupled = a.coupled && c.eng_mode == EngMode::On && c.ratio > 0.0;
        let dragged = a.coupled && c.eng_mode == EngMode::Off && c.ratio > 0.0 && eng.is_some();
        let spinning = c.eng_mode == EngMode::On || dragged;
        // P0 drag only when the crankshaft turns.
        let w_e0 = if coupled || dragged {
            c.w_g.max(if coupled { launch } else { 0.0 })
        } else if a.genset_w > 0.0 {
            a.genset_w
        } else {
            idle
        };
        if !spinning && c.eng_mode != EngMode::Cranking {
            t_p0 = 0.0;
        } else if zero_current(t_p0) {
            if let Some(p) = &self.p0 {
                t_p0 = -p.motor.drag_nm(k.p0_speed(w_e0, w_in0));
            }
        }
        let gov = |t_p0: f64| -> (f64, f64) {
            if a.genset_w > 0.0 {
                // A genset: the P0 holds the speed, the engine gives what it
                // takes (the clamps set both within their limits).
                return (-t_p0 * belt - c.alt_mech_w / a.genset_w, t_p0);
            }
            // Idle governor: the engine supplies what the P0 takes, within its limits.
            match eng {
                Some(_) => {
                    let te = (-t_p0 * belt).clamp(k.drag_idle_nm, k.max_idle_nm - c.alt_mech_w / idle.max(1.0));
                    let tp0 = if belt > 0.0 { -te / belt } else { 0.0 };
                    (te, tp0)
                }
                None => (0.0, t_p0),
            }
        };

        // Torques into the gearbox input (turbine) and the engine shaft.
        let mut t_in;
        let mut w_pump = 0.0;
        let mut slip = false;
        let mut t_k = 0.0;
        let mut t_pump = 0.0;
        let mut sr;
        if c.tc_open {
            let tc = self.gearbox.tc.as_ref().expect("open converter implies one");
            if coupled {
                t_e = a.t_e;
            } else if c.eng_mode == EngMode::On {
                (t_e, t_p0) = gov(t_p0);
            }
            let side = if coupled { t_e + t_p0 * belt } else { 0.0 };
            // An open converter transmits no negative torque.
            if side + t_p2 < 0.0 {
                t_p2 = t_p2.max(0.0);
                if coupled && side < 0.0 {
                    (t_e, t_p0) = gov(t_p0);
                }
            }
            t_pump = (if coupled { t_e + t_p0 * belt } else { 0.0 }) + t_p2;
            let pt = tc.solve(c.w_g.max(0.0), t_pump.max(0.0));
            w_pump = pt.pump_radps;
            sr = pt.sr;
            if coupled && w_pump < idle {
                // The engine holds idle; the converter absorbs the creep torque.
                w_pump = idle;
                let tp = tc.pump_torque_nm(idle, c.w_g.max(0.0));
                t_e = (tp - t_p2 - t_p0 * belt).clamp(k.drag_idle_nm, k.max_idle_nm - c.alt_mech_w / idle.max(1.0));
                t_pump = t_e + t_p0 * belt + t_p2;
                sr = (c.w_g / idle).clamp(0.0, tc.sr_max);
            }
            t_in = if t_pump > 0.0 { tc.tr.eval(sr) * t_pump } else { 0.0 };
        } else if coupled {
            t_e = a.t_e;
            let t_c = t_e + t_p0 * belt;
            slip = c.w_g < launch;
            if slip {
                if t_c >= 0.0 {
                    t_k = t_c;
                } else {
                    (t_e, t_p0) = gov(t_p0);
                    t_k = t_e + t_p0 * belt;
                }
            } else {
                t_k = t_c;
            }
            t_in = t_k + t_p2;
        } else if dragged {
            let e = &eng.expect("dragged implies engine").engine;
            t_e = e.torque_drag_nm(c.w_g);
            t_in = t_e + t_p0 * belt + t_p2;
        } else {
            if c.eng_mode == EngMode::On {
                (t_e, t_p0) = gov(t_p0);
            }
            t_in = t_p2;
            if k.split && c.eng_mode == EngMode::On {
                // The planetary hands the ring its share of the engine torque.
                t_in += t_e * k.ring_share;
            }
        }
        if c.ratio <= 0.0 {
            t_in = 0.0;
            // In neutral the P2 (on the input shaft) has nothing to drive.
            if !c.tc_open {
                t_p2 = 0.0;
            }
        }
        Torques {
            t_e,
            t_p0,
            t_p2,
            t_in,
            w_pump,
            slip,
            t_k,
            t_pump,
            coupled,
            dragged,
        }
    }
}
