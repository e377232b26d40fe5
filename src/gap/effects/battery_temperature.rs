//! `battery_temperature`: pack resistance rising below 25 °C,
//! R × (1 + k·max(0, 25 °C − T)). Signature: a voltage drop ∝ I·R that
//! grows as the pack is colder (the loss ∝ I²·R).
use super::EffectId;
use super::*;

pub struct BatteryTemperature;

impl Effect for BatteryTemperature {
    fn id(&self) -> EffectId {
        EffectId::BatteryTemperature
    }
    fn energy_neutral(&self) -> bool {
        true
    }
    fn scope(&self) -> Scope {
        Scope::Global
    }
    fn params(&self) -> &'static [&'static str] {
        &["r_rise_per_k"]
    }
    fn available(&self, run: &Run, sim: &Sim) -> bool {
        run.has(Channel::BatteryVoltage) && sim.ch.contains_key(&Channel::BatteryVoltage)
    }
    fn signature(&self, cx: &Ctx<'_>) -> Signature {
        let s = cx.sim;
        let i = &s.ch[&Channel::BatteryCurrent];
        let col = (0..s.v.len())
            .map(|k| -i[k] * s.r_ohm[k] * (25.0 - s.battery_temp_c[k]).max(0.0))
            .collect();
        vec![(Channel::BatteryVoltage, vec![col])]
    }
    fn apply(&self, p: &[f64], _run: &Run, fx: &mut RunEffects) {
        fx.plant.battery_r_per_k += p[0];
        fx.plant.battery_r_ref_c = 25.0;
    }
    fn value(&self, p: &[f64], _run: &Run, sim: &Sim) -> f64 {
        // Mean resistance factor over the run.
        1.0 + p[0]
            * mean(
                &sim.battery_temp_c
                    .iter()
                    .map(|t| (25.0 - t).max(0.0))
                    .collect::<Vec<_>>(),
            )
    }
    fn value_unit(&self) -> &'static str {
        "x R"
    }
    fn bounds(&self) -> Vec<(f64, f64)> {
        vec![(-0.02, 0.5)]
    }
}
