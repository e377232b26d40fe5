//! The search for the free values: every point is judged by compiling the
//! strategy with those values and replaying it open loop on the fitting
//! runs. Decisions are discontinuous in the values, so the search is
//! derivative-free where they matter:
//! 1. each value is probed: a value that moves no engine decision but the
//!    machines' power is a *split* value, one that moves decisions a
//!    *decision* value, one that moves neither is not identifiable from
//!    these runs and keeps its prior;
//! 2. decision values: coordinate scans over their whole range (a coarse
//!    grid, then a fine one around the best), twice;
//! 3. split values: Levenberg–Marquardt on the power residual of the steps
//!    where the replica's engine state is the log's (the power is smooth,
//!    piecewise linear, in them), away from the log's gear changes (a sample
//!    that straddles a shift holds its torque interruption, which the
//!    replay cannot have);
//! 4. decision values again: Nelder–Mead (argmin) from the scanned point;
//! 5. settling: a decision value the runs do not pin (its cost stays flat
//!    over part of its range) is moved, within that flat part, towards its
//!    anchor: for a table cell the prior scaled by how the table's pinned
//!    cells moved, for a param its prior. Where the data cannot tell, a
//!    table keeps its prior's shape instead of where the search wandered.
//!    A pinned value goes to the middle of its narrow stretch that fits as
//!    well ([`fine_plateau`]): the searches stop at whichever end they
//!    reach first, and the middle is the point furthest from either end.
//!
//! Then each decision value's range that fits as well is taken as a
//! profile ([`profile`]), which the report gives.
//!
//! The result is never worse than the prior on the fitting runs: the best
//! point seen is kept, less what settling may give up (at most
//! [`SETTLE_COST`]) and what a split step may (it is judged on the split
//! fit's own residual, which leaves the shift samples out), and the prior
//! is taken instead if the end is worse than it.

use super::free::{calibration, table_span, Free, Target};
use super::guess::{self, Group};
use super::log_inputs::LogRun;
use super::metrics::{counted, near_shifts, near_transitions, smooth, Tally};
use super::replay::{replay, Decisions};
use crate::compile::{compile, CompileInput};
use crate::diag::SourceFile;
use crate::hcu::Calibration;
use crate::sema::hir::Program;
use crate::setup::Vehicle;
use crate::sim::Plant;
use std::cell::{Cell, RefCell};

/// Weight of the relative power error against the disagreement share.
pub const POWER_WEIGHT: f64 = 0.25;
const COARSE_POINTS: usize = 17;
const FINE_POINTS: usize = 9;
const SCAN_ROUNDS: usize = 3;
const LM_ITERS: usize = 6;
const NM_ITERS: u64 = 400;
/// Most first guesses taken one after the other (see [`first_guesses`]).
const GUESS_STEPS: usize = 8;
/// Least gain a first guess must bring, in seconds of decisions on the
/// fitting runs: the ±1 s around a start or stop within which its timing is
/// judged. Less is a sample or two that happen to sit at the guessed
/// number, not evidence for leaving the prior (see [`first_guesses`]).
const GUESS_MIN_GAIN_S: f64 = 2.0;

/// What a value was found to act on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Role {
    Decision,
    /// Moves the machines' power smoothly (fitted by least squares).
    Split,
    /// Moves the machines' power stepwise: a threshold on the split, e.g.
    /// a regen cut-off speed (scanned like a decision value).
    SplitThreshold,
    /// Moves nothing in these runs: keeps its prior.
    Unidentified,
}

/// One evaluated point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Score {
    pub disagreement: f64,
    pub power_error: f64,
}

impl Score {
    pub fn cost(&self) -> f64 {
        self.disagreement + POWER_WEIGHT * self.power_error
    }
    /// The score of a replay's tally.
    fn of(t: &Tally) -> Score {
        Score {
            disagreement: t.disagreement(),
            power_error: t.power_error(),
        }
    }
    const WORST: Score = Score {
        disagreement: 1.0,
        power_error: 10.0,
    };
}

/// The identification problem: strategy, vehicle, free values, runs.
pub struct Problem<'a> {
    pub strategy: &'a SourceFile,
    pub vehicle: &'a Vehicle,
    pub base: &'a Calibration,
    pub plant: &'a Plant,
    pub program: &'a Program,
    pub free: &'a [Free],
    pub dt_s: f64,
    pub runs: &'a [LogRun],
    /// Per run, the steps that count (`None`: all).
    pub masks: Vec<Option<Vec<bool>>>,
    bufs: RefCell<Vec<Decisions>>,
    pub evaluations: RefCell<usize>,
    /// The cost leaves the samples around gear changes out of the power
    /// comparison (set when a split threshold is among the free values).
    guard_shifts: Cell<bool>,
}

impl<'a> Problem<'a> {
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        strategy: &'a SourceFile,
        vehicle: &'a Vehicle,
        base: &'a Calibration,
        plant: &'a Plant,
        program: &'a Program,
        free: &'a [Free],
        dt_s: f64,
        runs: &'a [LogRun],
        masks: Vec<Option<Vec<bool>>>,
    ) -> Problem<'a> {
        let bufs = runs.iter().map(|r| Decisions::with_capacity(r.n())).collect();
        Problem {
            strategy,
            vehicle,
            base,
            plant,
            program,
            free,
            dt_s,
            runs,
            masks,
            bufs: RefCell::new(bufs),
            evaluations: RefCell::new(0),
            guard_shifts: Cell::new(false),
        }
    }

    /// The compiled strategy's VM with the free values at `x`, or `None`
    /// when that point does not compile (e.g. a table made non-monotone
    /// where the strategy needs it: such a point is simply not taken).
    pub fn vm_at(&self, x: &[f64]) -> Option<crate::vm::Vm> {
        let cal = calibration(self.program, self.free, x, self.base);
        let input = CompileInput::new(self.strategy, Some(self.vehicle.context_with(&cal)), self.dt_s);
        compile(&input).ok().map(|c| c.vm())
    }

    /// Replay every run at `x`; the decisions stay in the buffers.
    fn run_all(&self, x: &[f64]) -> Option<Tally> {
        *self.evaluations.borrow_mut() += 1;
        let mut vm = self.vm_at(x)?;
        let mut bufs = self.bufs.borrow_mut();
        let mut t = Tally::for_cost();
        t.shift_guard = self.guard_shifts.get();
        for (i, log) in self.runs.iter().enumerate() {
            replay(&mut vm, self.plant, log, &mut bufs[i]);
            t.add_with(log, &bufs[i], self.masks[i].as_deref(), true);
        }
        Some(t)
    }

    pub fn score(&self, x: &[f64]) -> Score {
        self.run_all(x).map_or(Score::WORST, |t| Score::of(&t))
    }

    /// Engine decisions of every counted step at `x` (for the probe).
    fn decisions(&self, x: &[f64]) -> Option<(Vec<bool>, Vec<f64>)> {
        self.run_all(x)?;
        let bufs = self.bufs.borrow();
        let mut on = Vec::new();
        let mut p = Vec::new();
        // Only the counted steps: a held-out step must not decide a role.
        for (b, m) in bufs.iter().zip(&self.masks) {
            for k in 0..b.engine_on.len() {
                if counted(m.as_deref(), k) {
                    on.push(b.engine_on[k]);
                    p.push(b.machine_power_w[k]);
                }
            }
        }
        Some((on, p))
    }

    /// Power residuals (replica − log, over the log's power RMS) of the steps
    /// in `keep`, each the mean over the kept steps within ±2.5 s (a 1 Hz log
    /// samples the split's one-step transients at random; averaging only
    /// over kept steps keeps the other steps' errors out).
    fn residuals(&self, x: &[f64], keep: &[bool], scale: f64) -> Option<(Score, Vec<f64>)> {
        let t = self.run_all(x)?;
        Some((Score::of(&t), self.buffered_residuals(keep, scale)))
    }

    /// [`Problem::residuals`] of the replays now in the buffers.
    fn buffered_residuals(&self, keep: &[bool], scale: f64) -> Vec<f64> {
        let bufs = self.bufs.borrow();
        let mut r = Vec::with_capacity(keep.len());
        let mut j = 0;
        let (mut num, mut den) = (Vec::new(), Vec::new());
        for (log, b) in self.runs.iter().zip(bufs.iter()) {
            let Some(mp) = &log.machine_power_w else { continue };
            let n = log.n();
            let kept = &keep[j..j + n];
            let e: Vec<f64> = (0..n)
                .map(|k| if kept[k] { b.machine_power_w[k] - mp[k] } else { 0.0 })
                .collect();
            let w: Vec<f64> = kept.iter().map(|&k| if k { 1.0 } else { 0.0 }).collect();
            smooth(&e, log.dt_s, &mut num);
            smooth(&w, log.dt_s, &mut den);
            for k in 0..n {
                if kept[k] {
                    r.push(num[k] / den[k].max(1e-12) / scale);
                }
            }
            j += n;
        }
        r
    }

    fn span_of(&self, f: &Free) -> (f64, f64) {
        let ts = match f.target {
            Target::Cell { table, .. } => table_span(self.program, table),
            Target::Param(_) => 0.0,
        };
        f.scan_range(ts)
    }
}

/// Outcome of the search.
#[derive(Clone, Debug)]
pub struct Found {
    pub x: Vec<f64>,
    pub roles: Vec<Role>,
    /// Standard error of each split value (∞ where not estimated), SI.
    pub std_error: Vec<f64>,
    /// Spread of each split value between the fitting runs (leave-one-run-out
    /// jackknife; ∞ where not estimated), SI.
    pub run_spread: Vec<f64>,
    /// For each decision value (and split threshold), the range of its
    /// scan grid whose cost stays within [`PLATEAU_COST`] of the best, its
    /// ends [`sharpened`], the values it trades with scanned again
    /// ([`profile`]): how well the runs pin it. SI.
    pub plausible: Vec<Option<(f64, f64)>>,
    /// For each value, the values that moved to make up for it at the
    /// widened ends of its `plausible` range (indices; empty where the
    /// profile did not widen it).
    pub trades_with: Vec<Vec<usize>>,
    pub prior: Score,
    pub best: Score,
    pub evaluations: usize,
    /// The first guesses the search started from.
    pub first_guesses: Vec<Taken>,
}

/// Probe each value by ±10 % of its range and at its ends: what does it
/// move? A value that moves only the power is tried at half the step too:
/// where each step's change halves with it, the value acts smoothly (a
/// torque); where the steps change fully or not at all, it is a threshold.
fn probe(pb: &Problem, x0: &[f64]) -> Vec<Role> {
    let Some((on0, p0)) = pb.decisions(x0) else {
        return vec![Role::Unidentified; x0.len()];
    };
    (0..x0.len())
        .map(|i| {
            let (lo, hi) = pb.span_of(&pb.free[i]);
            let d = 0.1 * (hi - lo);
            let mut role = Role::Unidentified;
            for to in [x0[i] + d, x0[i] - d, lo, hi] {
                let mut x = x0.to_vec();
                x[i] = to.clamp(lo, hi);
                if x[i] == x0[i] {
                    continue;
                }
                let Some((on, p)) = pb.decisions(&x) else { continue };
                if on != on0 {
                    return Role::Decision;
                }
                if p.iter().zip(&p0).any(|(a, b)| (a - b).abs() > 1e-6) {
                    role = Role::Split;
                }
            }
            if role == Role::Split && stepwise(pb, x0, &p0, i, d, lo, hi) {
                role = Role::SplitThreshold;
            }
            role
        })
        .collect()
}

/// Whether value `i` changes the power stepwise (see [`probe`]).
fn stepwise(pb: &Problem, x0: &[f64], p0: &[f64], i: usize, d: f64, lo: f64, hi: f64) -> bool {
    let s = if x0[i] + d <= hi { 1.0 } else { -1.0 };
    let at = |h: f64| {
        let mut x = x0.to_vec();
        x[i] = (x0[i] + s * h).clamp(lo, hi);
        pb.decisions(&x).map(|(_, p)| p)
    };
    let (Some(full), Some(half)) = (at(d), at(0.5 * d)) else {
        return false;
    };
    let (mut moved, mut halved) = (0usize, 0usize);
    for k in 0..p0.len() {
        let df = full[k] - p0[k];
        if df.abs() <= 1.0 {
            continue;
        }
        moved += 1;
        let dh = half[k] - p0[k];
        halved += ((dh - 0.5 * df).abs() < 0.25 * df.abs()) as usize;
    }
    moved > 0 && 2 * halved < moved
}

/// Point `k` of `n` equally spaced over `[lo, hi]` (the scans' grids).
fn grid_point(lo: f64, hi: f64, k: usize, n: usize) -> f64 {
    (lo + (hi - lo) * k as f64 / (n - 1) as f64).min(hi)
}

/// One coordinate scan of value `i` over `[lo, hi]` with `n` points.
fn scan(pb: &Problem, x: &mut [f64], best: &mut Score, i: usize, lo: f64, hi: f64, n: usize) {
    let x_keep = x[i];
    let mut arg = x_keep;
    for k in 0..n {
        let v = grid_point(lo, hi, k, n);
        x[i] = v;
        let s = pb.score(x);
        // Ties go to the point nearer the prior (no drift on a plateau).
        let nearer = (v - pb.free[i].prior).abs() < (arg - pb.free[i].prior).abs();
        if s.cost() < best.cost() - 1e-12 || ((s.cost() - best.cost()).abs() <= 1e-12 && nearer) {
            *best = s;
            arg = v;
        }
    }
    x[i] = arg;
}

fn coordinate_scans(pb: &Problem, x: &mut [f64], best: &mut Score, which: &[usize]) {
    for _ in 0..SCAN_ROUNDS {
        for &i in which {
            let (lo, hi) = pb.span_of(&pb.free[i]);
            scan(pb, x, best, i, lo, hi, COARSE_POINTS);
            let step = (hi - lo) / (COARSE_POINTS - 1) as f64;
            let (a, b) = ((x[i] - step).max(lo), (x[i] + step).min(hi));
            scan(pb, x, best, i, a, b, FINE_POINTS);
        }
    }
}

/// A split value counts as identified when its standard error is below
/// this share of its scan range (else it keeps its prior).
pub const SPLIT_SE_SHARE: f64 = 0.05;

/// Levenberg–Marquardt on the split values; returns the standard error of
/// each and the spread between the fitting runs ([`jackknife`]), same order
/// as `which`, ∞ where the runs hold no information.
fn lm(pb: &Problem, x: &mut [f64], best: &mut Score, which: &[usize]) -> (Vec<f64>, Vec<f64>) {
    let m = which.len();
    let mut se = vec![f64::INFINITY; m];
    let mut spread = vec![f64::INFINITY; m];
    if m == 0 || pb.runs.iter().all(|r| r.machine_power_w.is_none()) {
        return (se, spread);
    }
    let mut mu = 1e-3;
    for it in 0..=LM_ITERS {
        let Some(t) = pb.run_all(x) else { return (se, spread) };
        let scale = t.finish().machine_power_rms_w.unwrap_or(1.0).max(1.0);
        // Keep the steps where both engine states agree (the split is then
        // comparable), away from the log's starts and stops.
        let keep: Vec<bool> = {
            let bufs = pb.bufs.borrow();
            pb.runs
                .iter()
                .zip(bufs.iter())
                .zip(&pb.masks)
                .filter(|((l, _), _)| l.machine_power_w.is_some())
                .flat_map(|((l, b), m)| {
                    let near = near_transitions(&l.engine_on, l.dt_s);
                    let shifting = near_shifts(l);
                    (0..l.n())
                        .map(move |k| {
                            let counted = counted(m.as_deref(), k);
                            counted && l.engine_on[k] == b.engine_on[k] && !near[k] && !shifting[k]
                        })
                        .collect::<Vec<_>>()
                })
                .collect()
        };
        // The buffers hold the replays at x: no second replay for r0.
        let r0 = pb.buffered_residuals(&keep, scale);
        let mut jac = nalgebra::DMatrix::<f64>::zeros(r0.len(), m);
        for (c, &i) in which.iter().enumerate() {
            let (lo, hi) = pb.span_of(&pb.free[i]);
            let h = 0.01 * (hi - lo).max(1e-9);
            let mut xp = x.to_vec();
            xp[i] = if x[i] + h <= hi { x[i] + h } else { x[i] - h };
            let dh = xp[i] - x[i];
            let Some((_, rp)) = pb.residuals(&xp, &keep, scale) else {
                continue;
            };
            if rp.len() != r0.len() {
                continue;
            }
            for k in 0..r0.len() {
                jac[(k, c)] = (rp[k] - r0[k]) / dh;
            }
        }
        let r = nalgebra::DVector::from_vec(r0);
        let jtj = jac.transpose() * &jac;
        // Standard errors at this point: residual variance times the
        // diagonal of (JᵀJ)⁻¹, with the samples of one averaging window
        // counted as one (they are not independent).
        // The residual variance over the steps some split value acts on
        // (the others say nothing of them).
        let (mut ss, mut active) = (0.0, 0usize);
        for k in 0..r.len() {
            if (0..m).any(|c| jac[(k, c)] != 0.0) {
                ss += r[k] * r[k];
                active += 1;
            }
        }
        let dof = (active as f64 - m as f64).max(1.0);
        let window = (super::metrics::POWER_WINDOW_S / pb.dt_s).max(1.0);
        let s2 = ss / dof * window;
        let mut reg = jtj.clone();
        for d in 0..m {
            reg[(d, d)] += 1e-12;
        }
        if let Some(inv) = reg.try_inverse() {
            for c in 0..m {
                se[c] = (s2 * inv[(c, c)]).max(0.0).sqrt();
                if !se[c].is_finite() || jtj[(c, c)] <= 1e-12 {
                    se[c] = f64::INFINITY;
                }
            }
        }
        spread = jackknife(&jac, &r, &run_rows(pb, &keep));
        if it == LM_ITERS {
            break;
        }
        let g = jac.transpose() * &r;
        let mut improved = false;
        for _ in 0..6 {
            let mut a = jtj.clone();
            for d in 0..m {
                a[(d, d)] += mu * jtj[(d, d)].max(1e-12);
            }
            let Some(step) = a.lu().solve(&(-&g)) else { break };
            let mut xn = x.to_vec();
            for (c, &i) in which.iter().enumerate() {
                let (lo, hi) = pb.span_of(&pb.free[i]);
                xn[i] = (x[i] + step[c]).clamp(lo, hi);
            }
            // Judged on the least-squares objective itself: the search's
            // cost also counts the samples around shifts, which the fit
            // leaves out on purpose.
            let better = pb.residuals(&xn, &keep, scale).filter(|(_, rn)| {
                rn.len() == r.len() && rn.iter().map(|v| v * v).sum::<f64>() < r.norm_squared() - 1e-15
            });
            if let Some((s, _)) = better {
                *best = s;
                x.copy_from_slice(&xn);
                mu = (mu * 0.3).max(1e-9);
                improved = true;
                break;
            }
            mu *= 10.0;
        }
        if !improved {
            break;
        }
    }
    (se, spread)
}

/// The groups the jackknife leaves out, as numbers of consecutive kept rows
/// in the order `residuals` lists them: each run with a logged machine
/// power; with fewer than three such runs, four equal blocks of time
/// instead (one long test says more about its phases than about noise).
fn run_rows(pb: &Problem, keep: &[bool]) -> Vec<usize> {
    let mut out = Vec::new();
    let mut j = 0;
    for log in pb.runs.iter().filter(|l| l.machine_power_w.is_some()) {
        let n = log.n();
        out.push(keep[j..j + n].iter().filter(|&&k| k).count());
        j += n;
    }
    if out.len() < 3 {
        let total: usize = out.iter().sum();
        out = (0..JACK_BLOCKS)
            .map(|b| (b + 1) * total / JACK_BLOCKS - b * total / JACK_BLOCKS)
            .collect();
    }
    out
}

/// Blocks of time the jackknife uses when there are fewer than three runs.
const JACK_BLOCKS: usize = 4;

/// Leave-one-run-out jackknife of the split values, linearised at the
/// present point: for each run left out, the Gauss–Newton step the other
/// runs ask for; the spread of those steps is what the runs disagree on
/// (a misfit between model and car that the residual variance of one fit
/// does not show). Per column, only the runs whose leaving out leaves the
/// column informed count; fewer than three such: ∞.
fn jackknife(jac: &nalgebra::DMatrix<f64>, r: &nalgebra::DVector<f64>, rows: &[usize]) -> Vec<f64> {
    let m = jac.ncols();
    let mut samples: Vec<Vec<f64>> = vec![Vec::new(); m];
    let mut start = 0;
    for &n in rows {
        let (lo, hi) = (start, start + n);
        start = hi;
        let others: Vec<usize> = (0..jac.nrows()).filter(|&k| k < lo || k >= hi).collect();
        let jo = jac.select_rows(&others);
        let ro = r.select_rows(&others);
        let a = jo.transpose() * &jo;
        let cols: Vec<usize> = (0..m).filter(|&c| a[(c, c)] > 1e-12).collect();
        if cols.is_empty() {
            continue;
        }
        let ac = a.select_rows(&cols).select_columns(&cols);
        let g = (jo.transpose() * &ro).select_rows(&cols);
        let Some(step) = ac.lu().solve(&(-g)) else { continue };
        for (k, &c) in cols.iter().enumerate() {
            if step[k].is_finite() {
                samples[c].push(step[k]);
            }
        }
    }
    samples
        .iter()
        .map(|v| {
            let n = v.len() as f64;
            if v.len() < 3 {
                return f64::INFINITY;
            }
            let mean = v.iter().sum::<f64>() / n;
            ((n - 1.0) / n * v.iter().map(|x| (x - mean).powi(2)).sum::<f64>()).sqrt()
        })
        .collect()
}

/// Fit the split values; those the runs do not determine (standard error
/// above [`SPLIT_SE_SHARE`] of their range) go back to their prior, marked
/// unidentified, and the rest are fitted again without them.
fn fit_split(
    pb: &Problem,
    x: &mut [f64],
    best: &mut Score,
    roles: &mut [Role],
    se_out: &mut [f64],
    spread_out: &mut [f64],
) {
    let mut which: Vec<usize> = (0..x.len()).filter(|&i| roles[i] == Role::Split).collect();
    for _ in 0..3 {
        let (se, spread) = lm(pb, x, best, &which);
        let weak: Vec<usize> = which
            .iter()
            .zip(&se)
            .filter(|(&i, &e)| {
                let (lo, hi) = pb.span_of(&pb.free[i]);
                e > SPLIT_SE_SHARE * (hi - lo)
            })
            .map(|(&i, _)| i)
            .collect();
        for ((&i, &e), &d) in which.iter().zip(&se).zip(&spread) {
            se_out[i] = e;
            spread_out[i] = d;
        }
        if weak.is_empty() {
            return;
        }
        for &i in &weak {
            x[i] = pb.free[i].prior;
            roles[i] = Role::Unidentified;
        }
        which.retain(|i| !weak.contains(i));
        *best = pb.score(x);
    }
}

struct NmCost<'p, 'a> {
    pb: &'p Problem<'a>,
    x: Vec<f64>,
    which: Vec<usize>,
}

impl argmin::core::CostFunction for NmCost<'_, '_> {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, p: &Vec<f64>) -> Result<f64, argmin::core::Error> {
        let mut x = self.x.clone();
        for (c, &i) in self.which.iter().enumerate() {
            let (lo, hi) = self.pb.span_of(&self.pb.free[i]);
            x[i] = p[c].clamp(lo, hi);
        }
        Ok(self.pb.score(&x).cost())
    }
}

/// Nelder–Mead over the decision values from the scanned point.
fn refine(pb: &Problem, x: &mut [f64], best: &mut Score, which: &[usize]) {
    if which.is_empty() {
        return;
    }
    let start: Vec<f64> = which.iter().map(|&i| x[i]).collect();
    let mut simplex = vec![start.clone()];
    for (c, &i) in which.iter().enumerate() {
        let (lo, hi) = pb.span_of(&pb.free[i]);
        let mut v = start.clone();
        let d = 0.04 * (hi - lo);
        v[c] = if v[c] + d <= hi { v[c] + d } else { v[c] - d };
        simplex.push(v);
    }
    let cost = NmCost {
        pb,
        x: x.to_vec(),
        which: which.to_vec(),
    };
    let Ok(solver) = argmin::solver::neldermead::NelderMead::new(simplex).with_sd_tolerance(1e-7) else {
        return;
    };
    let Ok(res) = argmin::core::Executor::new(cost, solver)
        .configure(|s| s.max_iters(NM_ITERS))
        .run()
    else {
        return;
    };
    let Some(p) = res.state().best_param.clone() else {
        return;
    };
    let mut xn = x.to_vec();
    for (c, &i) in which.iter().enumerate() {
        let (lo, hi) = pb.span_of(&pb.free[i]);
        xn[i] = p[c].clamp(lo, hi);
    }
    let s = pb.score(&xn);
    if s.cost() < best.cost() - 1e-12 {
        *best = s;
        x.copy_from_slice(&xn);
    }
}

/// A cost within this of the best counts as equally good (0.1 % of the
/// samples' decisions) for the plausible ranges.
pub const PLATEAU_COST: f64 = 0.001;

/// The plausible range of value `i` at the result `x` (see [`Found::plausible`]).
fn plateau(pb: &Problem, x: &[f64], best: &Score, i: usize) -> (f64, f64) {
    let (lo, hi) = pb.span_of(&pb.free[i]);
    let mut xi = x.to_vec();
    let (mut a, mut b) = (x[i], x[i]);
    for k in 0..COARSE_POINTS {
        let v = grid_point(lo, hi, k, COARSE_POINTS);
        xi[i] = v;
        if pb.score(&xi).cost() <= best.cost() + PLATEAU_COST {
            a = a.min(v);
            b = b.max(v);
        }
    }
    (a, b)
}

/// A plausible range narrower than this share of the scan range pins its
/// value: its table's other cells follow how it moved.
pub const PINNED_SHARE: f64 = 0.2;
/// How much cost settling may give up on the fitting runs (0.05 % of the
/// decisions): a simpler calibration that fits within it is preferred.
pub const SETTLE_COST: f64 = 0.0005;

/// Where settling moves decision value `i` to, if the runs allow: a table
/// cell's prior times the median ratio fitted / prior of its table's pinned
/// cells (1 without any), a param's prior.
fn anchors(pb: &Problem, x: &[f64], plausible: &[Option<(f64, f64)>]) -> Vec<f64> {
    let ratio = |table: usize| -> f64 {
        let mut r: Vec<f64> = (0..x.len())
            .filter(|&j| matches!(pb.free[j].target, Target::Cell { table: t, .. } if t == table))
            .filter_map(|j| {
                let (a, b) = plausible[j]?;
                let (lo, hi) = pb.span_of(&pb.free[j]);
                let prior = pb.free[j].prior;
                ((b - a) <= PINNED_SHARE * (hi - lo) && prior.abs() > 1e-12).then(|| x[j] / prior)
            })
            .collect();
        if r.is_empty() {
            return 1.0;
        }
        r.sort_by(f64::total_cmp);
        let n = r.len();
        if n % 2 == 1 {
            r[n / 2]
        } else {
            0.5 * (r[n / 2 - 1] + r[n / 2])
        }
    };
    pb.free
        .iter()
        .map(|f| match f.target {
            Target::Cell { table, .. } => f.prior * ratio(table),
            Target::Param(_) => f.prior,
        })
        .collect()
}

/// Settling (step 5 of the module's list): each unpinned decision value in
/// turn goes to its anchor clamped into its plausible range, each pinned one
/// to the middle of its fine plateau, kept when the
/// cost stays within [`SETTLE_COST`] of the search's best. Returns the
/// plausible ranges at `x` when nothing moved (they are then still valid).
fn settle(pb: &Problem, x: &mut [f64], best: &mut Score, decision: &[usize]) -> Option<Vec<Option<(f64, f64)>>> {
    let plausible = plausible_ranges(pb, x, best, decision);
    let anchor = anchors(pb, x, &plausible);
    let limit = best.cost() + SETTLE_COST;
    let mut moved = false;
    for &i in decision {
        let Some((a, b)) = plausible[i] else { continue };
        let (lo, hi) = pb.span_of(&pb.free[i]);
        let pinned = (b - a) <= PINNED_SHARE * (hi - lo);
        let to = if pinned {
            let (fa, fb) = fine_plateau(pb, x, *best, i);
            0.5 * (fa + fb)
        } else {
            anchor[i].clamp(a, b)
        };
        if (to - x[i]).abs() <= 1e-12 * x[i].abs().max(1.0) {
            continue;
        }
        let mut xn = x.to_vec();
        xn[i] = to;
        let s = pb.score(&xn);
        if s.cost() <= limit {
            x[i] = to;
            *best = s;
            moved = true;
        }
    }
    (!moved).then_some(plausible)
}

/// The ends of value `i`'s stretch around `x[i]` that fits as well (within
/// [`PLATEAU_COST`] of `best`): from `x[i]` outward in coarse grid steps to
/// the first that no longer fits, then [`sharpen`]ed.
fn fine_plateau(pb: &Problem, x: &[f64], best: Score, i: usize) -> (f64, f64) {
    let Some((lo, hi, step)) = coarse_grid(pb, i) else {
        return (x[i], x[i]);
    };
    let limit = best.cost() + PLATEAU_COST;
    let mut xi = x.to_vec();
    let mut end = |dir: f64| {
        let mut inside = x[i];
        loop {
            let next = (inside + dir * step).clamp(lo, hi);
            if next == inside {
                return inside;
            }
            xi[i] = next;
            if pb.score(&xi).cost() > limit {
                return sharpen(pb, &mut xi, i, limit, inside, next);
            }
            inside = next;
        }
    };
    let a = end(-1.0);
    let b = end(1.0);
    (a, b)
}

/// Value `i`'s scan range and the step of its coarse grid; `None` where
/// the range gives no usable step.
fn coarse_grid(pb: &Problem, i: usize) -> Option<(f64, f64, f64)> {
    let (lo, hi) = pb.span_of(&pb.free[i]);
    let step = (hi - lo) / (COARSE_POINTS - 1) as f64;
    (step.is_finite() && step > 0.0).then_some((lo, hi, step))
}

/// Six halvings between a point of value `i` that fits within `limit`
/// (`inside`) and one that does not (`outside`), the other values as in
/// `xi`: the last point that fits, to 1/64 of their distance.
fn sharpen(pb: &Problem, xi: &mut [f64], i: usize, limit: f64, mut inside: f64, mut outside: f64) -> f64 {
    for _ in 0..6 {
        let mid = 0.5 * (inside + outside);
        xi[i] = mid;
        if pb.score(xi).cost() <= limit {
            inside = mid;
        } else {
            outside = mid;
        }
    }
    inside
}

/// Each one-at-a-time range with its ends sharpened towards the coarse
/// grid point beyond them, where that point does not fit: the grid alone
/// shows a stretch narrower than its step as a single point.
fn sharpened(pb: &Problem, x: &[f64], best: &Score, ranges: Vec<Option<(f64, f64)>>) -> Vec<Option<(f64, f64)>> {
    let limit = best.cost() + PLATEAU_COST;
    ranges
        .into_iter()
        .enumerate()
        .map(|(i, r)| {
            let (a, b) = r?;
            let Some((lo, hi, step)) = coarse_grid(pb, i) else {
                return Some((a, b));
            };
            let mut xi = x.to_vec();
            let mut end = |inside: f64, dir: f64| {
                let outside = (inside + dir * step).clamp(lo, hi);
                xi[i] = outside;
                if outside == inside || pb.score(&xi).cost() <= limit {
                    return inside;
                }
                sharpen(pb, &mut xi, i, limit, inside, outside)
            };
            let a = end(a, -1.0);
            let b = end(b, 1.0);
            Some((a, b))
        })
        .collect()
}

/// The plausible range of each decision value at `x` (`None` for the others).
fn plausible_ranges(pb: &Problem, x: &[f64], best: &Score, decision: &[usize]) -> Vec<Option<(f64, f64)>> {
    (0..x.len())
        .map(|i| decision.contains(&i).then(|| plateau(pb, x, best, i)))
        .collect()
}

/// How many coarse scan steps beyond the one-at-a-time range the profile
/// tries in turn, each side (doubling: a value traded off far needs few
/// points to show it).
const PROFILE_STEPS: [usize; 5] = [1, 2, 4, 8, 16];

/// The plausible range of value `i` as a profile: [`plateau`]'s range,
/// widened to each point of `i`'s scan grid beyond it at which the other
/// decision values, scanned again one at a time from the point before,
/// bring the cost back within [`PLATEAU_COST`] of the best. Two values
/// that trade off (a hysteresis factor on a threshold table and the
/// table's cell: the factor up, the cell down, the same stop speed) each
/// fit as well over the stretch the other can make up for; held at the
/// result, each looks pinned. Walks outward and stops at the first point
/// that no longer fits.
fn profile(pb: &Problem, x: &[f64], best: &Score, i: usize, decision: &[usize], (a, b): (f64, f64)) -> Profile {
    let (lo, hi) = pb.span_of(&pb.free[i]);
    let step = (hi - lo) / (COARSE_POINTS - 1) as f64;
    let held = Profile {
        range: (a, b),
        with: Vec::new(),
    };
    if step.is_nan() || step <= 0.0 {
        return held;
    }
    let limit = best.cost() + PLATEAU_COST;
    let partners: Vec<usize> = decision
        .iter()
        .copied()
        .filter(|&j| j != i && trades_with(pb, i, j))
        .collect();
    if partners.is_empty() {
        return held;
    }
    let mut ends = [a, b];
    let mut with = Vec::new();
    for (side, dir) in [(0, -1.0), (1, 1.0)] {
        let from = ends[side];
        let mut xp = x.to_vec();
        for k in PROFILE_STEPS {
            let v = (from + dir * step * k as f64).clamp(lo, hi);
            if (v - ends[side]) * dir <= 0.0 {
                break; // the range already reaches the end of the scan
            }
            xp[i] = v;
            if !refits(pb, &mut xp, &partners, limit) {
                break;
            }
            ends[side] = v;
            with.extend(partners.iter().copied().filter(|&j| xp[j] != x[j]));
        }
    }
    with.sort_unstable();
    with.dedup();
    Profile {
        range: (ends[0], ends[1]),
        with,
    }
}

/// A value's range that fits as well, as a profile, and the values that
/// moved to make up for it there (free value indices).
#[derive(Clone, Debug)]
struct Profile {
    range: (f64, f64),
    with: Vec<usize>,
}

/// Whether value `j` is re-scanned in value `i`'s profile. A param (a
/// factor, a window, a budget) acts on many decisions at once and can make
/// up for a move of any value; a table cell is made up for by the params
/// and by its neighbours in its table (one breakpoint away along one
/// axis), which share the stretch of the input the threshold is
/// interpolated over. Every cell for every cell would grow with the square
/// of a table's size (V2's twelve cells: 3.6 times the search's own
/// evaluations).
fn trades_with(pb: &Problem, i: usize, j: usize) -> bool {
    match (pb.free[i].target, pb.free[j].target) {
        (Target::Param(_), _) | (_, Target::Param(_)) => true,
        (Target::Cell { table: ti, cell: ci }, Target::Cell { table: tj, cell: cj }) => {
            if ti != tj {
                return false;
            }
            // Row-major: the last axis runs fastest.
            let (mut a, mut b, mut apart) = (ci, cj, 0);
            for axis in pb.program.tables[ti].axes.iter().rev() {
                let n = axis.points.len().max(1);
                apart += (a % n).abs_diff(b % n);
                (a, b) = (a / n, b / n);
            }
            apart == 1
        }
    }
}

/// Whether scanning the `partners` one at a time from `x` (each over its
/// coarse grid, keeping the best point) reaches a cost within `limit`;
/// stops as soon as it does. `x` ends at the best point found.
fn refits(pb: &Problem, x: &mut [f64], partners: &[usize], limit: f64) -> bool {
    let mut best = pb.score(x).cost();
    if best <= limit {
        return true;
    }
    for &j in partners {
        let (lo, hi) = pb.span_of(&pb.free[j]);
        let keep = x[j];
        let mut arg = keep;
        for k in 0..COARSE_POINTS {
            let v = grid_point(lo, hi, k, COARSE_POINTS);
            if v == keep {
                continue;
            }
            x[j] = v;
            let c = pb.score(x).cost();
            if c < best {
                best = c;
                arg = v;
                if c <= limit {
                    return true;
                }
            }
        }
        x[j] = arg;
    }
    false
}

/// The one-at-a-time ranges `held` widened as profiles (see [`profile`]):
/// what the report gives.
fn profiles(
    pb: &Problem,
    x: &[f64],
    best: &Score,
    decision: &[usize],
    held: &[Option<(f64, f64)>],
) -> Vec<Option<Profile>> {
    held.iter()
        .enumerate()
        .map(|(i, r)| r.map(|r| profile(pb, x, best, i, decision, r)))
        .collect()
}

/// A first guess the search started from (`guess`).
#[derive(Clone, Debug, PartialEq)]
pub struct Taken {
    /// The param or table.
    pub name: String,
    pub source: String,
    /// (free value index, SI value).
    pub values: Vec<(usize, f64)>,
}

/// Move `x` to the data's first guesses where they fit the runs.
/// 1. A group whose candidates all leave the cost exactly as it is at the
///    prior takes the first of them: a value the prior masks (a CD budget
///    never reached because a SOC threshold switches first) takes the
///    data's number, so that it acts once the value masking it has moved.
/// 2. Best first: every candidate is tried from the current point and the
///    one that lowers the cost most is taken, as long as one lowers it by
///    more than [`PLATEAU_COST`] (a smaller gain is what the report calls
///    "fits as well", and the data's numbers are not preferred to the
///    prior on that) and by more than [`GUESS_MIN_GAIN_S`] of the counted
///    time: on a short log 0.1 % is less than one sample, and a guess that
///    places a threshold on the one start it explains fits that start, not
///    the car.
fn first_guesses(pb: &Problem, x: &mut [f64], best: &mut Score, groups: &[Group]) -> Vec<Taken> {
    let counted_s: f64 = pb
        .runs
        .iter()
        .zip(&pb.masks)
        .map(|(l, m)| (0..l.n()).filter(|&k| counted(m.as_deref(), k)).count() as f64 * l.dt_s)
        .sum();
    let min_gain = PLATEAU_COST.max(GUESS_MIN_GAIN_S / counted_s.max(f64::MIN_POSITIVE));
    let mut taken: Vec<Taken> = Vec::new();
    let point = |x: &[f64], c: &guess::Candidate| {
        let mut xn = x.to_vec();
        for &(i, v) in &c.values {
            let (lo, hi) = pb.span_of(&pb.free[i]);
            xn[i] = v.clamp(lo, hi);
        }
        xn
    };
    // A later guess for a group replaces what it sets and keeps the
    // earlier one's other cells (both stay in `x`).
    let take = |x: &mut [f64], xn: Vec<f64>, g: &Group, c: &guess::Candidate, taken: &mut Vec<Taken>| {
        for t in taken.iter_mut() {
            t.values.retain(|&(i, _)| c.values.iter().all(|&(j, _)| j != i));
        }
        taken.retain(|t| !t.values.is_empty());
        taken.push(Taken {
            name: g.name.clone(),
            source: c.source.clone(),
            values: c.values.iter().map(|&(i, _)| (i, xn[i])).collect(),
        });
        x.copy_from_slice(&xn);
    };
    for g in groups {
        if !g.members.iter().all(|&i| x[i] == pb.free[i].prior) {
            continue;
        }
        let moves: Vec<(&guess::Candidate, Vec<f64>)> = g
            .candidates
            .iter()
            .map(|c| (c, point(x, c)))
            .filter(|(_, xn)| xn != x)
            .collect();
        if moves.iter().all(|(_, xn)| pb.score(xn).cost() == best.cost()) {
            if let Some((c, xn)) = moves.into_iter().next() {
                take(x, xn, g, c, &mut taken);
            }
        }
    }
    for _ in 0..GUESS_STEPS {
        let mut top: Option<(Score, Vec<f64>, &Group, &guess::Candidate)> = None;
        for g in groups {
            for c in &g.candidates {
                let xn = point(x, c);
                if xn == x {
                    continue;
                }
                let s = pb.score(&xn);
                if s.cost() < best.cost() - min_gain && top.as_ref().is_none_or(|t| s.cost() < t.0.cost()) {
                    top = Some((s, xn, g, c));
                }
            }
        }
        let Some((s, xn, g, c)) = top else { break };
        *best = s;
        take(x, xn, g, c, &mut taken);
    }
    taken
}

/// Run the whole search from the priors, or with `from_data` from the
/// data's first guesses where they fit better (`guess`).
pub fn search(pb: &Problem, from_data: bool) -> Found {
    let prior_x: Vec<f64> = pb.free.iter().map(|f| f.prior).collect();
    let mut x = prior_x.clone();
    let groups = if from_data {
        guess::candidates(pb.program, pb.free, pb.runs, &pb.masks)
    } else {
        Vec::new()
    };
    let mut first_guesses = if groups.is_empty() {
        Vec::new()
    } else {
        let mut start = pb.score(&x);
        first_guesses(pb, &mut x, &mut start, &groups)
    };
    let mut roles = probe(pb, &x);
    // What these runs cannot identify keeps its prior, guessed or not.
    for (i, f) in pb.free.iter().enumerate() {
        if roles[i] == Role::Unidentified {
            x[i] = f.prior;
        }
    }
    for t in &mut first_guesses {
        t.values.retain(|&(i, _)| roles[i] != Role::Unidentified);
    }
    first_guesses.retain(|t| !t.values.is_empty());
    pb.guard_shifts.set(roles.contains(&Role::SplitThreshold));
    let prior = pb.score(&prior_x);
    // The guesses were judged without the shift guard the probe may set.
    let mut best = if x == prior_x { prior } else { pb.score(&x) };
    let mut std_error = vec![f64::INFINITY; x.len()];
    let mut run_spread = vec![f64::INFINITY; x.len()];
    let decision: Vec<usize> = (0..x.len())
        .filter(|&i| matches!(roles[i], Role::Decision | Role::SplitThreshold))
        .collect();
    coordinate_scans(pb, &mut x, &mut best, &decision);
    fit_split(pb, &mut x, &mut best, &mut roles, &mut std_error, &mut run_spread);
    refine(pb, &mut x, &mut best, &decision);
    fit_split(pb, &mut x, &mut best, &mut roles, &mut std_error, &mut run_spread);
    let mut settled = settle(pb, &mut x, &mut best, &decision);
    // Never worse than the prior on the fitting runs (resetting weak split
    // values can lose what the others gained around them).
    if best.cost() > prior.cost() {
        x = prior_x;
        best = prior;
        settled = None;
        // The split values' errors were taken at a point no longer kept.
        std_error.fill(f64::INFINITY);
        run_spread.fill(f64::INFINITY);
        first_guesses.clear();
    }
    let one_at_a_time = settled.unwrap_or_else(|| plausible_ranges(pb, &x, &best, &decision));
    let one_at_a_time = sharpened(pb, &x, &best, one_at_a_time);
    let profiles = profiles(pb, &x, &best, &decision, &one_at_a_time);
    let plausible = profiles.iter().map(|p| p.as_ref().map(|p| p.range)).collect();
    let trades_with = profiles
        .into_iter()
        .map(|p| p.map(|p| p.with).unwrap_or_default())
        .collect();
    let evaluations = *pb.evaluations.borrow();
    Found {
        x,
        roles,
        std_error,
        run_spread,
        plausible,
        trades_with,
        prior,
        best,
        evaluations,
        first_guesses,
    }
}
