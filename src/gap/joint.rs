//! How the `strategy` effect is scored: alone and paired with one physical
//! effect, on the selection's own measure (the weighted sum of squares of
//! window means of every fitted channel: energy, and battery power, voltage
//! and SOC at a quarter weight; `select.rs`), so that its score and the
//! physical effects' scores are comparable.
//!
//! Why pairs: a strategy replica can be wrong in a way that hides a
//! physical effect. A cold-start rule that runs the engine more than the
//! car does burns the fuel a hot-only engine model lacks; correcting either
//! alone widens the gap, only both together close it. The greedy selection
//! judges one effect at a time, so it cannot see that.
//!
//! Two folds, by block parity p: the strategy identified on the parity-p
//! blocks replays the whole run; a paired physical effect is fitted (the
//! selection's weighted least squares on its signature) on the parity-p
//! windows of that replay's residual; both are judged on the other parity's
//! windows. Nothing of a judged window enters either fit.

use super::columns::Channel;
use super::effects::{Effect, Scope};
use super::fit::{solve, stats, stats_sum, RunState, Sig, BLOCK_S};
use super::import::Run;
use super::replay::Sim;
use super::select::{effective_params, window_steps};
use super::signatures::states_and_signatures;
use super::GapError;
use nalgebra::DVector;
use std::collections::BTreeMap;

/// The strategy with one physical effect.
#[derive(Clone, Debug, serde::Serialize, schemars::JsonSchema)]
pub struct JointEffect {
    /// The physical effect.
    pub effect: String,
    /// Share of the held-out residual the pair removes (the selection's measure).
    pub gain: f64,
    /// Gain less the penalty for the strategy's identified values and the
    /// effect's parameters.
    pub score: f64,
    /// The effect's parameters, fitted with the strategy of the even blocks
    /// and with that of the odd ones (a per-run effect: the mean over runs).
    pub params: Vec<String>,
    pub fitted_even: Vec<f64>,
    pub fitted_odd: Vec<f64>,
    /// Mean |relative energy error| of the target runs, each block judged by
    /// the fold that held it out (the effect linearised around the replay).
    pub gap_after: f64,
}

/// The replays the scoring compares, all of the target runs.
pub(super) struct Replays<'a> {
    /// With the strategy as written (the base model).
    pub base: &'a [Sim],
    /// Each block by the strategy identified on the other parity's blocks.
    pub spliced: &'a [Sim],
    /// `fold[p]`: the whole run with the strategy identified on parity p.
    pub fold: [&'a [Sim]; 2],
}

/// The strategy's score, alone and in pairs.
pub(super) struct Scored {
    /// Share of the held-out residual the strategy alone removes.
    pub gain: f64,
    /// Pairs, best score first.
    pub pairs: Vec<JointEffect>,
}

/// Weighted SSE of the window means of run `rs`'s residual (windows of `l`
/// steps; only those of block parity `parity`, or all): the selection's
/// held-out sum of squares with nothing fitted.
fn window_sse(rs: &RunState, l: usize, parity: Option<usize>) -> f64 {
    let nothing: Sig = vec![Vec::new(); rs.e_ho.len()];
    let [even, odd] = stats(rs, &nothing, 0, l);
    match parity {
        Some(0) => even.c_ho,
        Some(_) => odd.c_ho,
        None => even.c_ho + odd.c_ho,
    }
}

fn steps(s: f64, dt: f64) -> usize {
    ((s / dt).round() as usize).max(1)
}

/// Score the strategy alone and with every allowed physical effect.
#[allow(clippy::too_many_arguments)]
pub(super) fn evaluate(
    target: &[Run],
    replays: &Replays<'_>,
    cat: &[Box<dyn Effect>],
    allowed: &[bool],
    w: &BTreeMap<Channel, f64>,
    strategy_values: usize,
    penalty_per_param: f64,
) -> Result<Scored, GapError> {
    let (base, _) = states_and_signatures(target, replays.base, cat, w)?;
    let (spliced, _) = states_and_signatures(target, replays.spliced, cat, w)?;
    let sse_at =
        |states: &[RunState], l_s: f64| -> f64 { states.iter().map(|s| window_sse(s, steps(l_s, s.dt), None)).sum() };
    let ratio = |after: f64, before: f64| if before > 0.0 { 1.0 - after / before } else { 0.0 };
    let gain = ratio(sse_at(&spliced, BLOCK_S), sse_at(&base, BLOCK_S));
    let folds = [
        states_and_signatures(target, replays.fold[0], cat, w)?,
        states_and_signatures(target, replays.fold[1], cat, w)?,
    ];
    // Per fold and run: the primary energy residual of the blocks the fold
    // holds out, before any effect (the same for every effect paired).
    let held_energy: Vec<Vec<f64>> = folds
        .iter()
        .enumerate()
        .map(|(p, (st, _))| {
            st.iter()
                .map(|rs| {
                    let e = &rs.e_ho[rs.prim];
                    let sum: f64 = e
                        .iter()
                        .enumerate()
                        .filter(|(k, _)| rs.parity(*k) != p)
                        .map(|(_, x)| x)
                        .sum();
                    sum * rs.dt
                })
                .collect()
        })
        .collect();
    let mut pairs = Vec::new();
    for (j, e) in cat.iter().enumerate() {
        if !allowed.get(j).copied().unwrap_or(false) || e.base_only() {
            continue;
        }
        let bounds = e.bounds();
        let mut fitted: [Vec<f64>; 2] = [Vec::new(), Vec::new()];
        let mut sse_after = 0.0;
        // Held-out primary energy residual of each run, J-equivalent · s.
        let mut ho_energy = vec![0.0; target.len()];
        let mut any = false;
        for (p, (st, sig)) in folds.iter().enumerate() {
            let used: Vec<usize> = (0..st.len()).filter(|&r| sig[r][j].is_some()).collect();
            any |= !used.is_empty();
            let fit_of = |runs: &[usize]| {
                let items = runs.iter().map(|&r| {
                    let s = sig[r][j].as_ref().expect("filtered");
                    (&st[r], s, window_steps(e.as_ref(), st[r].dt))
                });
                stats_sum(items, bounds.len(), p)
                    .map(|t| solve(&t.a, &t.b_in, &bounds))
                    .unwrap_or_else(|| DVector::zeros(bounds.len()))
            };
            // A global effect shares one value over the runs; a per-run one
            // (a load, a delay of that logger) has its own in each.
            let pooled = (e.scope() == Scope::Global).then(|| fit_of(&used));
            let mut mean = DVector::zeros(bounds.len());
            for (r, rs) in st.iter().enumerate() {
                let l = window_steps(e.as_ref(), rs.dt);
                let held = 1 - p;
                let (sse, d_energy) = match &sig[r][j] {
                    Some(s) => {
                        let th = pooled.clone().unwrap_or_else(|| fit_of(&[r]));
                        mean += &th / used.len() as f64;
                        let stt = stats(rs, s, bounds.len(), l);
                        (stt[held].sse(&th), stt[held].s_prim.dot(&th) * rs.dt)
                    }
                    None => (window_sse(rs, l, Some(held)), 0.0),
                };
                sse_after += sse;
                ho_energy[r] += held_energy[p][r] - d_energy;
            }
            fitted[p] = mean.iter().copied().collect();
        }
        if !any {
            continue;
        }
        let gain = ratio(sse_after, sse_at(&base, e.window_s()));
        let params = strategy_values as f64 + effective_params(e.as_ref(), target.len());
        let gaps: Vec<f64> = base
            .iter()
            .zip(&ho_energy)
            .filter(|(s, _)| s.meas_energy != 0.0)
            .map(|(s, d)| (d / s.meas_energy).abs())
            .collect();
        let [fitted_even, fitted_odd] = fitted;
        pairs.push(JointEffect {
            effect: e.name().to_string(),
            gain,
            score: gain - penalty_per_param * params,
            params: e.params().iter().map(|s| s.to_string()).collect(),
            fitted_even,
            fitted_odd,
            gap_after: if gaps.is_empty() {
                0.0
            } else {
                gaps.iter().sum::<f64>() / gaps.len() as f64
            },
        });
    }
    pairs.sort_by(|a, b| b.score.total_cmp(&a.score));
    Ok(Scored { gain, pairs })
}
