//! The forecast for unseen runs: each `--holdout` run replayed with nothing
//! of itself used. Global effects keep the values the target runs gave;
//! each per-run effect is predicted from the run's covariates (ambient
//! temperature, mean speed, duration, coolant temperature at the start)
//! through a one-covariate line fitted on the target runs' own values.
//! Compare the cross-fitted holdout figure, whose per-run values are fitted
//! on the holdout run's own alternate blocks.

use super::effects::Scope;
use super::refine::{Fitting, Thetas};
use super::replay::{RunEffects, Sim};
use super::replay_all;
use crate::measured::columns::Channel;
use crate::measured::import::Run;
use serde::Serialize;

/// Fewest target runs a slope is fitted on; with fewer the mean is used.
const MIN_RUNS_FOR_SLOPE: usize = 4;
/// Weakest correlation worth a slope; below it the mean is used.
const MIN_ABS_R: f64 = 0.3;

/// What a per-run value is predicted from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Covariate {
    AmbientTemp,
    MeanSpeed,
    Duration,
    StartCoolantTemp,
}

impl Covariate {
    const ALL: [Covariate; 4] = [
        Covariate::AmbientTemp,
        Covariate::MeanSpeed,
        Covariate::Duration,
        Covariate::StartCoolantTemp,
    ];

    /// The covariate of a run in its display unit, if the run has it.
    fn of(self, r: &Run) -> Option<f64> {
        let x = match self {
            Covariate::AmbientTemp => r.mean(Channel::AmbientTemp),
            Covariate::MeanSpeed => r.mean(Channel::Speed) * 3.6,
            Covariate::Duration => r.get(Channel::Speed).map(|v| v.len() as f64 * r.dt_s / 60.0)?,
            Covariate::StartCoolantTemp => *r.get(Channel::CoolantTemp)?.first()?,
        };
        x.is_finite().then_some(x)
    }

    fn describe(self) -> (&'static str, &'static str) {
        match self {
            Covariate::AmbientTemp => ("mean ambient temperature", "°C"),
            Covariate::MeanSpeed => ("mean speed", "km/h"),
            Covariate::Duration => ("duration", "min"),
            Covariate::StartCoolantTemp => ("coolant temperature at the start", "°C"),
        }
    }
}

/// How one per-run parameter is predicted: `value = mean + slope · (x − x_mean)`.
#[derive(Clone, Debug, Serialize, schemars::JsonSchema)]
pub struct Relation {
    pub effect: String,
    pub param: String,
    /// `None`: no covariate explains it well enough, the target runs' mean is used.
    pub covariate: Option<Covariate>,
    pub mean: f64,
    pub slope: f64,
    pub x_mean: f64,
    /// Correlation of the value with the covariate over the target runs.
    pub r: f64,
    /// Target runs the line is fitted on.
    pub runs: usize,
    /// Every covariate tried, with its correlation over the target runs.
    pub candidates: Vec<(Covariate, f64)>,
    /// The relation in words, e.g. `aux_load p_w ≈ 412 − 21 per °C of mean ambient temperature from 14.2 °C (r = −0.71 over 42 runs)`.
    pub text: String,
}

impl Relation {
    fn predict(&self, x: Option<f64>) -> f64 {
        match (self.covariate, x) {
            (Some(_), Some(x)) => self.mean + self.slope * (x - self.x_mean),
            _ => self.mean,
        }
    }
}

/// The forecast replays of the holdout runs and the relations used.
pub(super) struct Forecast {
    pub sims: Vec<Sim>,
    pub relations: Vec<Relation>,
}

/// Least-squares line of `y` over `x`: (slope, r).
fn line(x: &[f64], y: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx).powi(2)).sum();
    let syy: f64 = y.iter().map(|b| (b - my).powi(2)).sum();
    if sxx <= 0.0 || syy <= 0.0 {
        return (0.0, 0.0);
    }
    (sxy / sxx, sxy / (sxx * syy).sqrt())
}

/// The relation of one parameter's per-run values over the target runs.
fn relation(effect: &str, param: &str, target: &[Run], holdout: &[Run], y: &[f64]) -> Relation {
    let n = y.len();
    let mean = y.iter().sum::<f64>() / n.max(1) as f64;
    let mut best: Option<(Covariate, f64, f64, f64)> = None;
    let mut candidates = Vec::new();
    if n >= MIN_RUNS_FOR_SLOPE {
        for c in Covariate::ALL {
            // Usable only when every target and holdout run has it.
            let xs: Option<Vec<f64>> = target.iter().map(|r| c.of(r)).collect();
            let (Some(xs), true) = (xs, holdout.iter().all(|r| c.of(r).is_some())) else {
                continue;
            };
            let (slope, r) = line(&xs, y);
            candidates.push((c, r));
            let x_mean = xs.iter().sum::<f64>() / n as f64;
            if r.abs() >= MIN_ABS_R && best.is_none_or(|b| r.abs() > b.2.abs()) {
                best = Some((c, slope, r, x_mean));
            }
        }
    }
    match best {
        Some((c, slope, r, x_mean)) => {
            let (name, unit) = c.describe();
            Relation {
                effect: effect.into(),
                param: param.into(),
                covariate: Some(c),
                mean,
                slope,
                x_mean,
                r,
                runs: n,
                candidates,
                text: format!(
                    "{effect} {param} ≈ {} {} {} per {unit} of {name} from {x_mean:.1} {unit} (r = {r:.2} over {n} runs)",
                    num(mean),
                    if slope < 0.0 { "−" } else { "+" },
                    num(slope.abs())
                ),
            }
        }
        None => Relation {
            effect: effect.into(),
            param: param.into(),
            covariate: None,
            mean,
            slope: 0.0,
            x_mean: 0.0,
            r: 0.0,
            runs: n,
            candidates,
            text: format!(
                "{effect} {param} ≈ {} (the mean of {n} target runs; no covariate explains it with |r| ≥ {MIN_ABS_R}{})",
                num(mean),
                if n < MIN_RUNS_FOR_SLOPE {
                    format!(", and fewer than {MIN_RUNS_FOR_SLOPE} runs")
                } else {
                    String::new()
                }
            ),
        },
    }
}

fn num(x: f64) -> String {
    if x != 0.0 && !(0.01..1e5).contains(&x.abs()) {
        format!("{x:.3e}")
    } else {
        format!("{x:.3}")
    }
}

/// Replay every holdout run with the chosen effects predicted for it.
pub(super) fn forecast(
    fit: &Fitting<'_>,
    th_t: &Thetas,
    fx_h: &[RunEffects],
) -> Result<Option<Forecast>, super::GapError> {
    let (inp, cat) = (fit.inp, fit.cat);
    if inp.holdout.is_empty() || fit.chosen.is_empty() {
        return Ok(None);
    }
    let mut relations = Vec::new();
    // Per chosen effect: the prediction for each holdout run.
    let mut per_effect: Vec<Vec<Vec<f64>>> = Vec::new();
    for (i, &j) in fit.chosen.iter().enumerate() {
        let e = cat[j].as_ref();
        let predicted = match e.scope() {
            Scope::Global => vec![th_t.all[i].clone(); inp.holdout.len()],
            Scope::PerRun => {
                let bounds = e.bounds();
                let rels: Vec<Relation> = (0..e.params().len())
                    .map(|p| {
                        let y: Vec<f64> = th_t.ins[i].iter().map(|t| t[p]).collect();
                        relation(e.name(), e.params()[p], &inp.target, &inp.holdout, &y)
                    })
                    .collect();
                let out = inp
                    .holdout
                    .iter()
                    .map(|h| {
                        rels.iter()
                            .enumerate()
                            .map(|(p, rel)| {
                                let (lo, hi) = bounds[p];
                                rel.predict(rel.covariate.and_then(|c| c.of(h))).clamp(lo, hi)
                            })
                            .collect()
                    })
                    .collect();
                relations.extend(rels);
                out
            }
        };
        per_effect.push(predicted);
    }
    let fx: Vec<RunEffects> = (0..inp.holdout.len())
        .map(|h| {
            let mut f = fx_h[h].clone();
            for (i, &j) in fit.chosen.iter().enumerate() {
                cat[j].apply(&per_effect[i][h], &inp.holdout[h], &mut f);
            }
            f
        })
        .collect();
    let sims = replay_all(inp, &inp.holdout, &fx)?;
    Ok(Some(Forecast { sims, relations }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_line_through_points_has_their_slope_and_r_one() {
        let (s, r) = line(&[0.0, 1.0, 2.0, 3.0], &[1.0, 3.0, 5.0, 7.0]);
        assert!((s - 2.0).abs() < 1e-12 && (r - 1.0).abs() < 1e-12);
        let (s, r) = line(&[1.0, 1.0], &[1.0, 2.0]);
        assert_eq!((s, r), (0.0, 0.0));
    }
}
