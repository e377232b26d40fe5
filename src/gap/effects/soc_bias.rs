//! `soc_bias`: the logged SOC differs from the true SOC by a constant (per
//! run). The model then starts at the wrong state; signature: a voltage
//! offset ∝ dOCV/dSOC.
use super::EffectId;
use super::*;

pub struct SocBias;

impl Effect for SocBias {
    fn id(&self) -> EffectId {
        EffectId::SocBias
    }
    fn energy_neutral(&self) -> bool {
        true
    }
    fn scope(&self) -> Scope {
        Scope::PerRun
    }
    fn params(&self) -> &'static [&'static str] {
        &["soc_bias_frac"]
    }
    fn available(&self, run: &Run, sim: &Sim) -> bool {
        run.has(Channel::Soc) && run.has(Channel::BatteryVoltage) && sim.ch.contains_key(&Channel::BatteryVoltage)
    }
    fn signature(&self, cx: &Ctx<'_>) -> Signature {
        // The model starts at measured − bias: its OCV drops by dOCV/dSOC · bias.
        vec![(
            Channel::BatteryVoltage,
            vec![cx.sim.docv_dsoc.iter().map(|d| -d).collect()],
        )]
    }
    fn apply(&self, p: &[f64], _run: &Run, fx: &mut RunEffects) {
        fx.soc_bias += p[0];
    }
    fn value(&self, p: &[f64], _run: &Run, _sim: &Sim) -> f64 {
        p[0] * 100.0
    }
    fn value_unit(&self) -> &'static str {
        "% SOC"
    }
    fn bounds(&self) -> Vec<(f64, f64)> {
        vec![(-0.3, 0.3)]
    }
    /// An OCV calibration off by at most 10 % SOC.
    fn base_bounds(&self) -> Vec<(f64, f64)> {
        vec![(-0.1, 0.1)]
    }
}
