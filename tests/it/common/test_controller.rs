//! A small rule-based HCU for tests and benches only (product code has no
//! hybrid control logic): good enough that every reference vehicle follows
//! NEDC and WLTC 3b. Not a reference strategy.
//!
//! * conventional: engine only; BEV: motor only;
//! * P0 (MHEV): engine always on, BSG regenerates when braking, boosts when the
//!   engine saturates and sustains the SOC around 50 %;
//! * P2 / P0-P2 (PHEV): EV below a speed and wheel-power threshold, engine +
//!   motor above (motor boosts when the engine saturates, charges when the SOC is
//!   low), regeneration when braking; the engine stays on for a minimum time;
//! * series: the traction machine drives; the genset runs at 3500 rpm and
//!   70 % of the engine's full load while the SOC is below 30 % (to 35 %);
//! * power split: engine on above 8 kW at the wheels or below 45 % SOC (off
//!   below 4 kW and above 50 %), giving that power plus a charge power below
//!   55 % SOC, at a speed rising with it; MG2 gives the rest at the ring;
//! * P2+P4: as P2, with 40 % of the wheel request on the e-axle while the
//!   engine is off (driving and braking);
//! * P3 (with or without P0, P2, P4): as P2, with the gearbox machine's
//!   wheel torque on the P3 (half of it when there is a P2 too).

use emsc::hcu::{Controller, HcuInputs, HcuOutputs, Mode};
use emsc::sim::Plant;
use emsc::vehicle::spec::Architecture;

#[derive(Clone, Debug)]
pub struct TestConfig {
    pub arch: Architecture,
    pub belt_ratio: f64,
    /// Engine on above this wheel power / speed (PHEV).
    pub p_on_w: f64,
    pub p_off_w: f64,
    pub v_on_mps: f64,
    pub v_off_mps: f64,
    /// Displayed SOC below which the engine runs and charges (PHEV).
    pub soc_low: f64,
    /// Charge-sustaining target (displayed SOC).
    pub soc_target: f64,
    pub min_on_s: f64,
    /// The P4 e-axle's ratio; 0 without one.
    pub p4_ratio: f64,
    /// The P3's ratio to the wheels; 0 without one.
    pub p3_ratio: f64,
    pub has_p2: bool,
    /// Share of the engine torque a power split's planetary hands the ring.
    pub ring_share: f64,
}

impl TestConfig {
    pub fn for_plant(p: &Plant) -> TestConfig {
        let belt = p.p0.as_ref().map(|x| x.belt_ratio).unwrap_or(1.0);
        let (p_on, v_on) = match p.p2.as_ref().or(p.p3.as_ref().map(|m| &m.motor)) {
            // Up to ~45 % of the P2 peak power in EV, EV below 60 km/h.
            Some(m) => {
                let c = &m.peak_motoring;
                let p_peak = c
                    .axis()
                    .points()
                    .iter()
                    .zip(c.data())
                    .map(|(w, t)| w * t)
                    .fold(0.0, f64::max);
                (0.45 * p_peak, 60.0 / 3.6)
            }
            None => (0.0, 0.0),
        };
        TestConfig {
            arch: p.architecture,
            belt_ratio: belt,
            p_on_w: p_on.min(40e3),
            p_off_w: 0.6 * p_on.min(40e3),
            v_on_mps: v_on,
            v_off_mps: 0.85 * v_on,
            soc_low: 0.12,
            soc_target: 0.5,
            min_on_s: 5.0,
            p4_ratio: p.p4.as_ref().map(|x| x.ratio).unwrap_or(0.0),
            p3_ratio: p.p3.as_ref().map(|x| x.ratio).unwrap_or(0.0),
            has_p2: p.p2.is_some(),
            ring_share: p.planetary.map(|g| g.ring_share()).unwrap_or(0.0),
        }
    }
}

pub struct TestController {
    pub cfg: TestConfig,
    hybrid: bool,
    on_time_s: f64,
    last_t: f64,
}

impl TestController {
    pub fn new(cfg: TestConfig) -> TestController {
        TestController {
            cfg,
            hybrid: false,
            on_time_s: 0.0,
            last_t: 0.0,
        }
    }

    pub fn for_plant(p: &Plant) -> TestController {
        TestController::new(TestConfig::for_plant(p))
    }
}

const ETA_GUESS: f64 = 0.95;

/// The mode the series and power-split rules report (a running engine counts as charging).
fn genset_mode(standstill: bool, req: f64, engine_runs: bool) -> Mode {
    if standstill {
        Mode::Standstill
    } else if req < 0.0 {
        Mode::Regen
    } else if engine_runs {
        Mode::Charge
    } else {
        Mode::Ev
    }
}

impl Controller for TestController {
    fn reset(&mut self) {
        self.hybrid = false;
        self.on_time_s = 0.0;
        self.last_t = 0.0;
    }

    fn step(&mut self, i: &HcuInputs, o: &mut HcuOutputs) {
        let dt = (i.time_s - self.last_t).max(0.0);
        self.last_t = i.time_s;
        let req = i.wheel_torque_req_nm;
        let ratio = i.ratio_total;
        // Torque wanted at the gearbox input.
        let t_in = if ratio > 0.0 {
            if req >= 0.0 {
                req / (ratio * ETA_GUESS)
            } else {
                req * ETA_GUESS / ratio
            }
        } else {
            0.0
        };
        let standstill = i.v_mps < 0.1 && i.v_target_mps < 0.1;
        *o = HcuOutputs::default();
        match self.cfg.arch {
            Architecture::Conventional => {
                o.engine_on_req = true;
                o.clutch_closed_req = true;
                o.engine_torque_req_nm = if req >= 0.0 { t_in } else { -1e3 };
                o.mode = if standstill {
                    Mode::Standstill
                } else if req < 0.0 {
                    Mode::Brake
                } else {
                    Mode::EngineOnly
                };
            }
            Architecture::PowerSplit | Architecture::PowerSplitP4 => {
                let p = i.wheel_power_req_w;
                if (p > 8e3 || i.soc < 0.45) && !standstill {
                    self.hybrid = true;
                } else if p < 4e3 && i.soc > 0.5 {
                    self.hybrid = false;
                }
                let rpm = std::f64::consts::PI / 30.0;
                // Engine power: the request, plus charging below 55 % SOC.
                let p_e = p.max(0.0) + 3e3 + 100e3 * (0.55 - i.soc).max(0.0);
                let w = (1200.0 + 0.08 * p_e).min(4800.0) * rpm;
                let t_e = if self.hybrid && i.engine_on {
                    (p_e / w).min(110.0)
                } else {
                    0.0
                };
                o.engine_on_req = self.hybrid;
                o.engine_speed_req_radps = w;
                o.engine_torque_req_nm = t_e;
                o.p2_torque_req_nm = t_in - t_e * self.cfg.ring_share;
                o.mode = genset_mode(standstill, req, self.hybrid);
            }
            Architecture::Series | Architecture::SeriesP4 => {
                o.p2_torque_req_nm = t_in;
                if i.soc < 0.30 {
                    self.hybrid = true;
                } else if i.soc > 0.35 {
                    self.hybrid = false;
                }
                o.engine_on_req = self.hybrid;
                o.engine_speed_req_radps = 3500.0 * std::f64::consts::PI / 30.0;
                o.engine_torque_req_nm = 0.7 * i.engine_torque_max_nm;
                o.mode = genset_mode(standstill, req, self.hybrid);
            }
            Architecture::Bev | Architecture::BevP4 => {
                o.p2_torque_req_nm = t_in;
                o.mode = if standstill {
                    Mode::Standstill
                } else if req < 0.0 {
                    Mode::Regen
                } else {
                    Mode::Ev
                };
            }
            Architecture::P0 | Architecture::P0p4 => {
                let belt = self.cfg.belt_ratio;
                o.engine_on_req = true;
                o.clutch_closed_req = true;
                if req < 0.0 {
                    o.engine_torque_req_nm = -1e3; // fuel cut
                                                   // Less recuperation as the small battery fills up.
                    o.p0_torque_req_nm = t_in / belt * ((0.8 - i.soc) / 0.2).clamp(0.0, 1.0);
                    o.mode = if standstill { Mode::Standstill } else { Mode::Regen };
                } else {
                    // Charge sustaining: charge below the target, assist above it.
                    let t_soc = ((self.cfg.soc_target - i.soc) * 300.0).clamp(-20.0, 15.0);
                    // Assist no more than the request (the engine stays >= 0), within the BSG limits.
                    let t_batt = 0.85 * i.battery_power_dis_max_w / i.p0_speed_radps.max(1.0);
                    let p0_max = i.p0_torque_max_nm.min(t_batt);
                    let mut t_p0 = (-t_soc).min(t_in.max(0.0) / belt).clamp(i.p0_torque_min_nm, p0_max);
                    let mut t_e = t_in - t_p0 * belt;
                    if t_e > i.engine_torque_max_nm {
                        t_p0 = ((t_e - i.engine_torque_max_nm) / belt + t_p0).min(p0_max);
                        t_e = i.engine_torque_max_nm;
                    }
                    o.engine_torque_req_nm = t_e;
                    o.p0_torque_req_nm = t_p0;
                    o.mode = if standstill {
                        Mode::Standstill
                    } else if t_p0 > 0.5 {
                        Mode::Boost
                    } else if t_p0 < -0.5 {
                        Mode::Charge
                    } else {
                        Mode::EngineOnly
                    };
                }
            }
            Architecture::P2
            | Architecture::P4
            | Architecture::P0p2
            | Architecture::P2p4
            | Architecture::P0p2p4
            | Architecture::P3
            | Architecture::P0p3
            | Architecture::P2p3
            | Architecture::P0p2p3
            | Architecture::P3p4
            | Architecture::P0p3p4
            | Architecture::P2p3p4
            | Architecture::P0p2p3p4 => {
                let c = &self.cfg;
                let p_req = i.wheel_power_req_w;
                let want_on = p_req > c.p_on_w || i.v_mps > c.v_on_mps || i.soc < c.soc_low || i.kickdown;
                let may_off = p_req < c.p_off_w && i.v_mps < c.v_off_mps && i.soc > c.soc_low + 0.03 && !i.kickdown;
                if !self.hybrid && want_on && !standstill {
                    self.hybrid = true;
                    self.on_time_s = 0.0;
                } else if self.hybrid && may_off && self.on_time_s >= c.min_on_s {
                    self.hybrid = false;
                }
                if self.hybrid {
                    self.on_time_s += dt;
                }
                if self.hybrid && req >= 0.0 {
                    o.engine_on_req = true;
                    o.clutch_closed_req = i.engine_on;
                    if i.engine_on {
                        let charge = ((c.soc_target.min(0.2) - i.soc) * 400.0).clamp(0.0, 60.0);
                        let t_e = (t_in + charge).clamp(0.0, i.engine_torque_max_nm);
                        o.engine_torque_req_nm = t_e;
                        o.p2_torque_req_nm = t_in - t_e;
                        o.mode = if o.p2_torque_req_nm > 1.0 {
                            Mode::Boost
                        } else if o.p2_torque_req_nm < -1.0 {
                            Mode::Charge
                        } else {
                            Mode::EngineOnly
                        };
                    } else {
                        o.p2_torque_req_nm = t_in;
                        o.mode = Mode::EngineStart;
                    }
                } else {
                    // EV or braking: engine off unless it must stay on; regen with the P2.
                    let keep = self.hybrid && self.on_time_s < c.min_on_s;
                    o.engine_on_req = keep;
                    o.clutch_closed_req = false;
                    o.p2_torque_req_nm = t_in;
                    o.mode = if standstill {
                        Mode::Standstill
                    } else if req < 0.0 {
                        Mode::Regen
                    } else {
                        Mode::Ev
                    };
                }
            }
        }
        let r4 = self.cfg.p4_ratio;
        if r4 > 0.0 && !o.engine_on_req && ratio > 0.0 {
            // A share of the wheel request on the e-axle, the rest through the P2.
            let t4 = (0.4 * req / r4).clamp(i.p4_torque_min_nm, i.p4_torque_max_nm);
            o.p4_torque_req_nm = t4;
            o.p2_torque_req_nm -= t4 * r4 / ratio;
        }
        let r3 = self.cfg.p3_ratio;
        if r3 > 0.0 {
            // The gearbox machine's wheel torque on the P3: all of it, or half
            // with a P2; in neutral the P3 alone drives while the engine is off.
            let share = if self.cfg.has_p2 { 0.5 } else { 1.0 };
            let t_w = if ratio > 0.0 {
                o.p2_torque_req_nm * ratio
            } else if !o.engine_on_req {
                req
            } else {
                0.0
            };
            let t3 = (share * t_w / r3).clamp(i.p3_torque_min_nm, i.p3_torque_max_nm);
            o.p3_torque_req_nm = t3;
            if !self.cfg.has_p2 {
                o.p2_torque_req_nm = 0.0;
            } else if ratio > 0.0 {
                o.p2_torque_req_nm -= t3 * r3 / ratio;
            }
        }
    }
}
