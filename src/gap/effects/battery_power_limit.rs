//! `battery_power_limit`: the pack gives and takes less power than the
//! vehicle file allows, as when a battery ECU derates it (a failing block, a
//! cold or hot pack, a fault's limp mode). Parameters: the shares of the
//! discharge and the charge limit's bound (`Battery::power_limit_bounds`)
//! the derate takes away, per run; its value is the limit itself (Wout, and
//! Win as a magnitude), kW.
//!
//! Clipping is not linear in the limit, its tangent is zero wherever the
//! model never reaches its limit (a nominal replay of a derated run reaches
//! it nowhere), and the strategy reacts to a lower limit (a power split keeps
//! its engine running). So:
//! - the selection's signature is closed-loop ([`Effect::probe_steps`]): the
//!   change of the compared channels when the run is replayed with the limit
//!   at a fixed share of it ([`SECANT_SHARE`]), the model's response only;
//! - the refinement is a search over a fixed grid of limits with closed-loop
//!   re-runs ([`Effect::grid`]), the response having steps where decisions flip;
//! - [`Effect::signature`] is the open-loop secant to that same share (the
//!   battery power beyond the reference limit taken off or given back, the
//!   engine's fuel following in traction), for the fits that have no replay
//!   at hand (the strategy pairing).
//!
//! The share is fixed, not searched on the run: a limit found on the whole
//! run would shape the regressor with the blocks it is judged on.
use super::EffectId;
use super::*;

/// The reference limit of the secant as a share of the replay's limit.
const SECANT_SHARE: f64 = 0.1;

/// The cuts stop short of the bound: a pack with no power left is not a derate.
const MAX_CUT: f64 = 0.98;

pub struct BatteryPowerLimit;

/// The replay's discharge and charge limits (W), after the cuts it ran with.
fn limits(sim: &Sim) -> (f64, f64) {
    let (d, c) = sim.battery_limit_bounds_w;
    (
        d * (1.0 - sim.effects.battery_dis_cut),
        c * (1.0 - sim.effects.battery_chg_cut),
    )
}

impl Effect for BatteryPowerLimit {
    fn id(&self) -> EffectId {
        EffectId::BatteryPowerLimit
    }
    fn scope(&self) -> Scope {
        Scope::PerRun
    }
    fn params(&self) -> &'static [&'static str] {
        &["discharge_cut", "charge_cut"]
    }
    /// Hybrids only: their derate shows in what the engine then does. A
    /// battery-electric car's shows as clipped regeneration (or a trace it
    /// cannot follow), which over these windows a per-run charge limit
    /// explains as well as the global `regen_limit` (tried: on the synthetic
    /// BEV with 40 % less regen it took the place of `regen_limit`).
    fn available(&self, run: &Run, sim: &Sim) -> bool {
        let (d, c) = sim.battery_limit_bounds_w;
        has_battery(run, sim)
            && sim.engine_on.iter().any(|x| *x > 0.5)
            && d.is_finite()
            && c.is_finite()
            && d > 0.0
            && c > 0.0
    }
    fn signature(&self, cx: &Ctx<'_>) -> Signature {
        let s = cx.sim;
        let Some(p) = s.ch.get(&Channel::BatteryPower) else {
            return Vec::new();
        };
        let (bd, bc) = s.battery_limit_bounds_w;
        let (ld, lc) = limits(s);
        let (rd, rc) = (SECANT_SHARE * ld, SECANT_SHARE * lc);
        // Battery power change per unit share of the bound cut.
        let dis: Vec<f64> = p
            .iter()
            .map(|&x| if x > rd { (rd - x.min(ld)) / (ld - rd) * bd } else { 0.0 })
            .collect();
        let chg: Vec<f64> = p
            .iter()
            .map(|&x| {
                if x < -rc {
                    (-rc - x.max(-lc)) / (lc - rc) * bc
                } else {
                    0.0
                }
            })
            .collect();
        let mut out = Vec::new();
        if s.ch.contains_key(&Channel::FuelRate) && cx.bp_pos > 0.0 {
            // What the battery no longer gives in traction the engine gives.
            let g = cx.fuel_pos / cx.bp_pos;
            let fuel = |col: &[f64]| -> Vec<f64> {
                col.iter()
                    .zip(&s.wheel_w)
                    .map(|(d, w)| if *w >= 0.0 { -d * g } else { 0.0 })
                    .collect()
            };
            out.push((Channel::FuelRate, vec![fuel(&dis), fuel(&chg)]));
        }
        out.push((Channel::BatteryPower, vec![dis, chg]));
        out
    }
    fn apply(&self, p: &[f64], _run: &Run, fx: &mut RunEffects) {
        fx.plant.battery_dis_cut += p[0];
        fx.plant.battery_chg_cut += p[1];
    }
    /// The discharge limit (Wout), kW.
    fn value(&self, p: &[f64], _run: &Run, sim: &Sim) -> f64 {
        sim.battery_limit_bounds_w.0 * (1.0 - p[0]) / 1000.0
    }
    fn value_unit(&self) -> &'static str {
        "kW"
    }
    /// The charge limit (Win, as a magnitude), kW.
    fn more_values(&self, p: &[f64], _run: &Run, sim: &Sim) -> Vec<(&'static str, f64)> {
        vec![("charge_limit_kw", sim.battery_limit_bounds_w.1 * (1.0 - p[1]) / 1000.0)]
    }
    /// From the vehicle's limits, the step to the secant's deep derate;
    /// from a derate already fitted, a local step of a fifth of the limit
    /// left (towards a looser limit where a tighter one would leave the bounds).
    fn probe_steps(&self, sim: &Sim) -> Option<Vec<f64>> {
        let fx = &sim.effects;
        let step = |c: f64| {
            if c <= 0.0 {
                1.0 - SECANT_SHARE
            } else {
                let h = 0.2 * (1.0 - c);
                if c + h <= MAX_CUT {
                    h
                } else {
                    -h
                }
            }
        };
        Some(vec![step(fx.battery_dis_cut), step(fx.battery_chg_cut)])
    }
    /// Limits from the bound down to 2 % of it, a factor of about 1.4
    /// apart (the search then refines between the best and its neighbours).
    fn grid(&self) -> Option<Vec<Vec<f64>>> {
        let left = [1.0, 0.7, 0.5, 0.35, 0.25, 0.18, 0.13, 0.09, 0.065, 0.045, 0.03, 0.02];
        let cuts: Vec<f64> = left.iter().map(|s| 1.0 - s).collect();
        Some(vec![cuts.clone(), cuts])
    }
    /// A derate lowers the limits, and never to nothing.
    fn bounds(&self) -> Vec<(f64, f64)> {
        vec![(0.0, MAX_CUT), (0.0, MAX_CUT)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sim(p: Vec<f64>) -> Sim {
        let mut s = Sim {
            wheel_w: p.clone(),
            battery_limit_bounds_w: (20e3, 30e3),
            ..Default::default()
        };
        s.ch.insert(Channel::BatteryPower, p);
        s
    }

    /// Only power beyond a tenth of the limits moves; a cut moves a peak at
    /// the limit by as much as the limit; discharge is taken off, charge
    /// given back.
    #[test]
    fn the_secant_clips_beyond_a_tenth_of_the_limits() {
        let s = sim(vec![1e3, 11e3, 20e3, -2e3, -15e3, -30e3]);
        let run = Run {
            name: "r".into(),
            dt_s: 1.0,
            n: 6,
            channels: Default::default(),
            offset_s: 0.0,
            key_off: vec![],
            blocks: vec![],
            coarse: vec![],
            warnings: vec![],
        };
        let cx = Ctx {
            run: &run,
            sim: &s,
            bp_pos: 1.0,
            bp_neg: 1.0,
            fuel_pos: 0.0,
        };
        let sig = BatteryPowerLimit.signature(&cx);
        let (c, cols) = &sig[0];
        assert_eq!(*c, Channel::BatteryPower);
        // Per unit share of the 20 kW / 30 kW bounds; references 2 kW / 3 kW.
        let close = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-6);
        assert!(close(&cols[0], &[0.0, -10e3, -20e3, 0.0, 0.0, 0.0]), "{:?}", cols[0]);
        assert!(
            close(&cols[1], &[0.0, 0.0, 0.0, 0.0, 12e3 * 30.0 / 27.0, 30e3]),
            "{:?}",
            cols[1]
        );
    }
}
