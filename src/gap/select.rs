//! Greedy selection: each round, every remaining candidate is fitted with
//! cross-validation on the residual left by the effects already chosen and
//! scored by its held-out reduction of the residual (a share of the initial
//! held-out sum of squares at the effect's time scale) minus a penalty per
//! parameter. The best is added while its score clears a meaningful margin
//! and it improves most runs consistently (t statistic over runs).

use super::effects::{Effect, Scope};
use super::fit::{fit_cv, stats, subtract, Fitted, RunState, Sig};
use rayon::prelude::*;

#[derive(Clone, Debug)]
pub struct SelectOptions {
    /// Score penalty per parameter (share of the held-out SSE).
    pub penalty_per_param: f64,
    /// Smallest penalised held-out reduction worth naming an effect.
    pub margin: f64,
    /// Smallest t statistic of the per-run held-out improvements.
    pub t_min: f64,
    pub max_effects: usize,
    /// Cut of the held-out mean |energy error| that counts as real (fraction).
    pub min_gap_cut: f64,
    /// The cut must also exceed this many standard errors of a mean over the
    /// target runs, at the base runs' scatter (when it was estimated).
    pub cut_noise_sigmas: f64,
    /// A held-out gain this large names an effect that leaves the energy gap alone.
    pub large_gain: f64,
}

impl Default for SelectOptions {
    fn default() -> Self {
        SelectOptions {
            penalty_per_param: 0.01,
            margin: 0.03,
            t_min: 2.0,
            max_effects: 4,
            min_gap_cut: 0.005,
            cut_noise_sigmas: 2.0,
            large_gain: 0.10,
        }
    }
}

/// One candidate's evaluation in a round.
#[derive(Clone, Debug)]
pub struct Eval {
    pub effect: usize,
    pub gain: f64,
    pub score: f64,
    /// The score that ranks the meaningful candidates: per-run parameters
    /// charged for every run ([`effective_params`]).
    pub rank_score: f64,
    /// t statistic of the per-run held-out improvements; `None` with fewer
    /// than 3 runs, where consistency over runs cannot be tested (the gate on
    /// it is then not applied, and the report says so).
    pub t: Option<f64>,
    pub fitted: Fitted,
    /// Mean |relative energy error| of the fit runs (held-out) before / after adding it.
    pub gap_before: f64,
    pub gap_after: f64,
}

#[derive(Clone, Debug, Default)]
pub struct Selection {
    /// The chosen effects in order, with their evaluation when chosen.
    pub chosen: Vec<Eval>,
    /// The last evaluation of every candidate (chosen or not), by effect index.
    pub last: Vec<Option<Eval>>,
    /// Whether the held-out residual was meaningfully reduced by anything.
    pub rounds: usize,
}

pub(super) fn window_steps(e: &dyn Effect, dt: f64) -> usize {
    ((e.window_s() / dt).round() as usize).max(1)
}

/// Mean |relative energy error| of the runs that measured energy (held-out
/// track), with `d[i]` taken off run i's residual.
fn gap(states: &[RunState], d: Option<&[f64]>) -> f64 {
    mean_abs(
        states
            .iter()
            .enumerate()
            .filter_map(|(i, s)| s.rel_error_ho_less(d.map(|d| d[i]).unwrap_or(0.0))),
    )
}

/// Mean of |x| (0 when empty).
pub(super) fn mean_abs(x: impl Iterator<Item = f64>) -> f64 {
    let (sum, n) = x.fold((0.0, 0usize), |(s, n), e| (s + e.abs(), n + 1));
    if n == 0 {
        0.0
    } else {
        sum / n as f64
    }
}

/// The parameter count the penalty charges: a global effect's parameters, or
/// for a per-run effect fitted on R runs p·(1 + ln R): it spends R values
/// where a global one spends one, so when both explain the residual alike
/// the one shared by the runs is preferred (e.g. a load following the ambient
/// temperature over a separate load per run).
pub fn effective_params(e: &dyn Effect, runs: usize) -> f64 {
    let p = e.params().len() as f64;
    match e.scope() {
        Scope::Global => p,
        Scope::PerRun => p * (1.0 + (runs.max(1) as f64).ln()),
    }
}

/// Evaluate effect `j` on the current residuals.
pub fn evaluate(
    j: usize,
    e: &dyn Effect,
    states: &[RunState],
    sigs: &[Vec<Option<Sig>>],
    sse0: f64,
    opts: &SelectOptions,
) -> Option<Eval> {
    let p = e.params().len();
    let bounds = e.bounds();
    let idx: Vec<usize> = (0..states.len()).filter(|&r| sigs[r][j].is_some()).collect();
    if idx.is_empty() {
        return None;
    }
    let st: Vec<_> = idx
        .iter()
        .map(|&r| {
            stats(
                &states[r],
                sigs[r][j].as_ref().expect("filtered"),
                p,
                window_steps(e, states[r].dt),
            )
        })
        .collect();
    let dts: Vec<f64> = idx.iter().map(|&r| states[r].dt).collect();
    let f = fit_cv(&st, e.scope(), &bounds, &dts);
    let d: Vec<f64> = f.sse_before.iter().zip(&f.sse_after).map(|(b, a)| b - a).collect();
    let gain = d.iter().sum::<f64>() / sse0.max(1e-300);
    let m = d.len() as f64;
    let mean = d.iter().sum::<f64>() / m;
    let sd = (d.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (m - 1.0).max(1.0)).sqrt();
    let t = (m >= 3.0).then(|| {
        if sd > 0.0 {
            mean / (sd / m.sqrt())
        } else if mean > 0.0 {
            f64::INFINITY
        } else {
            0.0
        }
    });
    // Map the energy change back to every state (zero where unavailable).
    let mut de = vec![0.0; states.len()];
    for (k, &r) in idx.iter().enumerate() {
        de[r] = f.d_energy[k];
    }
    let mut full = f.clone();
    full.d_energy = de.clone();
    Some(Eval {
        effect: j,
        gain,
        score: gain - opts.penalty_per_param * p as f64,
        rank_score: gain - opts.penalty_per_param * effective_params(e, idx.len()),
        t,
        gap_before: gap(states, None),
        gap_after: gap(states, Some(&de)),
        fitted: reindex(full, &idx, states.len(), p),
    })
}

/// Spread per-candidate results over all states (runs without the effect get zeros).
fn reindex(f: Fitted, idx: &[usize], n: usize, p: usize) -> Fitted {
    let z = vec![0.0; p];
    let mut out = Fitted {
        theta_all: f.theta_all.clone(),
        theta_cv: vec![[z.clone(), z.clone()]; n],
        theta_in: vec![z.clone(); n],
        sse_before: vec![0.0; n],
        sse_after: vec![0.0; n],
        d_energy: f.d_energy.clone(),
    };
    for (k, &r) in idx.iter().enumerate() {
        out.theta_cv[r] = f.theta_cv[k].clone();
        out.theta_in[r] = f.theta_in[k].clone();
        out.sse_before[r] = f.sse_before[k];
        out.sse_after[r] = f.sse_after[k];
    }
    out
}

/// Greedy forward selection over the allowed effects.
pub fn select(
    states: &mut [RunState],
    sigs: &[Vec<Option<Sig>>],
    effects: &[Box<dyn Effect>],
    allowed: &[bool],
    opts: &SelectOptions,
) -> Selection {
    let ne = effects.len();
    // Initial held-out SSE of every candidate's time scale.
    let sse0: Vec<f64> = (0..ne)
        .map(|j| {
            let e = effects[j].as_ref();
            let p = e.params().len();
            states
                .iter()
                .enumerate()
                .filter_map(|(r, s)| {
                    sigs[r][j].as_ref().map(|sig| {
                        let st = stats(s, sig, p, window_steps(e, s.dt));
                        st[0].c_ho + st[1].c_ho
                    })
                })
                .sum()
        })
        .collect();
    let mut sel = Selection {
        last: vec![None; ne],
        ..Default::default()
    };
    let mut used = vec![false; ne];
    while sel.chosen.len() < opts.max_effects {
        sel.rounds += 1;
        let evals: Vec<Option<Eval>> = (0..ne)
            .into_par_iter()
            .map(|j| {
                if allowed[j] && !used[j] {
                    evaluate(j, effects[j].as_ref(), states, sigs, sse0[j], opts)
                } else {
                    None
                }
            })
            .collect();
        let mut best: Option<Eval> = None;
        for ev in evals.into_iter().flatten() {
            let j = ev.effect;
            sel.last[j] = Some(ev.clone());
            // Meaningful: a penalised held-out gain above the margin, consistent
            // over runs, and either a real cut of the held-out energy gap or,
            // for an effect that moves no energy (a delay), a large residual
            // reduction that does not widen that gap (beyond a tenth of the
            // cut that counts: rounding). An energy effect that reshapes the
            // residual without cutting the gap is a model detail, not the gap.
            let cut = ev.gap_before - ev.gap_after;
            let neutral = effects[j].energy_neutral();
            let ok = ev.score > opts.margin
                && ev.t.is_none_or(|t| t >= opts.t_min)
                && (cut >= opts.min_gap_cut
                    || (neutral && ev.gain >= opts.large_gain && cut >= -0.1 * opts.min_gap_cut));
            if ok && best.as_ref().is_none_or(|b| ev.rank_score > b.rank_score) {
                best = Some(ev);
            }
        }
        let Some(b) = best else { break };
        used[b.effect] = true;
        for (r, s) in states.iter_mut().enumerate() {
            if let Some(sig) = &sigs[r][b.effect] {
                subtract(s, sig, &b.fitted.theta_in[r], &b.fitted.theta_cv[r]);
            }
        }
        sel.chosen.push(b);
    }
    sel
}

/// Whether an effect's scope is global.
pub fn is_global(e: &dyn Effect) -> bool {
    e.scope() == Scope::Global
}
