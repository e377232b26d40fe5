//! One simulation step: driver → HCU → component controllers (clamps) →
//! physics → trace row. See `docs/physics.md` ("Step order") for the model
//! and its assumptions; [`Plant::step`] runs the stages in that order, one
//! file each.
//!
//! Speeds. Requests are decided and clamped with the speeds at the start of
//! the step (the HCU sees them; one-step lag for limits). The vehicle then
//! advances; every shaft rigidly tied to the wheels does its work at the mean
//! speed of the step (ds/dt), so the power flows of all components add up
//! exactly to the work of the road forces. Shafts decoupled by a slipping
//! element (launch clutch, open torque converter, idling engine) turn at their
//! own speed; the slip element dissipates the difference.

mod clamp;
mod commit;
mod driver;
mod engine_start;
mod evaluate;
mod flows;
mod limiters;
mod limits;
mod net12;
mod prep;
mod record;
mod search;
mod start;
mod state;
mod tally;

pub(crate) use prep::Prep;
pub use state::{InitialState, State};
pub use tally::Tally;

use super::audit::Flows;
use super::plant::Plant;
use super::trace::RowSink;
use crate::cycle::Sample;
use crate::hcu::{Controller, HcuInputs, HcuOutputs};
use evaluate::Ctx;
use limiters::Scaled;
use record::Outcome;

/// What a step reads and writes besides the plant: the state carried
/// between steps, the HCU's records, the trace and the accumulators.
pub(crate) struct StepIo<'a> {
    pub st: &'a mut State,
    pub inputs: &'a mut HcuInputs,
    pub outputs: &'a mut HcuOutputs,
    /// Where the trace row goes; `None`: the run keeps no trace.
    pub trace: Option<&'a mut dyn RowSink>,
    pub flows: &'a mut Flows,
    pub tally: &'a mut Tally,
}

impl Plant {
    /// Run step `k` (the cycle's sample `smp`, step `dt`): writes trace row
    /// `k` and accumulates flows.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn step(
        &self,
        pre: &Prep,
        k: usize,
        smp: &Sample,
        dt: f64,
        ctrl: &mut dyn Controller,
        user_mode: f64,
        io: StepIo<'_>,
    ) {
        let st = io.st;
        // 1. Cycle sample and gear; 2. limits at the present speeds.
        let s = self.start_of_step(pre, st, smp, dt);
        let lim = self.limits(pre, st, &s);
        // 3. Driver; 4. HCU (the key off of a soak keeps the engine off).
        let drv = self.drive(st, &s);
        *io.inputs = self.hcu_inputs(k, st, &s, &lim, &drv, user_mode);
        ctrl.step(io.inputs, io.outputs);
        let mut o = *io.outputs;
        o.engine_on_req &= s.key_on;
        o.clutch_closed_req &= self.has_engine_clutch;
        // 5. Engine on/off and cranking; the 12 V net.
        let eng = self.engine_on_off(st, &o, &s, pre.idle);
        let net = self.net12(st, eng, &lim.blim, s.dt);
        // 6. Component controllers clamp the requests.
        let shift_f = self.gearbox.take_shift_factor(&mut st.gb, s.dt);
        let mut act = self.clamp_requests(&o, &lim, eng.mode, net.alt_mech_w);
        act.interrupt_for_shift(shift_f);
        self.blend_regen(pre.belt, &s, &lim, drv.d.wheel_torque_req_nm, &mut act);
        self.clamp_p4_traction(&s, &mut act);
        self.genset(pre, st, &o, &s, net.alt_mech_w, &mut act);
        let ctx = Ctx {
            v: s.v,
            dt: s.dt,
            gear: s.gear,
            ratio: s.ratio,
            w_g: s.w_g,
            tc_open: s.tc_open,
            eng_mode: eng.mode,
            crank_frac: eng.crank_frac,
            req_nm: drv.d.wheel_torque_req_nm,
            road: self.body.road_forces_sc(s.v, s.grade_sc),
            cold_w: self
                .engine
                .as_ref()
                .map(|e| e.engine.cold_weight(st.th.coolant_c))
                .unwrap_or(0.0),
            alt_mech_w: net.alt_mech_w,
        };
        let ev = self.evaluate(pre, &ctx, &act);
        let mut req = Scaled { act, ev };
        // Limiters: traction, then the battery's power after the DC/DC and extra HV loads.
        let p_hv_extra = self.hv_extra_load(k);
        let limited = self.traction_limit(pre, &ctx, s.grade_sc, &mut req)
            | self.battery_limits(pre, &ctx, &lim.blim, net.p_dcdc_in, p_hv_extra, &mut req);
        io.tally.limited_steps += u32::from(limited);
        io.tally.note_request(drv.d.wheel_torque_req_nm);
        self.fuel_effects(st, eng.started, s.dt, &mut req.ev);
        let out = Outcome {
            s: &s,
            lim: &lim,
            drv: &drv,
            o: &o,
            eng,
            net: &net,
            ctx: &ctx,
            act: &req.act,
            ev: &req.ev,
            p_hv_extra,
            shift_f,
        };
        // 7. Commit: battery, 12 V net, thermal, machines, vehicle.
        let bp = self.commit(pre, st, &out);
        // Flows, tallies and the trace row.
        self.record_flows(io.flows, &out, &bp);
        out.tally(io.tally, &bp, smp.phase);
        if let Some(trace) = io.trace {
            self.record_row(pre, k, st, &out, &bp, trace);
        }
    }
}
