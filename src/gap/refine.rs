//! Refinement of the chosen effects with closed-loop re-runs.

use super::columns::Channel;
use super::effects::{Effect, Scope};
use super::error::GapError;
use super::fit::{fit_cv, stats, subtract, Fitted, RunState, Sig, Stats};
use super::import::Run;
use super::replay::{RunEffects, Sim};
use super::select::Selection;
use super::signatures::{aligned_sig, base_sse, run_state};
use super::{replay_all, residual, Input};
use std::collections::BTreeMap;

/// Parameters of the chosen effects over a set of runs: per effect, per run,
/// in-sample θ and the cross-fitted pair [θ on even blocks, θ on odd blocks].
#[derive(Clone)]
pub(super) struct Thetas {
    pub all: Vec<Vec<f64>>,
    pub ins: Vec<Vec<Vec<f64>>>,
    pub cv: Vec<Vec<[Vec<f64>; 2]>>,
}

impl Thetas {
    /// The parameters the selection fitted.
    pub(super) fn of(sel: &Selection) -> Thetas {
        Thetas {
            all: sel.chosen.iter().map(|e| e.fitted.theta_all.clone()).collect(),
            ins: sel.chosen.iter().map(|e| e.fitted.theta_in.clone()).collect(),
            cv: sel.chosen.iter().map(|e| e.fitted.theta_cv.clone()).collect(),
        }
    }

    /// Write refined parameters back into the selection.
    pub(super) fn store(&self, sel: &mut Selection) {
        for (i, ev) in sel.chosen.iter_mut().enumerate() {
            ev.fitted.theta_all = self.all[i].clone();
            ev.fitted.theta_in = self.ins[i].clone();
            ev.fitted.theta_cv = self.cv[i].clone();
        }
    }
}

/// What refitting the chosen effects works with.
pub(super) struct Fitting<'a> {
    pub inp: &'a Input<'a>,
    pub cat: &'a [Box<dyn Effect>],
    /// Catalogue indices of the chosen effects, in the selection's order.
    pub chosen: Vec<usize>,
    /// Channel weights (from the target runs).
    pub w: &'a BTreeMap<Channel, f64>,
    pub iterations: usize,
}

/// The replay effects of every run with the chosen effects at their
/// in-sample values.
pub(super) fn in_sample_fx(fit: &Fitting<'_>, runs: &[Run], fx0: &[RunEffects], th: &Thetas) -> Vec<RunEffects> {
    runs.iter()
        .enumerate()
        .map(|(r, run)| {
            let mut f = fx0[r].clone();
            for (i, &j) in fit.chosen.iter().enumerate() {
                fit.cat[j].apply(&th.ins[i][r], run, &mut f);
            }
            f
        })
        .collect()
}

/// Cross-fitted replays: every block of every run is judged by a replay
/// whose effect values were fitted without it. Per run, the effects at the
/// values for the even blocks (`th.cv[i][r][0]`) give one replay, those for
/// the odd blocks another, spliced by block parity; a run whose values are
/// the same for both (run-held-out values) is replayed once.
pub(super) fn replay_cross_fitted(
    fit: &Fitting<'_>,
    runs: &[Run],
    fx0: &[RunEffects],
    th: &Thetas,
) -> Result<Vec<Sim>, GapError> {
    // Run r's effects at the values for the blocks of parity `par`.
    let at = |r: usize, par: usize| -> RunEffects {
        let mut f = fx0[r].clone();
        for (i, &j) in fit.chosen.iter().enumerate() {
            fit.cat[j].apply(&th.cv[i][r][par], &runs[r], &mut f);
        }
        f
    };
    let even_fx: Vec<RunEffects> = (0..runs.len()).map(|r| at(r, 0)).collect();
    let even = replay_all(fit.inp, runs, &even_fx)?;
    let split: Vec<usize> = (0..runs.len())
        .filter(|&r| (0..fit.chosen.len()).any(|i| th.cv[i][r][0] != th.cv[i][r][1]))
        .collect();
    if split.is_empty() {
        return Ok(even);
    }
    let odd_runs: Vec<Run> = split.iter().map(|&r| runs[r].clone()).collect();
    let odd_fx: Vec<RunEffects> = split.iter().map(|&r| at(r, 1)).collect();
    let odd = replay_all(fit.inp, &odd_runs, &odd_fx)?;
    let mut out = even;
    for (k, &r) in split.iter().enumerate() {
        let e = std::mem::take(&mut out[r]);
        out[r] = e.spliced(&odd[k], &runs[r].parities());
    }
    Ok(out)
}

/// Gauss-Newton refinement of the chosen effects with closed-loop re-runs:
/// the selection fits each effect on signatures linearised around the base
/// replay, which underrates effects far from linear (a driveline loss, a
/// road-load change, a warm-up penalty that heats the engine faster). Each
/// iteration re-runs every run with its in-sample and its cross-fitted
/// parameters, re-linearises at the in-sample replay and fits the increments
/// with the same cross-validation (increments of block / run-held-out values
/// never see the data they are judged on). Global parameters are refined only
/// when `fit_global` (on the target runs; holdout runs take them as they are).
/// Stops when the in-sample residual no longer shrinks.
pub(super) fn refine(
    fit: &Fitting<'_>,
    runs: &[Run],
    fx0: &[RunEffects],
    th: &mut Thetas,
    fit_global: bool,
) -> Result<(), GapError> {
    let (inp, cat, chosen, w) = (fit.inp, fit.cat, &fit.chosen, fit.w);
    if chosen.is_empty() || runs.is_empty() {
        return Ok(());
    }
    let mut prev_sse = f64::INFINITY;
    let mut prev: Option<Thetas> = None;
    for _ in 0..fit.iterations {
        let sims_in = replay_all(inp, runs, &in_sample_fx(fit, runs, fx0, th))?;
        let sims_cv = replay_cross_fitted(fit, runs, fx0, th)?;
        let sse = base_sse(runs, &sims_in, w);
        if sse >= prev_sse {
            if let Some(p) = prev.take() {
                *th = p;
            }
            break;
        }
        prev_sse = sse;
        prev = Some(th.clone());
        let mut states: Vec<Option<RunState>> = runs
            .iter()
            .zip(&sims_in)
            .zip(&sims_cv)
            .map(|((r, si), sc)| {
                let mut rs = run_state(r, si, w)?;
                let res = residual::residuals(r, sc);
                rs.e_ho = rs.chans.iter().map(|c| res[c].clone()).collect();
                Some(rs)
            })
            .collect();
        for (i, &j) in chosen.iter().enumerate() {
            let e = cat[j].as_ref();
            if e.scope() == Scope::Global && !fit_global {
                continue;
            }
            if let (Some(grid), Scope::PerRun) = (e.grid(), e.scope()) {
                search(fit, runs, fx0, th, i, &grid)?;
                continue;
            }
            let p = e.params().len();
            let idx: Vec<usize> = (0..runs.len()).filter(|&r| states[r].is_some()).collect();
            let sigs: Vec<Option<Sig>> = idx
                .iter()
                .map(|&r| aligned_sig(e, &runs[r], &sims_in[r], &states[r].as_ref().expect("filtered").chans))
                .collect();
            let used: Vec<(usize, &Sig)> = idx
                .iter()
                .zip(&sigs)
                .filter_map(|(&r, s)| Some((r, s.as_ref()?)))
                .collect();
            if used.is_empty() {
                continue;
            }
            let st: Vec<_> = used
                .iter()
                .map(|(r, sig)| {
                    let rs = states[*r].as_ref().expect("filtered");
                    stats(rs, sig, p, ((e.window_s() / rs.dt).round() as usize).max(1))
                })
                .collect();
            // Increments, bounded so the total stays within the effect's
            // bounds: a global total, or each run's own (per-run values are
            // fitted run by run, so each run's fit takes its own bounds).
            let within = |t: &[f64]| -> Vec<(f64, f64)> {
                e.bounds().iter().zip(t).map(|((lo, hi), t)| (lo - t, hi - t)).collect()
            };
            let dts: Vec<f64> = used.iter().map(|(r, _)| runs[*r].dt_s).collect();
            let f = match e.scope() {
                Scope::Global => fit_cv(&st, e.scope(), &within(&th.all[i]), &dts),
                Scope::PerRun => per_run_increments(&st, &dts, |k| {
                    let r = used[k].0;
                    // The tightest of the in-sample and cross-fitted values' room.
                    let (a, b, c) = (within(&th.ins[i][r]), within(&th.cv[i][r][0]), within(&th.cv[i][r][1]));
                    (0..a.len())
                        .map(|q| (a[q].0.max(b[q].0).max(c[q].0), a[q].1.min(b[q].1).min(c[q].1)))
                        .collect()
                }),
            };
            for (k, (r, sig)) in used.iter().enumerate() {
                let add = |a: &mut Vec<f64>, b: &[f64]| a.iter_mut().zip(b).for_each(|(x, y)| *x += y);
                add(&mut th.ins[i][*r], &f.theta_in[k]);
                add(&mut th.cv[i][*r][0], &f.theta_cv[k][0]);
                add(&mut th.cv[i][*r][1], &f.theta_cv[k][1]);
                if let Some(rs) = states[*r].as_mut() {
                    subtract(rs, sig, &f.theta_in[k], &f.theta_cv[k]);
                }
            }
            match e.scope() {
                Scope::Global => th.all[i].iter_mut().zip(&f.theta_all).for_each(|(x, y)| *x += y),
                Scope::PerRun => {
                    let n = used.len() as f64;
                    for (q, x) in th.all[i].iter_mut().enumerate() {
                        *x = used.iter().map(|(r, _)| th.ins[i][*r][q]).sum::<f64>() / n;
                    }
                }
            }
        }
    }
    Ok(())
}

/// [`fit_cv`] of a per-run effect run by run, each run's increments within
/// its own bounds (`bounds(k)` for the k-th run of `st`).
fn per_run_increments(st: &[[Stats; 2]], dts: &[f64], bounds: impl Fn(usize) -> Vec<(f64, f64)>) -> Fitted {
    let mut out: Option<Fitted> = None;
    for k in 0..st.len() {
        let f = fit_cv(&st[k..k + 1], Scope::PerRun, &bounds(k), &dts[k..k + 1]);
        match &mut out {
            None => out = Some(f),
            Some(o) => {
                o.theta_cv.extend(f.theta_cv);
                o.theta_in.extend(f.theta_in);
                o.sse_before.extend(f.sse_before);
                o.sse_after.extend(f.sse_after);
                o.d_energy.extend(f.d_energy);
            }
        }
    }
    out.unwrap_or_else(Fitted::empty)
}

/// Weighted SSE of a run's residual on the even and on the odd blocks, at
/// the time scale of `e` (the fitted channels, weighted as the selection).
fn sse_by_parity(fit: &Fitting<'_>, e: &dyn Effect, run: &Run, sim: &Sim) -> [f64; 2] {
    let res = residual::residuals(run, sim);
    let prim = residual::primary(run, sim);
    let par = run.parities();
    let l = super::select::window_steps(e, run.dt_s);
    let mut out = [0.0; 2];
    for c in residual::fit_channels(run, sim) {
        let wc = fit.w.get(&c).copied().unwrap_or(1.0) * if Some(c) == prim { 1.0 } else { super::SECONDARY_WEIGHT };
        let Some(e) = res.get(&c) else { continue };
        for (a, b) in super::fit::windows_in(&run.block_ranges(), run.is_coarse(c), l) {
            let Some(x) = e.get(a..b.min(e.len())).filter(|x| !x.is_empty()) else {
                continue;
            };
            let m = x.iter().sum::<f64>() / x.len() as f64;
            out[par.get(a).copied().unwrap_or(0) as usize] += wc * m * m;
        }
    }
    out
}

/// Closed-loop search of the per-run effect `i` of the chosen ones over its
/// grid, one parameter at a time: first over the whole grid, then over the
/// midpoints and quarter points between the best and its grid neighbours.
/// Three searches per run, each
/// with the other effects at the matching values: the in-sample value on
/// all blocks, and the value for the even blocks on the odd ones (and the
/// other way round), so a block is never judged by a value fitted on it.
fn search(
    fit: &Fitting<'_>,
    runs: &[Run],
    fx0: &[RunEffects],
    th: &mut Thetas,
    i: usize,
    grid: &[Vec<f64>],
) -> Result<(), GapError> {
    let e = fit.cat[fit.chosen[i]].as_ref();
    use rayon::prelude::*;
    // Run r with the others at their values `which` (0/1 cross-fitted, 2 in-sample) and effect i at `p`.
    let fx_at = |r: usize, which: usize, p: &[f64]| -> RunEffects {
        let mut f = fx0[r].clone();
        for (k, &j) in fit.chosen.iter().enumerate() {
            let v = if k == i {
                p
            } else if which == 2 {
                &th.ins[k][r][..]
            } else {
                &th.cv[k][r][which][..]
            };
            fit.cat[j].apply(v, &runs[r], &mut f);
        }
        f
    };
    let found: Vec<[Vec<f64>; 3]> = (0..runs.len())
        .into_par_iter()
        .map(|r| -> Result<[Vec<f64>; 3], GapError> {
            let mut best = [th.cv[i][r][0].clone(), th.cv[i][r][1].clone(), th.ins[i][r].clone()];
            for (which, b) in best.iter_mut().enumerate() {
                // Judged on: the odd blocks for the even blocks' value, and so on.
                let cost = |p: &[f64]| -> Result<f64, GapError> {
                    let sim = super::replay::replay(fit.inp.spec, &runs[r], fit.inp.make, &fx_at(r, which, p))?;
                    let s = sse_by_parity(fit, e, &runs[r], &sim);
                    Ok(match which {
                        0 => s[1],
                        1 => s[0],
                        _ => s[0] + s[1],
                    })
                };
                let bounds = e.bounds();
                let mut cur = cost(b)?;
                for pass in 0..2 {
                    for q in 0..b.len() {
                        let mut cands: Vec<f64> = grid[q].clone();
                        if pass == 1 {
                            // Halve and quarter the grid's step around the best.
                            cands.clear();
                            let pos = grid[q].iter().position(|x| (x - b[q]).abs() < 1e-12);
                            let (lo, hi) = match pos {
                                Some(k) => (grid[q][k.saturating_sub(1)], grid[q][(k + 1).min(grid[q].len() - 1)]),
                                None => (b[q], b[q]),
                            };
                            cands.extend([
                                0.5 * (lo + b[q]),
                                0.5 * (b[q] + hi),
                                0.25 * (3.0 * b[q] + lo),
                                0.25 * (3.0 * b[q] + hi),
                            ]);
                        }
                        for x in cands {
                            let x = x.clamp(bounds[q].0, bounds[q].1);
                            let mut p = b.clone();
                            p[q] = x;
                            let c = cost(&p)?;
                            if c < cur {
                                cur = c;
                                *b = p;
                            }
                        }
                    }
                }
            }
            Ok(best)
        })
        .collect::<Result<_, _>>()?;
    for (r, [cv0, cv1, ins]) in found.into_iter().enumerate() {
        th.cv[i][r] = [cv0, cv1];
        th.ins[i][r] = ins;
    }
    let n = runs.len().max(1) as f64;
    for q in 0..th.all[i].len() {
        th.all[i][q] = th.ins[i].iter().map(|t| t[q]).sum::<f64>() / n;
    }
    Ok(())
}
