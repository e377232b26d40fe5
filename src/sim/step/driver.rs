//! Stages 3–4: the driver's request and the HCU inputs built from it.

use super::limits::Limits;
use super::start::Start;
use super::state::State;
use crate::hcu::HcuInputs;
use crate::physics::driver::DriverOut;
use crate::sim::plant::Plant;

/// The driver's output and the wheel speed its power request uses.
#[derive(Clone, Copy, Debug)]
pub(super) struct Driven {
    pub d: DriverOut,
    /// max(target, actual, 1 m/s) over the wheel radius, rad/s.
    pub w_wheel: f64,
}

impl Plant {
    /// The driver PI: pedal = request / full load of the powertrain at this
    /// speed (a pedal map, independent of the gear engaged, see `Plant::pedal_torque_nm`).
    #[inline(always)]
    pub(super) fn drive(&self, st: &mut State, s: &Start) -> Driven {
        let road_t = self.body.road_forces_sc(s.v_req, s.grade_sc);
        let w_wheel = s.v_req.max(s.v).max(1.0) / self.body.wheel_radius_m;
        let full_load = self.pedal_torque_nm.min(self.pedal_power_w / w_wheel);
        let d = self.driver.step(
            &mut st.drv,
            s.v_req,
            s.a_req,
            s.v,
            road_t.total(),
            full_load.max(1.0),
            self.brake_capacity_nm,
            s.dt,
        );
        st.pedal = d.pedal;
        st.kickdown = d.kickdown;
        Driven { d, w_wheel }
    }

    /// Every signal the HCU reads this step (`hcu::signals`).
    #[inline(always)]
    pub(super) fn hcu_inputs(
        &self,
        k: usize,
        st: &State,
        s: &Start,
        lim: &Limits,
        drv: &Driven,
        user_mode: f64,
    ) -> HcuInputs {
        let d = &drv.d;
        HcuInputs {
            time_s: k as f64 * s.dt,
            v_mps: s.v,
            a_mps2: st.a,
            v_target_mps: s.v_req,
            a_target_mps2: s.a_req,
            wheel_torque_req_nm: d.wheel_torque_req_nm,
            wheel_power_req_w: d.wheel_torque_req_nm * drv.w_wheel,
            pedal: d.pedal,
            brake_pedal: d.brake_pedal,
            kickdown: d.kickdown,
            grade_rad: s.grade,
            soc: self
                .battery
                .as_ref()
                .map(|b| b.displayed_soc(st.bat.soc))
                .unwrap_or(0.0),
            battery_energy_used_j: st.batt_used_j,
            battery_temp_c: st.bat.temp_c,
            battery_ocv_v: lim.blk.map(|lk| lk.ocv_v).unwrap_or(0.0),
            battery_power_dis_max_w: lim.blim.discharge_w,
            battery_power_chg_max_w: lim.blim.charge_w,
            gear: s.gear as f64,
            ratio_total: s.ratio,
            engine_on: st.eng_on,
            engine_speed_radps: st.eng_w,
            engine_torque_max_nm: lim.t_e_max,
            coolant_temp_c: st.th.coolant_c,
            input_shaft_speed_radps: s.w_in,
            p0_speed_radps: lim.w_p0_now,
            p0_torque_max_nm: lim.l0.max_nm,
            p0_torque_min_nm: lim.l0.min_nm,
            p2_speed_radps: s.w_in,
            p2_torque_max_nm: lim.l2.max_nm,
            p2_torque_min_nm: lim.l2.min_nm,
            p4_speed_radps: lim.w_p4_now,
            p4_torque_max_nm: lim.l4.max_nm,
            p4_torque_min_nm: lim.l4.min_nm,
            p3_speed_radps: lim.w_p3_now,
            p3_torque_max_nm: lim.l3.max_nm,
            p3_torque_min_nm: lim.l3.min_nm,
            user_mode,
            key_on: s.key_on,
        }
    }
}
