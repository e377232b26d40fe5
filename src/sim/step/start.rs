//! Stage 1: the cycle sample at step `k` and the gear for this step.

use super::prep::Prep;
use super::state::State;
use crate::cycle::Sample;
use crate::sim::plant::Plant;

/// The start of a step: the cycle sample, the gear and the shaft speeds.
#[derive(Clone, Copy, Debug)]
pub(super) struct Start {
    pub dt: f64,
    /// Vehicle speed at the start of the step, m/s.
    pub v: f64,
    pub v_req: f64,
    pub a_req: f64,
    pub grade: f64,
    pub key_on: bool,
    /// (sin, cos) of the grade, once per step.
    pub grade_sc: (f64, f64),
    pub gear: u8,
    pub ratio: f64,
    /// Gearbox input speed tied to the wheels, rad/s.
    pub w_g: f64,
    pub tc_open: bool,
    /// Input shaft (P2) speed: the pump side when the converter is open.
    pub w_in: f64,
}

impl Plant {
    /// Take the cycle's sample and choose the gear (shift rule on the last step's pedal).
    #[inline(always)]
    pub(super) fn start_of_step(&self, pre: &Prep, st: &mut State, smp: &Sample, dt: f64) -> Start {
        let v = st.v;
        let grade = smp.grade_rad;
        let w_wheel = v / self.body.wheel_radius_m;
        // (sin, cos) of ±0 is (±0, 1): skip libm on the flat.
        let grade_sc = if grade == 0.0 { (grade, 1.0) } else { grade.sin_cos() };
        // Last step's request, from its pedal (T_req = T_full(v)·pedal²).
        let load_wheel_nm = st.pedal
            * st.pedal
            * self
                .pedal_torque_nm
                .min(self.pedal_power_w / (v.max(1.0) / self.body.wheel_radius_m));
        self.gearbox.select_with(
            &mut st.gb,
            w_wheel,
            v,
            st.pedal,
            load_wheel_nm,
            st.kickdown,
            smp.gear,
            dt,
            pre.shift_shared,
        );
        let gear = st.gb.gear;
        let ratio = self.gearbox.ratio_total(gear);
        let w_g = w_wheel * ratio;
        let tc_open = self.gearbox.tc.is_some() && !st.gb.locked;
        Start {
            dt,
            v,
            v_req: smp.v_mps,
            a_req: smp.a_mps2,
            grade,
            key_on: smp.key_on,
            grade_sc,
            gear,
            ratio,
            w_g,
            tc_open,
            w_in: if tc_open { st.pump_w } else { w_g },
        }
    }
}
