//! What a step decided, and its records: the per-mode and per-phase
//! tallies and the trace row.

use super::driver::Driven;
use super::engine_start::EngineStep;
use super::evaluate::{Act, Ctx, EngMode, Eval};
use super::limits::Limits;
use super::net12::Net12;
use super::prep::Prep;
use super::start::Start;
use super::state::State;
use super::tally::Tally;
use crate::hcu::HcuOutputs;
use crate::physics::battery::BatteryPoint;
use crate::physics::RPM;
use crate::sim::plant::Plant;
use crate::sim::trace::{col, Row, RowSink};

/// Everything a step decided, once the limiters and effects are through.
pub(super) struct Outcome<'a> {
    pub s: &'a Start,
    pub lim: &'a Limits,
    pub drv: &'a Driven,
    /// The HCU's requests (with the key-off applied).
    pub o: &'a HcuOutputs,
    pub eng: EngineStep,
    pub net: &'a Net12,
    pub ctx: &'a Ctx,
    pub act: &'a Act,
    pub ev: &'a Eval,
    pub p_hv_extra: f64,
    pub shift_f: f64,
}

impl Outcome<'_> {
    /// Per-mode and per-phase accumulators, and the largest speed error.
    #[inline(always)]
    pub(super) fn tally(&self, tally: &mut Tally, bp: &BatteryPoint, phase: u16) {
        let (ev, dt) = (self.ev, self.s.dt);
        let mode = self.o.mode as usize;
        let fuel_g = ev.fuel_gps * dt;
        tally.mode_time_s[mode] += dt;
        tally.mode_batt_j[mode] += bp.power_w * dt;
        tally.mode_fuel_j[mode] += ev.p_fuel * dt;
        tally.fuel_g += fuel_g;
        let ph = (phase as usize).min(tally.phase_dist_m.len().saturating_sub(1));
        if !tally.phase_dist_m.is_empty() {
            tally.phase_dist_m[ph] += ev.motion.ds_m;
            tally.phase_fuel_g[ph] += fuel_g;
            tally.phase_batt_j[ph] += bp.power_w * dt;
        }
        let err = (self.s.v_req - self.s.v).abs();
        if err > tally.max_err_mps {
            tally.max_err_mps = err;
        }
    }
}

impl Plant {
    /// Trace row `k`, written after step `k` is applied: time, speeds and
    /// gear as at the start of the step, the actions over it, and the
    /// integrated states (distance, SOC, energies, temperatures) at its end
    /// (docs/outputs.md lists which column is which).
    #[inline(always)]
    pub(super) fn record_row(
        &self,
        pre: &Prep,
        k: usize,
        st: &State,
        out: &Outcome<'_>,
        bp: &BatteryPoint,
        trace: &mut dyn RowSink,
    ) {
        let (s, ev, o, d) = (out.s, out.ev, out.o, &out.drv.d);
        let eng_mode = out.eng.mode;
        let grade = s.grade;
        // Filled in full, then stored with one bounds check per column.
        let mut row: Row = [0.0; col::N];
        row[col::TIME_S] = k as f64 * s.dt;
        row[col::TARGET_SPEED_KMH] = s.v_req * 3.6;
        row[col::SPEED_KMH] = s.v * 3.6;
        // tan(±0) = ±0: skip the libm call on the flat.
        row[col::GRADE_PCT] = if grade == 0.0 { grade } else { grade.tan() } * 100.0;
        row[col::GEAR] = s.gear as f64;
        row[col::WHEEL_TORQUE_REQ_NM] = d.wheel_torque_req_nm;
        row[col::ENGINE_ON] = (eng_mode == EngMode::On) as u8 as f64;
        row[col::ENGINE_SPEED_RPM] = ev.w_e / RPM;
        row[col::ENGINE_TORQUE_NM] = ev.t_e;
        row[col::COOLANT_TEMP_C] = st.th.coolant_c;
        row[col::P0_TORQUE_NM] = ev.t_p0;
        row[col::P2_TORQUE_NM] = ev.t_p2;
        row[col::BATTERY_CURRENT_A] = bp.current_a;
        row[col::BATTERY_VOLTAGE_V] = bp.voltage_v;
        row[col::BATTERY_POWER_W] = bp.power_w;
        row[col::BATTERY_ENERGY_USED_KWH] = st.batt_used_j / 3.6e6;
        row[col::SOC_PCT] = self
            .battery
            .as_ref()
            .map(|b| b.displayed_soc(st.bat.soc))
            .unwrap_or(0.0)
            * 100.0;
        row[col::FUEL_RATE_GPS] = ev.fuel_gps;
        row[col::CO2_RATE_GPS] = ev.fuel_gps * pre.co2_per_fuel;
        row[col::MODE] = o.mode as usize as f64;
        row[col::WHEEL_TORQUE_NM] = ev.t_wheel;
        row[col::FRICTION_BRAKE_TORQUE_NM] = ev.t_fric;
        row[col::PEDAL] = d.pedal;
        row[col::BRAKE_PEDAL] = d.brake_pedal;
        row[col::CLUTCH_CLOSED] = ev.coupled as u8 as f64;
        row[col::ENGINE_CRANKING] = (eng_mode == EngMode::Cranking) as u8 as f64;
        row[col::P0_SPEED_RPM] = ev.w_p0 / RPM;
        row[col::P2_SPEED_RPM] = ev.w_p2 / RPM;
        row[col::P0_ELEC_POWER_W] = ev.p_el_p0;
        row[col::P2_ELEC_POWER_W] = ev.p_el_p2;
        row[col::BATTERY_OCV_V] = bp.ocv_v;
        row[col::BATTERY_R_OHM] = bp.r_ohm;
        row[col::BATTERY_LOSS_W] = bp.loss_w;
        row[col::BATTERY_TEMP_C] = st.bat.temp_c;
        row[col::SOC_TRUE_PCT] = st.bat.soc * 100.0;
        row[col::BATTERY_P_DIS_MAX_W] = out.lim.blim.discharge_w;
        row[col::BATTERY_P_CHG_MAX_W] = out.lim.blim.charge_w;
        row[col::ACCEL_MPS2] = st.a;
        row[col::DISTANCE_M] = st.s;
        row[col::BLOCK_TEMP_C] = st.th.block_c;
        row[col::OIL_TEMP_C] = st.th.oil_c;
        row[col::TC_LOCKED] = (!s.tc_open) as u8 as f64;
        row[col::SHIFT_FACTOR] = out.shift_f;
        // The raw requests, with a non-finite request (a faulty HCU) shown as 0.
        let fin = |x: f64| if x.is_finite() { x } else { 0.0 };
        row[col::ENGINE_REQ_TORQUE_NM] = fin(o.engine_torque_req_nm);
        row[col::P0_REQ_TORQUE_NM] = fin(o.p0_torque_req_nm);
        row[col::P2_REQ_TORQUE_NM] = fin(o.p2_torque_req_nm);
        row[col::P4_TORQUE_NM] = ev.t_p4;
        row[col::P4_SPEED_RPM] = ev.w_p4 / RPM;
        row[col::P4_ELEC_POWER_W] = ev.p_el_p4;
        row[col::P4_REQ_TORQUE_NM] = fin(o.p4_torque_req_nm);
        row[col::P3_TORQUE_NM] = ev.t_p3;
        row[col::P3_SPEED_RPM] = ev.w_p3 / RPM;
        row[col::P3_ELEC_POWER_W] = ev.p_el_p3;
        row[col::P3_REQ_TORQUE_NM] = fin(o.p3_torque_req_nm);
        trace.row(k, &row);
    }
}
