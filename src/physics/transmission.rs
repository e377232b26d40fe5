//! Transmission: gear ratios + final drive with per-gear efficiency, gear
//! choice (prescribed by the cycle or a shift rule over input speed × pedal),
//! torque interruption during shifts, and the automatic's torque converter
//! with lock-up. Manual, dual-clutch, automatic and single-speed boxes share
//! this model; what differs is the data (shift time, torque factor, launch
//! element). The separation clutch K0 and the launch slip are handled by the
//! plant (`sim::plant`), which owns the shafts.
//!
//! Efficiency: forward flow T_out = T_in·i·η; reverse flow (wheels drive the
//! input) T_out = T_in·i/η, so the loss P_in − P_out is ≥ 0 both ways. A box
//! with a spin loss first loses a load-independent drag torque at its input
//! (oil pump, open clutches, bearings, churning), growing with input speed:
//! T_out = (T_in − T_spin)·i·η, or ·i/η when that is negative.

use super::map::Table1;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GearboxKind {
    Manual,
    Dct,
    Automatic,
    SingleSpeed,
}

/// Up/down shift lines: gearbox input speed (rad/s) over pedal (0..1).
#[derive(Clone, Debug)]
pub struct ShiftRule {
    pub up: Table1,
    pub down: Table1,
    pub min_time_in_gear_s: f64,
}

impl ShiftRule {
    /// Whether both lines have the same pedal axis (see [`ShiftRule::lines`]).
    pub fn shares_axis(&self) -> bool {
        self.up.same_axis(&self.down)
    }

    /// (upshift, downshift) speeds at `pedal`; one lookup when `shared`
    /// (from [`ShiftRule::shares_axis`]).
    #[inline]
    pub fn lines(&self, pedal: f64, shared: bool) -> (f64, f64) {
        if shared {
            let (i, t) = self.up.axis().locate(pedal);
            (self.up.at(i, t), self.down.at(i, t))
        } else {
            (self.up.eval(pedal), self.down.eval(pedal))
        }
    }
}

/// Torque converter: capacity factor K(SR) (rad/s per √(N·m)) and torque
/// ratio TR(SR) over speed ratio SR = ω_turbine/ω_pump. Pump torque
/// T_p = (ω_p / K)², turbine torque T_t = TR·T_p.
#[derive(Clone, Debug)]
pub struct TorqueConverter {
    pub k: Table1,
    pub tr: Table1,
    /// SR as a function of h = ω_t/√T_p = SR·K(SR) (precomputed inverse).
    inv: Table1,
    pub sr_max: f64,
    pub lockup_min_gear: u8,
    pub lockup_radps: f64,
}

/// Operating point of an open converter.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct TcPoint {
    pub pump_radps: f64,
    pub turbine_nm: f64,
    pub sr: f64,
}

/// Why converter curves make no converter.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum ConverterError {
    #[error("capacity factor must be positive")]
    CapacityNotPositive,
    #[error("speed ratio × capacity factor must increase with speed ratio")]
    NotMonotonic,
}

impl TorqueConverter {
    /// Builds the converter; `Err` when SR·K(SR) is not strictly increasing
    /// (then the operating point would not be unique).
    pub fn new(
        k: Table1,
        tr: Table1,
        lockup_min_gear: u8,
        lockup_radps: f64,
    ) -> Result<TorqueConverter, ConverterError> {
        let sr_max = k.axis().last().min(tr.axis().last()).min(0.999);
        let n = 400;
        let srs: Vec<f64> = (0..n).map(|i| sr_max * i as f64 / (n - 1) as f64).collect();
        let hs: Vec<f64> = srs.iter().map(|&s| s * k.eval(s)).collect();
        if k.min_value() <= 0.0 {
            return Err(ConverterError::CapacityNotPositive);
        }
        let inv = Table1::new(hs, srs).map_err(|_| ConverterError::NotMonotonic)?;
        Ok(TorqueConverter {
            k,
            tr,
            inv,
            sr_max,
            lockup_min_gear,
            lockup_radps,
        })
    }

    /// Pump speed and turbine torque for pump torque `t_p` ≥ 0 at turbine speed `w_t` ≥ 0.
    #[inline]
    pub fn solve(&self, w_t: f64, t_p: f64) -> TcPoint {
        if t_p <= 1e-9 {
            return TcPoint {
                pump_radps: w_t,
                turbine_nm: 0.0,
                sr: 1.0,
            };
        }
        let sq = t_p.sqrt();
        let sr = self.inv.eval(w_t.max(0.0) / sq);
        let pump = if sr < 1e-3 { self.k.eval(sr) * sq } else { w_t / sr };
        TcPoint {
            pump_radps: pump,
            turbine_nm: self.tr.eval(sr) * t_p,
            sr,
        }
    }

    /// Pump torque absorbed at pump speed `w_p` and turbine speed `w_t` (e.g. creep at idle).
    #[inline]
    pub fn pump_torque_nm(&self, w_p: f64, w_t: f64) -> f64 {
        if w_p <= 0.0 {
            return 0.0;
        }
        let sr = (w_t / w_p).max(0.0);
        if sr >= self.sr_max {
            return 0.0;
        }
        let q = w_p / self.k.eval(sr);
        q * q
    }
}

#[derive(Clone, Debug)]
pub struct Gearbox {
    pub kind: GearboxKind,
    /// Gear ratios, first gear first.
    pub ratios: Vec<f64>,
    pub efficiency: Vec<f64>,
    /// Load-independent drag at the input; `None`: none.
    pub spin: Option<SpinLoss>,
    pub final_ratio: f64,
    pub final_eff: f64,
    pub shift_time_s: f64,
    /// Share of the input torque that still reaches the wheels during a shift.
    pub shift_torque_factor: f64,
    pub use_cycle_gears: bool,
    pub rule: Option<ShiftRule>,
    pub tc: Option<TorqueConverter>,
    /// Highest input speed the box lets the engine/motor reach before forcing an upshift, rad/s.
    pub max_input_radps: f64,
    /// Peak torque of everything driving the input shaft (engine + machines),
    /// N·m, for the "can the next gear deliver it" test; infinite = no test.
    pub shaft_torque_max_nm: f64,
}

/// The box's drag torque at its input whatever the load it carries:
/// T_spin = `torque_nm` + `nm_per_radps`·ω_in, faded in over the first
/// `SPIN_FADE_RADPS` of input speed so that a box at rest holds nothing.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpinLoss {
    pub torque_nm: f64,
    pub nm_per_radps: f64,
}

/// Input speed (100 rpm) below which the spin loss fades to zero at rest.
pub const SPIN_FADE_RADPS: f64 = 100.0 * std::f64::consts::PI / 30.0;

impl SpinLoss {
    #[inline]
    pub fn torque_at(&self, w_in: f64) -> f64 {
        let w = w_in.abs();
        (self.torque_nm + self.nm_per_radps * w) * (w / SPIN_FADE_RADPS).min(1.0)
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GearboxState {
    pub gear: u8,
    pub shift_left_s: f64,
    pub time_in_gear_s: f64,
    pub locked: bool,
}

impl Default for GearboxState {
    fn default() -> Self {
        GearboxState {
            gear: 1,
            shift_left_s: 0.0,
            time_in_gear_s: 0.0,
            locked: false,
        }
    }
}

impl Gearbox {
    pub fn n_gears(&self) -> u8 {
        self.ratios.len() as u8
    }

    /// Gear × final drive; 0 in neutral.
    #[inline]
    pub fn ratio_total(&self, gear: u8) -> f64 {
        if gear == 0 || gear as usize > self.ratios.len() {
            0.0
        } else {
            self.ratios[gear as usize - 1] * self.final_ratio
        }
    }

    /// Gear × final drive efficiency; 1 in neutral.
    #[inline]
    pub fn eff_total(&self, gear: u8) -> f64 {
        if gear == 0 || gear as usize > self.ratios.len() {
            1.0
        } else {
            self.efficiency[gear as usize - 1] * self.final_eff
        }
    }

    /// The spin loss at input speed `w_in` in `gear`, N·m (0 in neutral or without one).
    #[inline]
    pub fn spin_torque_nm(&self, gear: u8, w_in: f64) -> f64 {
        match self.spin {
            Some(s) if gear != 0 && gear as usize <= self.ratios.len() => s.torque_at(w_in),
            _ => 0.0,
        }
    }

    /// Wheel torque from input torque in `gear` at input speed `w_in`: the
    /// spin loss first, then the efficiency (see the module doc).
    #[inline]
    pub fn to_wheel_at(&self, gear: u8, t_in: f64, w_in: f64) -> f64 {
        // Without a spin loss this subtracts +0.0: the same bits as `to_wheel`.
        self.to_wheel(gear, t_in - self.spin_torque_nm(gear, w_in))
    }

    /// Wheel torque from input torque in `gear`, without the spin loss (see
    /// the module doc for the loss direction).
    #[inline]
    pub fn to_wheel(&self, gear: u8, t_in: f64) -> f64 {
        let i = self.ratio_total(gear);
        let eta = self.eff_total(gear);
        if t_in >= 0.0 {
            t_in * i * eta
        } else {
            t_in * i / eta
        }
    }

    /// The gear a run starting at `v_mps` begins in: the lowest gear the
    /// shift rule would not leave at once (light-load lines, i.e. pedal 0),
    /// and never above the input speed limit. A log that starts on the move
    /// would otherwise begin in first and spend its first seconds upshifting.
    pub fn settled_gear(&self, v_mps: f64, wheel_radius_m: f64) -> u8 {
        let n = self.n_gears();
        if self.kind == GearboxKind::SingleSpeed || n <= 1 || v_mps < 0.5 || wheel_radius_m <= 0.0 {
            return 1;
        }
        let w_in = |g: u8| v_mps / wheel_radius_m * self.ratio_total(g);
        let mut g = 1;
        if let Some(rule) = &self.rule {
            let (up, down) = rule.lines(0.0, false);
            while g < n && w_in(g) > up && w_in(g + 1) > down {
                g += 1;
            }
        }
        while g < n && w_in(g) > self.max_input_radps {
            g += 1;
        }
        g
    }

    /// Choose the gear for this step (and start a shift when it changes).
    /// `w_wheel` rad/s, `pedal` 0..1, `load_wheel_nm` the wheel torque the
    /// driver asks for, `prescribed` 0 = none.
    #[allow(clippy::too_many_arguments)]
    pub fn select(
        &self,
        st: &mut GearboxState,
        w_wheel: f64,
        v_mps: f64,
        pedal: f64,
        load_wheel_nm: f64,
        kickdown: bool,
        prescribed: u8,
        dt_s: f64,
    ) {
        self.select_with(
            st,
            w_wheel,
            v_mps,
            pedal,
            load_wheel_nm,
            kickdown,
            prescribed,
            dt_s,
            false,
        )
    }

    /// [`Gearbox::select`]; `shared_lines` from [`ShiftRule::shares_axis`]
    /// saves a lookup.
    #[allow(clippy::too_many_arguments)]
    #[inline]
    pub fn select_with(
        &self,
        st: &mut GearboxState,
        w_wheel: f64,
        v_mps: f64,
        pedal: f64,
        load_wheel_nm: f64,
        kickdown: bool,
        prescribed: u8,
        dt_s: f64,
        shared_lines: bool,
    ) {
        let n = self.n_gears();
        let old = st.gear;
        let mut g = old.clamp(1, n.max(1));
        if self.kind == GearboxKind::SingleSpeed || n <= 1 {
            g = 1;
        } else if self.use_cycle_gears && prescribed > 0 {
            g = prescribed.min(n);
        } else if let Some(rule) = &self.rule {
            let w_in = |g: u8| w_wheel * self.ratio_total(g);
            if v_mps < 0.5 {
                g = 1;
            } else {
                let (up, down) = rule.lines(pedal, shared_lines);
                // No new shift while one is in progress or before the gear has settled
                // (a kick-down may downshift early).
                let idle = st.shift_left_s <= 0.0;
                let settled = idle && st.time_in_gear_s >= rule.min_time_in_gear_s;
                let kickdown = kickdown && idle && st.time_in_gear_s >= 0.5 * rule.min_time_in_gear_s;
                // Upshift only if the next gear can still deliver the request
                // with a margin (70 % of the powertrain's shaft torque there).
                let deliverable = |g: u8| {
                    let cap = self.shaft_torque_max_nm * self.ratio_total(g + 1) * self.eff_total(g + 1);
                    load_wheel_nm <= 0.7 * cap
                };
                if settled && w_in(g) > up && g < n && w_in(g + 1) > down && deliverable(g) {
                    g += 1;
                } else if (settled || kickdown) && w_in(g) < down && g > 1 {
                    g -= 1;
                    // Kick-down and hard braking may skip gears.
                    while g > 1 && w_in(g) < down && w_in(g - 1) < up {
                        g -= 1;
                    }
                }
                while g < n && w_in(g) > self.max_input_radps {
                    g += 1;
                }
            }
        }
        if g != old {
            st.gear = g;
            st.time_in_gear_s = 0.0;
            self.begin_shift(st, old, g, v_mps);
        }
        st.time_in_gear_s += dt_s;
        if let Some(tc) = &self.tc {
            let w_t = w_wheel * self.ratio_total(st.gear);
            let on = st.gear >= tc.lockup_min_gear && w_t >= tc.lockup_radps;
            let off = st.gear < tc.lockup_min_gear || w_t < 0.9 * tc.lockup_radps;
            if on {
                st.locked = true;
            } else if off {
                st.locked = false;
            }
        } else {
            st.locked = true;
        }
    }

    /// A change of gear from `old` to `new` at `v_mps` starts the shift's
    /// torque interruption; launching from standstill into first is not a
    /// shift. (The identification's replay starts it at a logged change.)
    #[inline]
    pub fn begin_shift(&self, st: &mut GearboxState, old: u8, new: u8, v_mps: f64) {
        if new != old && !(old == 0 || (v_mps < 0.5 && new == 1)) {
            st.shift_left_s = self.shift_time_s;
        }
    }

    /// Share of the input torque transmitted in this step (time-weighted over
    /// the part of the step the shift lasts); counts the shift timer down.
    #[inline]
    pub fn take_shift_factor(&self, st: &mut GearboxState, dt_s: f64) -> f64 {
        if st.shift_left_s <= 0.0 {
            return 1.0;
        }
        let frac = (st.shift_left_s / dt_s).min(1.0);
        st.shift_left_s = (st.shift_left_s - dt_s).max(0.0);
        1.0 - (1.0 - self.shift_torque_factor) * frac
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const RPM: f64 = std::f64::consts::PI / 30.0;

    fn tc() -> TorqueConverter {
        let sr = vec![0.0, 0.5, 0.8, 0.9, 0.95];
        // K in rad/s per √(N·m): 130 rpm/√Nm at stall rising towards coupling.
        let k = Table1::new(
            sr.clone(),
            vec![130.0 * RPM, 140.0 * RPM, 170.0 * RPM, 230.0 * RPM, 400.0 * RPM],
        )
        .unwrap();
        let tr = Table1::new(sr, vec![2.2, 1.5, 1.05, 1.0, 1.0]).unwrap();
        TorqueConverter::new(k, tr, 2, 1000.0 * RPM).unwrap()
    }

    fn box6() -> Gearbox {
        Gearbox {
            kind: GearboxKind::Automatic,
            ratios: vec![4.0, 2.5, 1.6, 1.2, 1.0, 0.8],
            efficiency: vec![0.96; 6],
            spin: None,
            final_ratio: 3.5,
            final_eff: 0.98,
            shift_time_s: 0.5,
            shift_torque_factor: 0.0,
            use_cycle_gears: true,
            rule: Some(ShiftRule {
                up: Table1::new(vec![0.0, 1.0], vec![1800.0 * RPM, 4000.0 * RPM]).unwrap(),
                down: Table1::new(vec![0.0, 1.0], vec![1100.0 * RPM, 2200.0 * RPM]).unwrap(),
                min_time_in_gear_s: 1.0,
            }),
            tc: None,
            max_input_radps: 5000.0 * RPM,
            shaft_torque_max_nm: f64::INFINITY,
        }
    }

    #[test]
    fn torque_converter_multiplies_torque_at_stall() {
        let c = tc();
        let p = c.solve(0.0, 200.0);
        assert!((p.turbine_nm - 2.2 * 200.0).abs() < 1e-9);
        // Stall speed = K(0)·√T.
        assert!((p.pump_radps - 130.0 * RPM * 200f64.sqrt()).abs() < 1e-9);
    }

    #[test]
    fn torque_converter_solution_is_consistent() {
        let c = tc();
        for (wt, tp) in [(50.0, 100.0), (150.0, 60.0), (200.0, 300.0)] {
            let p = c.solve(wt, tp);
            let back = c.pump_torque_nm(p.pump_radps, wt);
            assert!((back / tp - 1.0).abs() < 2e-2, "{wt} {tp}: {back}");
            // Efficiency SR·TR < 1: the converter only dissipates.
            assert!(p.turbine_nm * wt <= tp * p.pump_radps + 1e-9);
        }
    }

    #[test]
    fn efficiency_applies_in_both_directions() {
        let g = box6();
        let out = g.to_wheel(3, 100.0);
        assert!((out - 100.0 * 1.6 * 3.5 * 0.96 * 0.98).abs() < 1e-9);
        let back = g.to_wheel(3, -100.0);
        assert!((back + 100.0 * 1.6 * 3.5 / (0.96 * 0.98)).abs() < 1e-9);
        assert_eq!(g.to_wheel(0, 100.0), 0.0);
    }

    #[test]
    fn spin_loss_is_lost_at_any_load_and_fades_at_rest() {
        let mut g = box6();
        g.spin = Some(SpinLoss {
            torque_nm: 2.0,
            nm_per_radps: 0.01,
        });
        let w = 157.0; // 1500 rpm
        let spin = 2.0 + 0.01 * w;
        let (i, eta) = (1.6 * 3.5, 0.96 * 0.98);
        // Traction: the drag comes off the input torque before the gears.
        assert!((g.to_wheel_at(3, 100.0, w) - (100.0 - spin) * i * eta).abs() < 1e-9);
        // No input torque: the wheels drive the drag (coasting loses it too).
        assert!((g.to_wheel_at(3, 0.0, w) + spin * i / eta).abs() < 1e-9);
        // Loss ≥ 0 both ways: input power ≥ wheel power (wheel speed w / i).
        for t_in in [-200.0, -10.0, 0.0, 1.0, spin, 50.0, 300.0] {
            let p_loss = t_in * w - g.to_wheel_at(3, t_in, w) * w / i;
            assert!(p_loss >= 0.0, "loss {p_loss} W at {t_in} N·m");
        }
        // At rest and in neutral nothing is lost.
        assert_eq!(g.to_wheel_at(3, 0.0, 0.0), 0.0);
        assert_eq!(g.spin_torque_nm(0, w), 0.0);
        assert!(g.spin_torque_nm(3, 0.5 * SPIN_FADE_RADPS) < 0.51 * spin);
    }

    #[test]
    fn prescribed_gear_wins_and_starts_a_shift() {
        let g = box6();
        let mut st = GearboxState::default();
        g.select(&mut st, 30.0, 10.0, 0.3, 0.0, false, 2, 0.1);
        assert_eq!(st.gear, 2);
        assert_eq!(st.shift_left_s, 0.5);
        // Manual: no torque for the whole shift, time-weighted at a long step.
        assert_eq!(g.take_shift_factor(&mut st, 0.1), 0.0);
        let mut st2 = GearboxState {
            shift_left_s: 0.5,
            ..st
        };
        assert_eq!(g.take_shift_factor(&mut st2, 1.0), 0.5);
        assert_eq!(st2.shift_left_s, 0.0);
    }

    #[test]
    fn shift_rule_up_and_down() {
        let mut g = box6();
        g.use_cycle_gears = false;
        let mut st = GearboxState::default();
        // 3000 rpm input in first at light pedal → upshift.
        let w_wheel = 3000.0 * RPM / (4.0 * 3.5);
        g.select(&mut st, w_wheel, 5.0, 0.2, 0.0, false, 0, 2.0);
        g.select(&mut st, w_wheel, 5.0, 0.2, 0.0, false, 0, 2.0);
        assert_eq!(st.gear, 2);
        // Very low speed in 6th → back down, several gears on kick-down.
        st.gear = 6;
        st.time_in_gear_s = 5.0;
        st.shift_left_s = 0.0;
        let w_wheel = 900.0 * RPM / (0.8 * 3.5);
        g.select(&mut st, w_wheel, 10.0, 1.0, 0.0, true, 0, 0.1);
        assert!(st.gear <= 4, "{}", st.gear);
    }

    #[test]
    fn lockup_with_hysteresis() {
        let mut g = box6();
        g.tc = Some(tc());
        g.use_cycle_gears = true;
        let mut st = GearboxState::default();
        let w_wheel = 1200.0 * RPM / (2.5 * 3.5);
        g.select(&mut st, w_wheel, 10.0, 0.2, 0.0, false, 2, 0.1);
        assert!(st.locked);
        let w_wheel = 950.0 * RPM / (2.5 * 3.5);
        g.select(&mut st, w_wheel, 10.0, 0.2, 0.0, false, 2, 0.1);
        assert!(st.locked);
        let w_wheel = 800.0 * RPM / (2.5 * 3.5);
        g.select(&mut st, w_wheel, 10.0, 0.2, 0.0, false, 2, 0.1);
        assert!(!st.locked);
    }
}
