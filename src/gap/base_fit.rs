//! Step 1 of the diagnosis: the base calibration — the few global
//! parameters a test engineer fits on nominal tests ([`BASE_EFFECTS`]),
//! by damped Gauss-Newton with closed-loop re-runs of the `--base` runs.

use super::columns::Channel;
use super::effects::{Effect, Scope};
use super::energy::gap_set;
use super::error::GapError;
use super::fit::{self, fit_cv, stats, RunState, Sig};
use super::import::Run;
use super::replay::{RunEffects, Sim};
use super::report::GapSet;
use super::signatures::{aligned_sig, base_sse, run_state, weights};
use super::{known_fx, replay_all, residual, Config, Input, BASE_EFFECTS};
use std::collections::BTreeMap;

/// The base calibration's result.
pub(super) struct BaseCalibration {
    /// (catalogue index, parameters) of each base effect that was fitted.
    pub params: Vec<(usize, Vec<f64>)>,
    /// The replay effects they make.
    pub fx: RunEffects,
    /// Base-run gaps before and after.
    pub before: GapSet,
    pub after: GapSet,
    /// The fit did not lower the base runs' mean |energy error|: the
    /// uncalibrated model was kept (`params` empty, `after` = `before`).
    pub kept_uncalibrated: bool,
    /// Standard error of each fitted parameter, in the order of `params`
    /// (`None` where the window residual cannot estimate one).
    pub std_errors: Vec<Vec<Option<f64>>>,
    /// The base effects the runs did not determine (catalogue index, the
    /// standard errors that said so): left at nominal, the others fitted
    /// without them.
    pub undetermined: Vec<(usize, Vec<Option<f64>>)>,
}

/// The current fit: parameters, their effects and the base runs' replays.
struct Current {
    params: Vec<(usize, Vec<f64>)>,
    fx: RunEffects,
    sims: Vec<Sim>,
}

/// `sims0`: the base runs replayed with the vehicle as written (the follow
/// check's replays, [`super::exclude`]).
pub(super) fn calibrate(
    inp: &Input<'_>,
    cfg: &Config,
    cat: &[Box<dyn Effect>],
    sims0: Vec<Sim>,
) -> Result<BaseCalibration, GapError> {
    let mut base_idx: Vec<usize> = BASE_EFFECTS
        .iter()
        .filter_map(|id| cat.iter().position(|e| e.id() == *id))
        .collect();
    let bw = weights(&inp.base, &sims0);
    let mut undetermined = Vec::new();
    let (cur, std_errors) = loop {
        let cur = fit_effects(inp, cfg, cat, &base_idx, &bw, &sims0)?;
        let std_errors = std_errors(cat, &inp.base, &cur, &bw);
        // A parameter the base runs do not determine was moved along a
        // direction the data cannot see (two collinear effects cancel each
        // other at opposite values): the loosest one goes back to nominal and
        // the others are fitted again without it (which may determine them).
        let loosest = cur
            .params
            .iter()
            .zip(&std_errors)
            .filter_map(|((j, _), se)| {
                let worst = cat[*j]
                    .base_bounds()
                    .iter()
                    .zip(se.iter())
                    .filter_map(|((lo, hi), e)| e.map(|e| e / (hi - lo)))
                    .fold(0.0, f64::max);
                (worst > 1.0).then_some((*j, se, worst))
            })
            .max_by(|a, b| a.2.total_cmp(&b.2));
        match loosest {
            Some((j, se, _)) => {
                undetermined.push((j, se.clone()));
                base_idx.retain(|&i| i != j);
            }
            None => break (cur, std_errors),
        }
    };
    let before = gap_set(&inp.base, &sims0, inp.spec);
    let after = gap_set(&inp.base, &cur.sims, inp.spec);
    // Never worse: a fit that does not lower the energy error is not kept.
    if !cur.params.is_empty() && after.energy_rel_error_mean_abs > before.energy_rel_error_mean_abs {
        return Ok(BaseCalibration {
            params: Vec::new(),
            fx: RunEffects::default(),
            after: before.clone(),
            before,
            kept_uncalibrated: true,
            std_errors: Vec::new(),
            undetermined,
        });
    }
    Ok(BaseCalibration {
        before,
        after,
        params: cur.params,
        fx: cur.fx,
        kept_uncalibrated: false,
        std_errors,
        undetermined,
    })
}

/// Damped Gauss-Newton over the base effects `base_idx`, from the model as
/// written (`sims0`).
fn fit_effects(
    inp: &Input<'_>,
    cfg: &Config,
    cat: &[Box<dyn Effect>],
    base_idx: &[usize],
    bw: &BTreeMap<Channel, f64>,
    sims0: &[Sim],
) -> Result<Current, GapError> {
    let mut cur = Current {
        params: Vec::new(),
        fx: RunEffects::default(),
        sims: sims0.to_vec(),
    };
    for _ in 0..if inp.base.is_empty() { 0 } else { cfg.base_iterations } {
        let states: Vec<RunState> = inp
            .base
            .iter()
            .zip(&cur.sims)
            .filter_map(|(r, s)| run_state(r, s, bw))
            .collect();
        // The base effects with a signature on some base run.
        let avail: Vec<usize> = base_idx
            .iter()
            .copied()
            .filter(|&j| {
                inp.base
                    .iter()
                    .zip(&cur.sims)
                    .any(|(r, s)| aligned_sig(cat[j].as_ref(), r, s, &residual::fit_channels(r, s)).is_some())
            })
            .collect();
        if avail.is_empty() || states.is_empty() {
            break;
        }
        let inc_of = increments(cat, &inp.base, &cur, &states, &avail);
        if !damped_step(inp, cfg, cat, bw, &inc_of, &mut cur)? {
            break;
        }
    }
    Ok(cur)
}

/// Standard errors of the fitted base parameters from the linearised fit at
/// the solution: cov = σ²·A⁻¹, with A the normal matrix of the group the
/// parameter is fitted in (60 s means, or its own scale) and σ² the residual
/// variance of those windows over (windows − parameters). The windows'
/// residuals are taken as independent, so this is a lower bound where they
/// are correlated (docs/gap.md, "Base calibration ranges").
fn std_errors(
    cat: &[Box<dyn Effect>],
    base: &[Run],
    cur: &Current,
    bw: &BTreeMap<Channel, f64>,
) -> Vec<Vec<Option<f64>>> {
    let states: Vec<RunState> = base
        .iter()
        .zip(&cur.sims)
        .filter_map(|(r, s)| run_state(r, s, bw))
        .collect();
    let fitted: Vec<usize> = cur.params.iter().map(|(j, _)| *j).collect();
    let (slow, fast): (Vec<usize>, Vec<usize>) = fitted.iter().partition(|&&j| cat[j].window_s() >= fit::BLOCK_S);
    let mut se: BTreeMap<usize, Vec<Option<f64>>> = BTreeMap::new();
    let groups = std::iter::once((slow, fit::BLOCK_S)).chain(fast.into_iter().map(|j| (vec![j], cat[j].window_s())));
    for (group, window_s) in groups {
        if group.is_empty() {
            continue;
        }
        let p: usize = group.iter().map(|&j| cat[j].params().len()).sum();
        let mut a = nalgebra::DMatrix::<f64>::zeros(p, p);
        let (mut sse, mut n) = (0.0, 0usize);
        for ((r, s), rs) in base.iter().zip(&cur.sims).zip(&states) {
            let sig = group_sig(cat, r, s, rs, &group);
            let l = ((window_s / rs.dt).round() as usize).max(1);
            for st in stats(rs, &sig, p, l) {
                a += &st.a;
            }
            for ci in 0..rs.chans.len() {
                for (k0, k1) in fit::windows(rs, ci, l) {
                    let m = (k1 - k0) as f64;
                    let e = rs.e_in[ci][k0..k1].iter().sum::<f64>() / m;
                    // Weighted as `stats` weighs the windows.
                    sse += rs.w[ci] * e * e * m / l as f64;
                    n += 1;
                }
            }
        }
        let sigma2 = sse / (n.saturating_sub(p)).max(1) as f64;
        let inv = a.clone().try_inverse();
        let mut off = 0;
        for &j in &group {
            let np = cat[j].params().len();
            let v = (off..off + np)
                .map(|q| {
                    let d = inv.as_ref()?[(q, q)] * sigma2;
                    (n > p && d.is_finite() && d >= 0.0).then(|| d.sqrt())
                })
                .collect();
            se.insert(j, v);
            off += np;
        }
    }
    cur.params
        .iter()
        .map(|(j, v)| se.remove(j).unwrap_or_else(|| vec![None; v.len()]))
        .collect()
}

/// The bounds of the increments of `group` from the current values: the
/// total stays within each parameter's base range.
fn increment_bounds(cat: &[Box<dyn Effect>], cur: &[(usize, Vec<f64>)], group: &[usize]) -> Vec<(f64, f64)> {
    group
        .iter()
        .flat_map(|&j| {
            let now = cur.iter().find(|(i, _)| *i == j).map(|(_, v)| v.as_slice());
            cat[j].base_bounds().into_iter().enumerate().map(move |(q, (lo, hi))| {
                let c = now.and_then(|v| v.get(q)).copied().unwrap_or(0.0);
                (lo - c, hi - c)
            })
        })
        .collect()
}

/// The signature columns of a group of effects on one run, in the group's
/// parameter order (empty columns where an effect has no signature).
fn group_sig(cat: &[Box<dyn Effect>], r: &Run, s: &Sim, rs: &RunState, group: &[usize]) -> Sig {
    let mut sig: Sig = rs.chans.iter().map(|_| Vec::new()).collect();
    for &j in group {
        let sj = aligned_sig(cat[j].as_ref(), r, s, &rs.chans);
        for (ci, cols) in sig.iter_mut().enumerate() {
            match &sj {
                Some(x) => cols.extend(x[ci].iter().cloned()),
                None => cols.extend(std::iter::repeat_n(Vec::new(), cat[j].params().len())),
            }
        }
    }
    sig
}

/// θ of a group of effects fitted jointly on windows of `window_s`, and the
/// in-sample SSE it removes.
fn fit_group(
    cat: &[Box<dyn Effect>],
    base: &[Run],
    cur: &Current,
    states: &[RunState],
    group: &[usize],
    window_s: f64,
) -> (Vec<f64>, f64) {
    let sims = &cur.sims;
    let p: usize = group.iter().map(|&j| cat[j].params().len()).sum();
    let bounds = increment_bounds(cat, &cur.params, group);
    let st: Vec<_> = base
        .iter()
        .zip(sims)
        .zip(states)
        .map(|((r, s), rs)| {
            let sig = group_sig(cat, r, s, rs, group);
            stats(rs, &sig, p, ((window_s / rs.dt).round() as usize).max(1))
        })
        .collect();
    let th = fit_cv(
        &st,
        Scope::Global,
        &bounds,
        &states.iter().map(|s| s.dt).collect::<Vec<_>>(),
    )
    .theta_all;
    let t = nalgebra::DVector::from_row_slice(&th);
    let removed: f64 = st
        .iter()
        .flatten()
        .map(|x| 2.0 * t.dot(&x.b_in) - t.dot(&(&x.a * &t)))
        .sum();
    (th, removed)
}

/// The Gauss-Newton increment of each available base effect. Effects at
/// the energy scale are fitted jointly on 60 s means; those seen only at a
/// shorter scale (signal_delay) each at their own, where the 60 s means
/// would leave them undetermined.
fn increments(
    cat: &[Box<dyn Effect>],
    base: &[Run],
    cur: &Current,
    states: &[RunState],
    avail: &[usize],
) -> BTreeMap<usize, Vec<f64>> {
    let (slow, fast): (Vec<usize>, Vec<usize>) = avail.iter().partition(|&&j| cat[j].window_s() >= fit::BLOCK_S);
    let mut inc_of: BTreeMap<usize, Vec<f64>> = BTreeMap::new();
    // Too few windows to tell the slow parameters apart (a base run known
    // per phase only): fit the one that explains most, the others stay.
    let p_slow: usize = slow.iter().map(|&j| cat[j].params().len()).sum();
    let n_windows: usize = states
        .iter()
        .map(|rs| {
            let l = ((fit::BLOCK_S / rs.dt).round() as usize).max(1);
            (0..rs.chans.len())
                .map(|ci| fit::windows(rs, ci, l).len())
                .sum::<usize>()
        })
        .sum();
    let slow: Vec<usize> = if n_windows >= 3 * p_slow {
        slow
    } else {
        slow.iter()
            .map(|&j| (j, fit_group(cat, base, cur, states, &[j], fit::BLOCK_S).1))
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(j, _)| j)
            .into_iter()
            .collect()
    };
    let (th, _) = fit_group(cat, base, cur, states, &slow, fit::BLOCK_S);
    let mut off = 0;
    for &j in &slow {
        let np = cat[j].params().len();
        inc_of.insert(j, th[off..off + np].to_vec());
        off += np;
    }
    for &j in &fast {
        inc_of.insert(j, fit_group(cat, base, cur, states, &[j], cat[j].window_s()).0);
    }
    inc_of
}

/// Damped Gauss-Newton: take the step, halve it while the closed-loop
/// residual grows. Returns whether a step was accepted.
fn damped_step(
    inp: &Input<'_>,
    cfg: &Config,
    cat: &[Box<dyn Effect>],
    bw: &BTreeMap<Channel, f64>,
    inc_of: &BTreeMap<usize, Vec<f64>>,
    cur: &mut Current,
) -> Result<bool, GapError> {
    let sse_now = base_sse(&inp.base, &cur.sims, bw);
    let mut step = 1.0;
    for _ in 0..4 {
        let mut trial = cur.params.clone();
        for (&j, inc) in inc_of {
            let inc: Vec<f64> = inc.iter().map(|x| x * step).collect();
            match trial.iter_mut().find(|(i, _)| *i == j) {
                Some((_, v)) => v.iter_mut().zip(&inc).for_each(|(a, b)| *a += b),
                None => trial.push((j, inc)),
            }
        }
        let mut fx = RunEffects::default();
        for (j, v) in &trial {
            if let Some(r) = inp.base.first() {
                cat[*j].apply(v, r, &mut fx);
            }
        }
        let fxs = known_fx(&inp.base, &fx, cfg);
        let sims = replay_all(inp, &inp.base, &fxs)?;
        if base_sse(&inp.base, &sims, bw) < sse_now {
            *cur = Current {
                params: trial,
                fx,
                sims,
            };
            return Ok(true);
        }
        step *= 0.5;
    }
    Ok(false)
}
