//! `signal_delay`: the logged powertrain channels lag the model by τ
//! (sensor filtering, logger latency). Signature: the change of the
//! simulated channels when delayed, visible only at the sample scale. A
//! delay of several steps is far from linear in τ (the tangent −τ·ds/dt
//! underrates it badly where the signal jumps), so the signature is the
//! secant (delayed(s, τ₀) − s)/τ₀ at a fixed τ₀ = 1 s (the tangent when the
//! step is longer than 2 s); the fit scales it and the closed-loop
//! refinement corrects what the secant misses. τ₀ is fixed, not searched on
//! the run: a best delay found on the whole run would shape the regressor
//! with the blocks (or the run) it is judged on.
use super::EffectId;
use super::*;
use crate::gap::replay::delayed;

/// The delay the signature's secant is taken at, s.
const SECANT_S: f64 = 1.0;

pub struct SignalDelay;

fn derivative(x: &[f64], dt: f64) -> Vec<f64> {
    let n = x.len();
    (0..n)
        .map(|k| (x[(k + 1).min(n - 1)] - x[k.saturating_sub(1)]) / (2.0 * dt))
        .collect()
}

impl Effect for SignalDelay {
    fn id(&self) -> EffectId {
        EffectId::SignalDelay
    }
    fn energy_neutral(&self) -> bool {
        true
    }
    fn moves_voltage(&self) -> bool {
        false
    }
    fn scope(&self) -> Scope {
        Scope::Global
    }
    fn params(&self) -> &'static [&'static str] {
        &["delay_s"]
    }
    fn available(&self, run: &Run, sim: &Sim) -> bool {
        has_battery(run, sim) || has_fuel(run, sim)
    }
    fn signature(&self, cx: &Ctx<'_>) -> Signature {
        let dt = cx.run.dt_s;
        let chans = [Channel::BatteryPower, Channel::FuelRate];
        let tau = SECANT_S;
        let mut out = Vec::new();
        for c in chans {
            if let Some(x) = cx.sim.ch.get(&c) {
                let col = if tau.abs() >= 0.5 * dt {
                    delayed(x, tau / dt).iter().zip(x).map(|(d, s)| (d - s) / tau).collect()
                } else {
                    derivative(x, dt).iter().map(|d| -d).collect()
                };
                out.push((c, vec![col]));
            }
        }
        out
    }
    fn apply(&self, p: &[f64], _run: &Run, fx: &mut RunEffects) {
        fx.delay_s += p[0];
    }
    fn value(&self, p: &[f64], _run: &Run, _sim: &Sim) -> f64 {
        p[0]
    }
    fn value_unit(&self) -> &'static str {
        "s"
    }
    fn window_s(&self) -> f64 {
        0.0
    }
    fn bounds(&self) -> Vec<(f64, f64)> {
        vec![(-10.0, 10.0)]
    }
    /// A logger's latency: at most 3 s either way.
    fn base_bounds(&self) -> Vec<(f64, f64)> {
        vec![(-3.0, 3.0)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The signature reads the simulated channels only: two runs that differ
    /// in everything measured give the same signature (a leak guard: a
    /// signature searched on the measured residual would differ).
    #[test]
    fn the_signature_does_not_read_the_measured_data() {
        let n: usize = 400;
        let sim_p: Vec<f64> = (0..n).map(|k| ((k as f64) * 0.05).sin() * 20e3).collect();
        let mut sim = Sim::default();
        sim.ch.insert(Channel::BatteryPower, sim_p.clone());
        let run = |lag: usize| {
            let mut ch = std::collections::BTreeMap::new();
            let m: Vec<f64> = (0..n).map(|k| sim_p[k.saturating_sub(lag)] * 1.1).collect();
            ch.insert(Channel::BatteryPower, m);
            Run {
                name: format!("lag{lag}"),
                dt_s: 0.5,
                n,
                channels: ch,
                offset_s: 0.0,
                key_off: vec![],
                blocks: vec![],
                coarse: vec![],
                warnings: vec![],
            }
        };
        let (a, b) = (run(0), run(6));
        let cx = |r| Ctx {
            run: r,
            sim: &sim,
            bp_pos: 1.0,
            bp_neg: 1.0,
            fuel_pos: 0.0,
        };
        let (sa, sb) = (SignalDelay.signature(&cx(&a)), SignalDelay.signature(&cx(&b)));
        assert_eq!(sa, sb);
        assert!(!sa.is_empty());
    }
}
