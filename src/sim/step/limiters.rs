//! The limiters: traction control and the battery's power limits scale the
//! clamped requests until the evaluated powertrain fits (see [`super::search`]).

use super::evaluate::{Act, Ctx, Eval};
use super::prep::Prep;
use super::search::{largest_feasible, Probe};
use super::state::State;
use crate::physics::battery::PowerLimits;
use crate::sim::plant::Plant;

/// A request and its evaluation, scaled together by the limiters.
#[derive(Clone, Copy, Debug)]
pub(super) struct Scaled {
    pub act: Act,
    pub ev: Eval,
}

/// Scale the motoring (sign > 0) or generating (sign < 0) machine torques by
/// s. Motoring is by power, not by torque: a machine turning backwards (MG1
/// on a power split's sun at high road speed and low engine speed) motors
/// with a negative torque. `w` = the machines' speeds (P0, P2, P3, P4).
#[inline]
fn scaled(base: &Act, s: f64, sign: f64, w: [f64; 4]) -> Act {
    let pick = |t: f64, w: f64| {
        let dir = if w < 0.0 { -sign } else { sign };
        if t * dir > 0.0 {
            t * s
        } else {
            t
        }
    };
    Act {
        t_p0: pick(base.t_p0, w[0]),
        t_p2: pick(base.t_p2, w[1]),
        t_p3: pick(base.t_p3, w[2]),
        t_p4: pick(base.t_p4, w[3]),
        ..*base
    }
}

impl Plant {
    /// Extra HV load of the gap effects (aux_load, hvac_load, measured aux input); 0 by default.
    #[inline(always)]
    pub(super) fn hv_extra_load(&self, k: usize) -> f64 {
        if self.effects.has_hv_load() && self.battery.is_some() {
            self.effects.hv_load_at(k)
        } else {
            0.0
        }
    }

    /// Traction limit of the driven axle: traction control scales the
    /// actuators driving it, through the gearbox and a P3 (a P4 e-axle's own
    /// axle is limited when its request is clamped).
    #[inline(always)]
    pub(super) fn traction_limit(&self, pre: &Prep, ctx: &Ctx, grade_sc: (f64, f64), x: &mut Scaled) -> bool {
        let r = self.body.wheel_radius_m;
        let f_lim = self.body.traction_limit_n_cos(grade_sc.1) * r;
        // Only a torque above the limit is scaled (a NaN torque is not).
        if x.ev.t_wheel_gearbox.abs() > f_lim {
            let base = x.act;
            let probe = |s: f64| {
                let a = Act {
                    t_e: base.t_e * s,
                    t_p0: base.t_p0 * s,
                    t_p2: base.t_p2 * s,
                    t_p3: base.t_p3 * s,
                    ..base
                };
                let ev = self.evaluate(pre, ctx, &a);
                Probe {
                    s,
                    g: ev.t_wheel_gearbox.abs() - f_lim,
                    ev,
                }
            };
            let p = largest_feasible(probe(0.0), x.ev.t_wheel_gearbox.abs() - f_lim, probe);
            x.act.t_e *= p.s;
            x.act.t_p0 *= p.s;
            x.act.t_p2 *= p.s;
            x.act.t_p3 *= p.s;
            x.ev = p.ev;
            return true;
        }
        false
    }

    /// Battery power limits: the machines get what the battery can give
    /// after the DC/DC input `p_dcdc_in` and the extra HV load `p_hv_extra`.
    #[inline(always)]
    pub(super) fn battery_limits(
        &self,
        pre: &Prep,
        ctx: &Ctx,
        blim: &PowerLimits,
        p_dcdc_in: f64,
        p_hv_extra: f64,
        x: &mut Scaled,
    ) -> bool {
        if self.battery.is_none() {
            return false;
        }
        // A crank may draw on the reserve below the SOC window (`crank_discharge_w`).
        let dis_w = if x.act.crank {
            blim.crank_discharge_w
        } else {
            blim.discharge_w
        };
        // What the machines may draw after the DC/DC and the extra HV loads.
        let avail_dis_of = |d: f64| (d - p_dcdc_in - p_hv_extra).max(0.0);
        let mut avail_dis = avail_dis_of(dis_w);
        let avail_chg = blim.charge_w + p_dcdc_in + p_hv_extra;
        let mut limited = false;
        let w = [x.ev.w_p0, x.ev.w_p2, x.ev.w_p3, x.ev.w_p4];
        if x.ev.p_motors() > avail_dis {
            let mut base = x.act;
            let probe = |base: &Act, s: f64, avail: f64| {
                let ev = self.evaluate(pre, ctx, &scaled(base, s, 1.0, w));
                Probe {
                    s,
                    g: ev.p_motors() - avail,
                    ev,
                }
            };
            let mut lo = probe(&base, 0.0, avail_dis);
            let mut hi_g = x.ev.p_motors() - avail_dis;
            if lo.g > 0.0 && x.act.crank {
                // Not even the start fits: postpone the crank.
                x.act.crank = false;
                base = x.act;
                avail_dis = avail_dis_of(blim.discharge_w);
                lo = probe(&base, 0.0, avail_dis);
                hi_g = probe(&base, 1.0, avail_dis).g;
            }
            let p = if hi_g <= 0.0 {
                probe(&base, 1.0, avail_dis)
            } else {
                largest_feasible(lo, hi_g, |s| probe(&base, s, avail_dis))
            };
            x.act = scaled(&base, p.s, 1.0, w);
            x.ev = p.ev;
            limited = true;
        }
        if x.ev.p_motors() < -avail_chg {
            let base = x.act;
            let probe = |s: f64| {
                let ev = self.evaluate(pre, ctx, &scaled(&base, s, -1.0, w));
                Probe {
                    s,
                    g: -avail_chg - ev.p_motors(),
                    ev,
                }
            };
            let p = largest_feasible(probe(0.0), -avail_chg - x.ev.p_motors(), probe);
            x.act = scaled(&base, p.s, -1.0, w);
            x.ev = p.ev;
            limited = true;
        }
        limited
    }

    /// Gap effects on the fuel: fuel map scale, warm-up fuel penalty and fuel
    /// per engine start (engine_efficiency, cold_start, engine_start_penalty);
    /// skipped by default.
    #[inline(always)]
    pub(super) fn fuel_effects(&self, st: &State, started: bool, dt: f64, ev: &mut Eval) {
        if !self.effects.has_fuel() {
            return;
        }
        let Some(e) = self.engine.as_ref() else { return };
        let fx = &self.effects;
        if fx.fuel_scale_frac != 0.0 {
            ev.fuel_gps *= (1.0 + fx.fuel_scale_frac).max(0.0);
        }
        if st.eng_on && st.crank_left_s <= 0.0 && fx.cold_start_gps != 0.0 {
            ev.fuel_gps = (ev.fuel_gps + fx.cold_start_gps * fx.cold_weight(st.th.coolant_c)).max(0.0);
        }
        if started && fx.start_fuel_g != 0.0 {
            ev.fuel_gps = (ev.fuel_gps + fx.start_fuel_g / dt).max(0.0);
        }
        ev.p_fuel = ev.fuel_gps * e.engine.fuel.lhv_j_per_g();
    }
}
