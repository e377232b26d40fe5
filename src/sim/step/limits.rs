//! Stage 2: component limits at the speeds of the step start.

use super::prep::Prep;
use super::start::Start;
use super::state::State;
use crate::physics::battery::{BatteryLookup, PowerLimits};
use crate::physics::motor::TorqueLimits;
use crate::sim::plant::Plant;

/// Limits the HCU sees and the clamps apply.
#[derive(Clone, Copy, Debug)]
pub(super) struct Limits {
    /// Engine speed estimate used for the engine limits, rad/s.
    pub w_e_est: f64,
    pub t_e_max: f64,
    pub t_e_drag: f64,
    /// P0 shaft speed at the start, rad/s.
    pub w_p0_now: f64,
    pub l0: TorqueLimits,
    pub l2: TorqueLimits,
    /// P3 shaft speed at the start (tied to the wheels), rad/s.
    pub w_p3_now: f64,
    pub l3: TorqueLimits,
    /// P4 shaft speed at the start (tied to the wheels), rad/s.
    pub w_p4_now: f64,
    pub l4: TorqueLimits,
    /// OCV and resistances at the step start, shared by the limits, the HCU
    /// inputs and the operating point.
    pub blk: Option<BatteryLookup>,
    pub blim: PowerLimits,
}

impl Plant {
    #[inline(always)]
    pub(super) fn limits(&self, pre: &Prep, st: &State, s: &Start) -> Limits {
        let w_e_est = if s.tc_open {
            st.pump_w.max(pre.idle)
        } else {
            s.w_g.max(pre.launch)
        };
        let (t_e_max, t_e_drag) = self
            .engine
            .as_ref()
            .map(|e| e.engine.torque_limits_nm(w_e_est, pre.eng_axes))
            .unwrap_or((0.0, 0.0));
        let w_p0_now = pre.p0_speed(st.eng_w, s.w_in);
        let l0 = self
            .p0
            .as_ref()
            .map(|p| p.motor.limits_with(&st.p0, w_p0_now, pre.p0_shared))
            .unwrap_or_default();
        let l2 = self
            .p2
            .as_ref()
            .map(|m| m.limits_with(&st.p2, s.w_in, pre.p2_shared))
            .unwrap_or_default();
        let (w_p3_now, l3) = match &self.p3 {
            Some(p) => {
                let w = s.v / self.body.wheel_radius_m * p.ratio;
                (w, p.motor.limits_with(&st.p3, w, pre.p3_shared))
            }
            None => (0.0, TorqueLimits::default()),
        };
        let (w_p4_now, l4) = match &self.p4 {
            Some(p) => {
                let w = s.v / self.body.wheel_radius_m * p.ratio;
                (w, p.motor.limits_with(&st.p4, w, pre.p4_shared))
            }
            None => (0.0, TorqueLimits::default()),
        };
        let blk = self.battery.as_ref().map(|b| b.lookup(&st.bat, pre.r_shared));
        let blim = match (&self.battery, &blk) {
            (Some(b), Some(lk)) => b.power_limits_at(&st.bat, lk, s.dt),
            _ => PowerLimits {
                discharge_w: 0.0,
                charge_w: 0.0,
                crank_discharge_w: 0.0,
            },
        };
        Limits {
            w_e_est,
            t_e_max,
            t_e_drag,
            w_p0_now,
            l0,
            l2,
            w_p3_now,
            l3,
            w_p4_now,
            l4,
            blk,
            blim,
        }
    }
}
