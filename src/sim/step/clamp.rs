//! Stage 6: the component controllers clamp the HCU's requests to the
//! limits, interrupt them during a shift and blend regeneration with the
//! friction brakes.

use super::evaluate::{Act, EngMode};
use super::limits::Limits;
use super::prep::Prep;
use super::start::Start;
use super::state::State;
use crate::hcu::HcuOutputs;
use crate::sim::plant::Plant;

impl Plant {
    /// Requests clamped to the limits; a non-finite request (a faulty HCU) becomes 0.
    #[inline(always)]
    pub(super) fn clamp_requests(&self, o: &HcuOutputs, lim: &Limits, eng_mode: EngMode, alt_mech_w: f64) -> Act {
        let t_alt = if lim.w_e_est > 0.0 {
            alt_mech_w / lim.w_e_est
        } else {
            0.0
        };
        let (l0, l2) = (lim.l0, lim.l2);
        let mut act = Act {
            t_e: o
                .engine_torque_req_nm
                .clamp(lim.t_e_drag, (lim.t_e_max - t_alt).max(lim.t_e_drag)),
            t_p0: if self.p0.is_some() {
                o.p0_torque_req_nm.clamp(l0.min_nm, l0.max_nm)
            } else {
                0.0
            },
            t_p2: if self.p2.is_some() {
                o.p2_torque_req_nm.clamp(l2.min_nm, l2.max_nm)
            } else {
                0.0
            },
            t_p3: if self.p3.is_some() {
                o.p3_torque_req_nm.clamp(lim.l3.min_nm, lim.l3.max_nm)
            } else {
                0.0
            },
            t_p4: if self.p4.is_some() {
                o.p4_torque_req_nm.clamp(lim.l4.min_nm, lim.l4.max_nm)
            } else {
                0.0
            },
            coupled: o.clutch_closed_req && self.engine.is_some(),
            crank: eng_mode == EngMode::Cranking,
            genset_w: 0.0,
        };
        if !act.t_e.is_finite() {
            act.t_e = 0.0;
        }
        if !act.t_p0.is_finite() {
            act.t_p0 = 0.0;
        }
        if !act.t_p2.is_finite() {
            act.t_p2 = 0.0;
        }
        if !act.t_p3.is_finite() {
            act.t_p3 = 0.0;
        }
        if !act.t_p4.is_finite() {
            act.t_p4 = 0.0;
        }
        act
    }

    /// The P4 e-axle's wheels slip above their axle's share of the grip:
    /// its request is clamped there (its wheel torque is linear in it).
    #[inline(always)]
    pub(super) fn clamp_p4_traction(&self, s: &Start, act: &mut Act) {
        let Some(p) = &self.p4 else { return };
        let f_lim = self.body.other_axle_traction_limit_n_cos(s.grade_sc.1) * self.body.wheel_radius_m;
        let t_w = p.wheel_torque_nm(act.t_p4);
        if t_w.abs() > f_lim {
            act.t_p4 *= f_lim / t_w.abs();
        }
    }

    /// A running engine decoupled from the wheels, with a P0 machine on its
    /// crank and a speed request above idle, is a genset: it moves towards the
    /// requested speed at its free speed rate, gives the requested torque
    /// within its limits there, and the P0 holds the speed by taking that
    /// torque (within its own limits, which then cap the engine's).
    #[inline(always)]
    pub(super) fn genset(&self, pre: &Prep, st: &State, o: &HcuOutputs, s: &Start, alt_mech_w: f64, act: &mut Act) {
        let (Some(eu), Some(p0)) = (&self.engine, &self.p0) else {
            return;
        };
        let req = o.engine_speed_req_radps;
        // A NaN request is no request.
        let requested = req > pre.idle;
        if act.coupled || act.crank || !st.eng_on || !requested || pre.belt <= 0.0 {
            return;
        }
        let e = &eu.engine;
        let mut target = req.min(e.max_radps);
        if pre.split {
            // MG1 must stay within its speed limit: ω_s = k·ω_e − (Zr/Zs)·ω_r.
            let w_s_max = 0.97 * p0.motor.max_speed_radps;
            target = target.min((w_s_max + pre.ring_k * s.w_in) / pre.belt);
        }
        let prev = st.eng_w.max(pre.idle);
        let dw = e.free_speed_rate_radps2 * s.dt;
        let w = prev + (target - prev).clamp(-dw, dw);
        let t_alt = alt_mech_w / w;
        let (t_max, t_drag) = e.torque_limits_nm(w, pre.eng_axes);
        let t_req = if o.engine_torque_req_nm.is_finite() {
            o.engine_torque_req_nm
        } else {
            0.0
        };
        let t_e = t_req.clamp(t_drag, (t_max - t_alt).max(t_drag));
        let l0 = p0.motor.limits_with(&st.p0, pre.p0_speed(w, s.w_in), pre.p0_shared);
        act.t_p0 = (-(t_e + t_alt) / pre.belt).clamp(l0.min_nm, l0.max_nm);
        act.t_e = -act.t_p0 * pre.belt - t_alt;
        act.genset_w = w;
    }

    /// Regen blending: the machines may take only a share of a braking request `req`.
    #[inline(always)]
    pub(super) fn blend_regen(&self, belt: f64, s: &Start, lim: &Limits, req: f64, act: &mut Act) {
        // In neutral only a machine past the gearbox (P3, P4) can recuperate.
        if !(req < 0.0 && (s.ratio > 0.0 || self.past_gearbox())) {
            return;
        }
        let w_m = self.regen_window_speed(s.w_in, lim.w_p3_now, lim.w_p0_now);
        let share = self.regen_share(req, s.v, w_m);
        let k0 = if act.coupled { belt * s.ratio } else { 0.0 };
        let mut neg = act.t_p0.min(0.0) * k0 + act.t_p2.min(0.0) * s.ratio;
        if let Some(p) = &self.p3 {
            neg += act.t_p3.min(0.0) * p.ratio;
        }
        if let Some(p) = &self.p4 {
            neg += act.t_p4.min(0.0) * p.ratio;
        }
        let allowed = share * req;
        if neg < allowed {
            let sc = if neg < 0.0 { allowed / neg } else { 0.0 };
            if act.t_p0 < 0.0 {
                act.t_p0 *= sc;
            }
            if act.t_p2 < 0.0 {
                act.t_p2 *= sc;
            }
            if act.t_p3 < 0.0 {
                act.t_p3 *= sc;
            }
            if act.t_p4 < 0.0 {
                act.t_p4 *= sc;
            }
        }
    }
}

impl Act {
    /// A shift interrupts the torque into the box (time-weighted share `shift_f`).
    #[inline(always)]
    pub(super) fn interrupt_for_shift(&mut self, shift_f: f64) {
        if shift_f < 1.0 {
            self.t_e *= shift_f;
            self.t_p2 *= shift_f;
            if self.coupled {
                self.t_p0 *= shift_f;
            }
        }
    }
}
