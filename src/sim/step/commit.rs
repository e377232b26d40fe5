//! Stage 7: commit the step to the state — battery, 12 V net, thermal,
//! machines, cranking, vehicle motion.

use super::evaluate::EngMode;
use super::prep::Prep;
use super::record::Outcome;
use super::state::State;
use crate::physics::battery::BatteryPoint;
use crate::sim::plant::Plant;

impl Plant {
    /// Advance every state by the step and return the battery's operating point.
    #[inline(always)]
    pub(super) fn commit(&self, pre: &Prep, st: &mut State, out: &Outcome<'_>) -> BatteryPoint {
        let (ev, dt, eng_mode) = (out.ev, out.s.dt, out.eng.mode);
        let mut p_bus = ev.p_motors() + out.net.p_dcdc_in;
        if out.p_hv_extra != 0.0 {
            p_bus += out.p_hv_extra;
        }
        let bp = match (&self.battery, &out.lim.blk) {
            (Some(b), Some(lk)) => {
                let pt = b.solve_at(lk, p_bus);
                b.advance(&mut st.bat, &pt, self.ambient_c, dt);
                pt
            }
            _ => BatteryPoint::default(),
        };
        st.deficit12_j = (st.deficit12_j + out.net.flow.battery12_w * dt).max(0.0);
        if let Some(e) = self.engine.as_ref() {
            let loss = (ev.p_fuel - ev.p_eng_shaft).max(0.0) + ev.p_crank_mech.max(0.0);
            e.thermal.advance(&mut st.th, loss, self.ambient_c, dt);
        }
        if let Some(p) = &self.p0 {
            p.motor.advance_with(&mut st.p0, ev.w_p0, ev.t_p0, dt, pre.p0_shared);
        }
        if let Some(m) = &self.p2 {
            m.advance_with(&mut st.p2, ev.w_p2, ev.t_p2, dt, pre.p2_shared);
        }
        if let Some(p) = &self.p3 {
            p.motor.advance_with(&mut st.p3, ev.w_p3, ev.t_p3, dt, pre.p3_shared);
        }
        if let Some(p) = &self.p4 {
            p.motor.advance_with(&mut st.p4, ev.w_p4, ev.t_p4, dt, pre.p4_shared);
        }
        if eng_mode == EngMode::Cranking && out.act.crank {
            st.crank_left_s -= dt;
            if st.crank_left_s <= 1e-12 {
                st.crank_left_s = 0.0;
                st.eng_on = true;
            }
        }
        let m = ev.motion;
        st.a = (m.v_next_mps - out.s.v) / dt;
        st.v = m.v_next_mps;
        st.s += m.ds_m;
        st.eng_w = if eng_mode == EngMode::Off && !ev.coupled && ev.w_e == 0.0 {
            0.0
        } else {
            ev.w_e
        };
        st.pump_w = ev.w_p2;
        st.batt_used_j += bp.power_w * dt;
        bp
    }
}
