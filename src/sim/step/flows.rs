//! The energy flows of a step, accumulated for the audit (`sim::audit`).

use super::record::Outcome;
use crate::physics::battery::BatteryPoint;
use crate::sim::audit::Flows;
use crate::sim::plant::Plant;

impl Plant {
    #[inline(always)]
    pub(super) fn record_flows(&self, fl: &mut Flows, out: &Outcome<'_>, bp: &BatteryPoint) {
        let (ev, dt, road, flow12) = (out.ev, out.s.dt, &out.ctx.road, &out.net.flow);
        let r = self.body.wheel_radius_m;
        let ds = ev.motion.ds_m;
        if out.p_hv_extra != 0.0 {
            fl.aux_j += out.p_hv_extra * dt;
        }
        fl.fuel_j += ev.p_fuel * dt;
        fl.aero_j += road.air_n * ds;
        fl.roll_j += road.roll_n * ds;
        fl.grade_j += road.grade_n * ds;
        fl.brake_j += -ev.t_fric / r * ds;
        let p_wheel = ev.t_wheel * ev.w_w_mid;
        if p_wheel >= 0.0 {
            fl.wheel_traction_j += p_wheel * dt;
        } else {
            fl.wheel_regen_j += -p_wheel * dt;
        }
        fl.engine_loss_j += (ev.p_fuel - ev.p_eng_shaft) * dt;
        fl.p0_loss_j += (ev.p_el_p0 - ev.p_mech_p0) * dt;
        fl.p2_loss_j += (ev.p_el_p2 - ev.p_mech_p2) * dt;
        if self.p3.is_some() {
            fl.p3_loss_j += (ev.p_el_p3 - ev.p_mech_p3) * dt;
        }
        if self.p4.is_some() {
            fl.p4_loss_j += (ev.p_el_p4 - ev.p_mech_p4) * dt;
        }
        fl.battery_loss_j += bp.loss_w * dt;
        if let Some(b) = self.battery.as_ref() {
            if bp.current_a < 0.0 {
                fl.coulombic_loss_j += (1.0 - b.coulombic_eff) * -bp.current_a * bp.ocv_v * dt;
            }
        }
        let p_chem = bp.ocv_v * bp.current_a;
        if p_chem >= 0.0 {
            fl.battery_chem_out_j += p_chem * dt;
        } else {
            fl.battery_chem_in_j += -p_chem * dt;
        }
        fl.battery_terminal_j += bp.power_w * dt;
        fl.transmission_loss_j += ev.p_trans_loss * dt;
        fl.clutch_loss_j += ev.p_clutch_loss * dt;
        fl.converter_loss_j += ev.p_tc_loss * dt;
        let conv_loss = flow12.supply_in_w - flow12.supply_out_w;
        if self.dcdc.is_some() {
            fl.dcdc_loss_j += conv_loss * dt;
        } else {
            fl.alternator_loss_j += conv_loss * dt;
        }
        fl.aux_j += self.net12.aux_load_w * dt;
        fl.starter_j += ev.p_crank_mech * dt;
        if flow12.battery12_w > 0.0 {
            fl.b12_out_j += flow12.battery12_w * dt;
        }
    }
}
