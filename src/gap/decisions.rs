//! The decision channel of `where`: where the replayed strategy runs the
//! engine when the car does not, or the reverse. The car's engine state is
//! its logged engine speed above half the idle speed (as `emsc identify`
//! reads it); the bins are those of the residual shares.

use super::columns::Channel;
use super::import::Run;
use super::r#where::bins;
use super::replay::Sim;
use std::collections::BTreeMap;

/// One bin of one dimension.
#[derive(Clone, Debug, serde::Serialize, schemars::JsonSchema)]
pub struct DecisionShare {
    pub dimension: String,
    pub bin: String,
    /// Share of all disagreeing time that falls in this bin (bins add to 1).
    pub share_of_disagreement: f64,
    /// Share of the bin's own time the two disagree.
    pub disagreement_rate: f64,
    /// Share of all the time.
    pub share_of_time: f64,
    /// Engine-on time of the car minus the model's in the bin, s.
    pub car_minus_model_on_s: f64,
}

/// The whole decision comparison over the target runs.
#[derive(Clone, Debug, serde::Serialize, schemars::JsonSchema)]
pub struct Decisions {
    /// Share of the time the engine runs: car, model.
    pub car_on_share: f64,
    pub model_on_share: f64,
    /// Share of the time the two disagree.
    pub disagreement: f64,
    /// Engine starts: car, model.
    pub car_starts: usize,
    pub model_starts: usize,
    /// Median |time| from a car start to the nearest model start within ±10 s, s.
    pub start_offset_median_s: Option<f64>,
    pub shares: Vec<DecisionShare>,
}

fn starts(on: &[bool]) -> Vec<usize> {
    (1..on.len()).filter(|&k| on[k] && !on[k - 1]).collect()
}

/// Compare the engine state of `sims` with the car's; `None` without an
/// engine, or when no run logs its engine speed.
pub fn compare(runs: &[Run], sims: &[Sim], idle_radps: Option<f64>) -> Option<Decisions> {
    let idle = idle_radps?;
    let mut acc: BTreeMap<(&'static str, String), (f64, f64, f64)> = BTreeMap::new();
    let (mut total, mut dis, mut car_on, mut model_on) = (0.0, 0.0, 0.0, 0.0);
    let (mut car_starts, mut model_starts) = (0, 0);
    let mut offsets = Vec::new();
    let mut any = false;
    for (run, sim) in runs.iter().zip(sims) {
        let Some(w) = run.get(Channel::EngineSpeed) else {
            continue;
        };
        any = true;
        let dt = run.dt_s;
        let n = run.n.min(sim.engine_on.len()).min(w.len());
        let car: Vec<bool> = w[..n].iter().map(|&x| x > 0.5 * idle).collect();
        let model: Vec<bool> = sim.engine_on[..n].iter().map(|&x| x > 0.5).collect();
        for k in 0..n {
            let d = car[k] != model[k];
            let signed = (car[k] as i32 - model[k] as i32) as f64 * dt;
            total += dt;
            dis += d as u8 as f64 * dt;
            car_on += car[k] as u8 as f64 * dt;
            model_on += model[k] as u8 as f64 * dt;
            for (dim, bin) in bins(run, sim, k) {
                let a = acc.entry((dim, bin)).or_default();
                a.0 += d as u8 as f64 * dt;
                a.1 += dt;
                a.2 += signed;
            }
        }
        let (cs, ms) = (starts(&car), starts(&model));
        car_starts += cs.len();
        model_starts += ms.len();
        let win = (10.0 / dt).round() as isize;
        for &k in &cs {
            if let Some(e) = ms
                .iter()
                .map(|&j| j as isize - k as isize)
                .filter(|e| e.abs() <= win)
                .min_by_key(|e| e.abs())
            {
                offsets.push(e.unsigned_abs() as f64 * dt);
            }
        }
    }
    if !any || total <= 0.0 {
        return None;
    }
    offsets.sort_by(f64::total_cmp);
    let shares = acc
        .into_iter()
        .map(|((dim, bin), (d, t, s))| DecisionShare {
            dimension: dim.to_string(),
            bin,
            share_of_disagreement: if dis > 0.0 { d / dis } else { 0.0 },
            disagreement_rate: if t > 0.0 { d / t } else { 0.0 },
            share_of_time: t / total,
            car_minus_model_on_s: s,
        })
        .collect();
    Some(Decisions {
        car_on_share: car_on / total,
        model_on_share: model_on / total,
        disagreement: dis / total,
        car_starts,
        model_starts,
        start_offset_median_s: (!offsets.is_empty()).then(|| offsets[offsets.len() / 2]),
        shares,
    })
}
