//! `emsc gap`: the sim-to-real gap on measured runs (DESIGN.md §7,
//! `docs/gap.md`). Pipeline: import → base calibration on the `--base` runs
//! → replay of every run → where (localisation) → why (greedy selection of
//! catalogue effects by held-out reduction) → how much (closed-loop re-run
//! with the chosen effects, on held-out blocks, held-out runs and
//! `--holdout` runs) → report.
//!
//! The library does no file I/O except [`import::import`] (reading the
//! measured files the CLI names).

pub mod columns;
pub mod effects;
pub mod fit;
pub mod html;
pub mod import;
pub mod replay;
pub mod report;
pub mod residual;
pub mod select;
pub mod split;
pub mod r#where;

use columns::Channel;
use effects::{Ctx, Effect, Scope};
use fit::{fit_cv, stats, subtract, RunState, Sig};
use import::Run;
use rayon::prelude::*;
use replay::{replay, ControllerFactory, RunEffects, Sim};
use report::*;
use select::{select, SelectOptions};
use std::collections::BTreeMap;

/// The effects of the base calibration (the few parameters a test engineer
/// fits on nominal tests), all as global parameters; `soc_bias` here is the
/// calibration of the OCV curve (a global SOC shift).
pub const BASE_EFFECTS: [&str; 6] = [
    "aux_load",
    "drivetrain_loss",
    "regen_limit",
    "soc_bias",
    "signal_delay",
    "engine_efficiency",
];

/// Weight of the voltage and SOC channels relative to the energy channel.
pub const SECONDARY_WEIGHT: f64 = 0.25;

#[derive(Clone, Debug)]
pub struct Config {
    /// Effects the tool may name (catalogue names).
    pub effects: Vec<String>,
    /// Feed a mapped `aux_power` channel to the model as a known input.
    pub known_aux: bool,
    /// Replay hybrids with their measured torque split (engine on/off from
    /// the logged engine speed, battery energy as logged; `split.rs`).
    pub measured_split: bool,
    pub select: SelectOptions,
    /// Gauss-Newton iterations of the base calibration (closed-loop re-runs).
    pub base_iterations: usize,
    /// Gauss-Newton iterations refining the chosen effects (closed-loop re-runs).
    pub refine_iterations: usize,
}

impl Default for Config {
    fn default() -> Self {
        Config {
            effects: effects::names().iter().map(|s| s.to_string()).collect(),
            known_aux: false,
            measured_split: false,
            select: SelectOptions::default(),
            base_iterations: 3,
            refine_iterations: 4,
        }
    }
}

pub struct Input<'a> {
    pub spec: &'a crate::vehicle::VehicleSpec,
    pub make: &'a ControllerFactory<'a>,
    pub base: Vec<Run>,
    pub target: Vec<Run>,
    pub holdout: Vec<Run>,
}

/// The replay settings of a run: `fx` plus the known inputs the
/// configuration asks for (measured auxiliary load, measured torque split).
fn with_known(run: &Run, fx: &RunEffects, cfg: &Config) -> RunEffects {
    let mut f = fx.clone();
    f.measured_split = cfg.measured_split;
    if cfg.known_aux {
        if let Some(a) = run.get(Channel::AuxPower) {
            let s = &mut f.plant.hv_load_series_w;
            s.resize(run.n, 0.0);
            s.iter_mut().zip(a).for_each(|(x, y)| *x += y);
        }
    }
    f
}

fn replay_all(inp: &Input<'_>, runs: &[Run], fx: &[RunEffects]) -> Result<Vec<Sim>, String> {
    runs.par_iter()
        .zip(fx)
        .map(|(r, f)| replay(inp.spec, r, inp.make, f))
        .collect()
}

/// Marginal response of battery power and fuel to wheel power, from a replay.
fn marginals(sim: &Sim) -> (f64, f64, f64) {
    let fit = |c: Channel, pos: bool| -> f64 {
        let Some(y) = sim.ch.get(&c) else { return 0.0 };
        let (mut sxx, mut sxy) = (0.0, 0.0);
        let (mut n, mut sx, mut sy) = (0.0, 0.0, 0.0);
        for (&w, &yk) in sim.wheel_w.iter().zip(y) {
            if (pos && w > 500.0) || (!pos && w < -500.0) {
                n += 1.0;
                sx += w;
                sy += yk;
                sxx += w * w;
                sxy += w * yk;
            }
        }
        if n < 10.0 {
            return 0.0;
        }
        let var = sxx / n - (sx / n).powi(2);
        if var <= 0.0 {
            0.0
        } else {
            (sxy / n - sx / n * sy / n) / var
        }
    };
    let bp_pos = fit(Channel::BatteryPower, true);
    let bp_neg = fit(Channel::BatteryPower, false);
    let fuel_pos = fit(Channel::FuelRate, true);
    (
        if bp_pos > 0.0 { bp_pos } else { 1.15 },
        bp_neg.clamp(0.0, 1.0),
        fuel_pos.max(0.0),
    )
}

/// Signature of effect `e` aligned with the fitted channels of a run (None
/// when unavailable or empty). Fuel signatures map to CO2 when only CO2 is logged.
fn aligned_sig(e: &dyn Effect, run: &Run, sim: &Sim, chans: &[Channel]) -> Option<Sig> {
    if !e.available(run, sim) {
        return None;
    }
    let (bp_pos, bp_neg, fuel_pos) = marginals(sim);
    let cx = Ctx {
        run,
        sim,
        bp_pos,
        bp_neg,
        fuel_pos,
    };
    let raw = e.signature(&cx);
    let p = e.params().len();
    let co2f = match (sim.ch.get(&Channel::Co2Rate), sim.ch.get(&Channel::FuelRate)) {
        (Some(c), Some(f)) => {
            let sf: f64 = f.iter().sum();
            if sf > 0.0 {
                c.iter().sum::<f64>() / sf
            } else {
                0.0
            }
        }
        _ => 0.0,
    };
    let mut out: Sig = chans.iter().map(|_| vec![Vec::new(); p]).collect();
    let mut any = false;
    for (c, cols) in raw {
        let (target, scale) = if c == Channel::FuelRate && !chans.contains(&Channel::FuelRate) {
            (Channel::Co2Rate, co2f)
        } else {
            (c, 1.0)
        };
        if let Some(ci) = chans.iter().position(|x| *x == target) {
            for (j, col) in cols.into_iter().enumerate() {
                if col.iter().any(|x| *x != 0.0 && x.is_finite()) {
                    any = true;
                    out[ci][j] = col
                        .into_iter()
                        .map(|x| if x.is_finite() { x * scale } else { 0.0 })
                        .collect();
                }
            }
        }
    }
    if any && e.moves_voltage() {
        propagate_battery_power(sim, chans, &mut out);
    }
    any.then_some(out)
}

/// A change of battery power also moves the pack voltage at once (R·ΔI):
/// signatures that give only the battery power get that voltage column
/// derived here, so that an effect's footprint is fitted together. (The
/// slower OCV drift as the SOC follows is left out: it is cumulative, and a
/// per-run effect cross-fitted on alternate blocks changes value from block
/// to block, which a cumulative column cannot follow.)
fn propagate_battery_power(sim: &Sim, chans: &[Channel], sig: &mut Sig) {
    let Some(bp) = chans.iter().position(|c| *c == Channel::BatteryPower) else {
        return;
    };
    let (Some(u), Some(vi)) = (
        sim.ch.get(&Channel::BatteryVoltage),
        chans.iter().position(|c| *c == Channel::BatteryVoltage),
    ) else {
        return;
    };
    for j in 0..sig[bp].len() {
        if sig[bp][j].is_empty() || !sig[vi][j].is_empty() {
            continue;
        }
        let dp = &sig[bp][j];
        sig[vi][j] = (0..dp.len()).map(|k| -sim.r_ohm[k] * dp[k] / u[k].max(1.0)).collect();
    }
}

fn state(run: &Run, sim: &Sim, w: &BTreeMap<Channel, f64>) -> Option<RunState> {
    let chans = residual::fit_channels(run, sim);
    let prim = residual::primary(run, sim)?;
    let res = residual::residuals(run, sim);
    let e: Vec<Vec<f64>> = chans.iter().map(|c| res[c].clone()).collect();
    let coarse = chans.iter().map(|c| run.is_coarse(*c)).collect();
    Some(RunState {
        name: run.name.clone(),
        dt: run.dt_s,
        n: run.n,
        // The energy (primary) channel leads; voltage and SOC help tell
        // signatures apart with a quarter of its weight.
        w: chans
            .iter()
            .map(|c| w.get(c).copied().unwrap_or(1.0) * if *c == prim { 1.0 } else { SECONDARY_WEIGHT })
            .collect(),
        prim: chans.iter().position(|c| *c == prim)?,
        chans,
        e_in: e.clone(),
        e_ho: e,
        meas_energy: residual::integral(run.get(prim)?, run.dt_s),
        blocks: run.block_ranges(),
        par: run.parities(),
        coarse,
    })
}

/// Weighted SSE of 60 s window means (the energy scale) of the fitted channels over runs.
fn base_sse(runs: &[Run], sims: &[Sim], w: &BTreeMap<Channel, f64>) -> f64 {
    runs.iter()
        .zip(sims)
        .map(|(r, s)| {
            let res = residual::residuals(r, s);
            let prim = residual::primary(r, s);
            let blocks = r.block_ranges();
            residual::fit_channels(r, s)
                .iter()
                .map(|c| {
                    let l = ((fit::BLOCK_S / r.dt_s).round() as usize).max(1);
                    let wc = w.get(c).copied().unwrap_or(1.0) * if Some(*c) == prim { 1.0 } else { SECONDARY_WEIGHT };
                    fit::windows_in(&blocks, r.is_coarse(*c), l)
                        .iter()
                        .map(|&(a, b)| {
                            let m = res[c][a..b].iter().sum::<f64>() / (b - a) as f64;
                            wc * m * m
                        })
                        .sum::<f64>()
                })
                .sum::<f64>()
        })
        .sum()
}

/// 1/σ² per channel from 10 s window means of the residuals.
fn weights(runs: &[Run], sims: &[Sim]) -> BTreeMap<Channel, f64> {
    let mut acc: BTreeMap<Channel, (f64, f64)> = BTreeMap::new();
    for (r, s) in runs.iter().zip(sims) {
        for (c, e) in residual::residuals(r, s) {
            let l = ((10.0 / r.dt_s).round() as usize).max(1);
            for m in residual::window_means(&e, l) {
                let a = acc.entry(c).or_default();
                a.0 += m * m;
                a.1 += 1.0;
            }
        }
    }
    acc.into_iter()
        .map(|(c, (s, n))| (c, if s > 0.0 { n / s } else { 1.0 }))
        .collect()
}

fn lhv_j_per_g(spec: &crate::vehicle::VehicleSpec) -> f64 {
    use crate::physics::engine::Fuel;
    match spec.engine.as_ref().map(|e| e.fuel) {
        Some(crate::vehicle::spec::FuelKind::Diesel) => Fuel::Diesel.lhv_j_per_g(),
        _ => Fuel::Gasoline.lhv_j_per_g(),
    }
}

/// Energy of a run's primary channel in kWh.
fn kwh(c: Channel, integral: f64, spec: &crate::vehicle::VehicleSpec) -> f64 {
    match c {
        Channel::BatteryPower => integral / 3.6e6,
        Channel::FuelRate => integral * lhv_j_per_g(spec) / 3.6e6,
        _ => {
            let co2 = match spec.engine.as_ref().map(|e| e.fuel) {
                Some(crate::vehicle::spec::FuelKind::Diesel) => crate::physics::engine::Fuel::Diesel.co2_per_fuel(),
                _ => crate::physics::engine::Fuel::Gasoline.co2_per_fuel(),
            };
            integral / co2 * lhv_j_per_g(spec) / 3.6e6
        }
    }
}

fn gap_set(runs: &[Run], sims: &[Sim], spec: &crate::vehicle::VehicleSpec) -> GapSet {
    let per_run: Vec<GapRun> = runs
        .iter()
        .zip(sims)
        .filter_map(|(r, s)| {
            let c = residual::primary(r, s)?;
            let m = kwh(c, residual::integral(r.get(c)?, r.dt_s), spec);
            let x = kwh(c, residual::integral(&s.ch[&c], r.dt_s), spec);
            Some(GapRun {
                run: r.name.clone(),
                measured_kwh: m,
                simulated_kwh: x,
                rel_error: (x - m) / m,
            })
        })
        .collect();
    GapSet::new(per_run)
}

/// Parameters of the chosen effects over a set of runs: per effect, per run,
/// in-sample θ and the cross-fitted pair [θ on even blocks, θ on odd blocks].
#[derive(Clone)]
struct Thetas {
    all: Vec<Vec<f64>>,
    ins: Vec<Vec<Vec<f64>>>,
    cv: Vec<Vec<[Vec<f64>; 2]>>,
}

/// The replay effects of every run with the chosen effects: in-sample
/// (`cv` false) or cross-fitted (`cv` true, each block gets values fitted
/// without it).
fn chosen_fx(
    cat: &[Box<dyn Effect>],
    chosen: &[usize],
    runs: &[Run],
    fx0: &[RunEffects],
    th: &Thetas,
    cv: bool,
) -> Vec<RunEffects> {
    runs.iter()
        .enumerate()
        .map(|(r, run)| {
            let mut f = fx0[r].clone();
            for (i, &j) in chosen.iter().enumerate() {
                if cv {
                    let t = &th.cv[i][r];
                    cat[j].apply_blocks(&t[1], &t[0], run, &mut f);
                } else {
                    cat[j].apply(&th.ins[i][r], run, &mut f);
                }
            }
            f
        })
        .collect()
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
#[allow(clippy::too_many_arguments)]
fn refine(
    inp: &Input<'_>,
    cat: &[Box<dyn Effect>],
    chosen: &[usize],
    runs: &[Run],
    fx0: &[RunEffects],
    th: &mut Thetas,
    w: &BTreeMap<Channel, f64>,
    fit_global: bool,
    iterations: usize,
) -> Result<(), String> {
    if chosen.is_empty() || runs.is_empty() {
        return Ok(());
    }
    let mut prev_sse = f64::INFINITY;
    let mut prev: Option<Thetas> = None;
    for _ in 0..iterations {
        let sims_in = replay_all(inp, runs, &chosen_fx(cat, chosen, runs, fx0, th, false))?;
        let sims_cv = replay_all(inp, runs, &chosen_fx(cat, chosen, runs, fx0, th, true))?;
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
                let mut rs = state(r, si, w)?;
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
            // Increments, bounded so the total stays within the effect's bounds.
            let bounds: Vec<(f64, f64)> = e
                .bounds()
                .iter()
                .zip(&th.all[i])
                .map(|((lo, hi), t)| (lo - t, hi - t))
                .collect();
            let dts: Vec<f64> = used.iter().map(|(r, _)| runs[*r].dt_s).collect();
            let f = fit_cv(&st, e.scope(), &bounds, &dts);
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

/// Run the whole diagnosis.
pub fn diagnose(inp: &Input<'_>, cfg: &Config) -> Result<Report, String> {
    let cat = effects::catalogue();
    for n in &cfg.effects {
        if !effects::names().contains(&n.as_str()) {
            return Err(format!(
                "unknown effect `{n}`; the catalogue has: {}",
                effects::names().join(", ")
            ));
        }
    }
    if inp.target.is_empty() {
        return Err("no --target runs".into());
    }
    // 1. Base calibration.
    let base_fx0: Vec<RunEffects> = inp
        .base
        .iter()
        .map(|r| with_known(r, &RunEffects::default(), cfg))
        .collect();
    let base_sims0 = replay_all(inp, &inp.base, &base_fx0)?;
    let mut base_params: Vec<(usize, Vec<f64>)> = Vec::new();
    let base_idx: Vec<usize> = BASE_EFFECTS
        .iter()
        .filter_map(|n| cat.iter().position(|e| e.name() == *n))
        .collect();
    let mut base_sims = base_sims0.clone();
    let bw = weights(&inp.base, &base_sims0);
    let mut base_fx = RunEffects::default();
    for _ in 0..if inp.base.is_empty() { 0 } else { cfg.base_iterations } {
        let states: Vec<RunState> = inp
            .base
            .iter()
            .zip(&base_sims)
            .filter_map(|(r, s)| state(r, s, &bw))
            .collect();
        // Joint signature of the base effects.
        let avail: Vec<usize> = base_idx
            .iter()
            .copied()
            .filter(|&j| {
                inp.base
                    .iter()
                    .zip(&base_sims)
                    .any(|(r, s)| aligned_sig(cat[j].as_ref(), r, s, &residual::fit_channels(r, s)).is_some())
            })
            .collect();
        if avail.is_empty() || states.is_empty() {
            break;
        }
        // Joint least squares of a group of effects on windows of `window_s`.
        // θ of a group of effects fitted jointly, and the in-sample SSE it removes.
        let fit_group = |group: &[usize], window_s: f64| -> (Vec<f64>, f64) {
            let p: usize = group.iter().map(|&j| cat[j].params().len()).sum();
            let bounds: Vec<(f64, f64)> = group.iter().flat_map(|&j| cat[j].bounds()).collect();
            let st: Vec<_> = inp
                .base
                .iter()
                .zip(&base_sims)
                .zip(&states)
                .map(|((r, s), rs)| {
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
        };
        // Effects at the energy scale are fitted jointly on 60 s means; those
        // seen only at a shorter scale (signal_delay) each at their own, where
        // the 60 s means would leave them undetermined.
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
                .map(|&j| (j, fit_group(&[j], fit::BLOCK_S).1))
                .max_by(|a, b| a.1.total_cmp(&b.1))
                .map(|(j, _)| j)
                .into_iter()
                .collect()
        };
        let (th, _) = fit_group(&slow, fit::BLOCK_S);
        let mut off = 0;
        for &j in &slow {
            let np = cat[j].params().len();
            inc_of.insert(j, th[off..off + np].to_vec());
            off += np;
        }
        for &j in &fast {
            inc_of.insert(j, fit_group(&[j], cat[j].window_s()).0);
        }
        // Damped Gauss-Newton: take the step, halve it while the closed-loop
        // residual grows.
        let sse_now = base_sse(&inp.base, &base_sims, &bw);
        let mut step = 1.0;
        let mut accepted = false;
        for _ in 0..4 {
            let mut trial = base_params.clone();
            for (&j, inc) in &inc_of {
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
            let fxs: Vec<RunEffects> = inp.base.iter().map(|r| with_known(r, &fx, cfg)).collect();
            let sims = replay_all(inp, &inp.base, &fxs)?;
            if base_sse(&inp.base, &sims, &bw) < sse_now {
                base_params = trial;
                base_fx = fx;
                base_sims = sims;
                accepted = true;
                break;
            }
            step *= 0.5;
        }
        if !accepted {
            break;
        }
    }
    let base_before = gap_set(&inp.base, &base_sims0, inp.spec);
    let base_after = gap_set(&inp.base, &base_sims, inp.spec);

    // 2. Replay target and holdout with the base model.
    let fx_t: Vec<RunEffects> = inp.target.iter().map(|r| with_known(r, &base_fx, cfg)).collect();
    let fx_h: Vec<RunEffects> = inp.holdout.iter().map(|r| with_known(r, &base_fx, cfg)).collect();
    let sims_t = replay_all(inp, &inp.target, &fx_t)?;
    let sims_h = replay_all(inp, &inp.holdout, &fx_h)?;
    let w = weights(&inp.target, &sims_t);
    let allowed: Vec<bool> = cat.iter().map(|e| cfg.effects.iter().any(|n| n == e.name())).collect();
    let mk_states = |runs: &[Run], sims: &[Sim]| -> Vec<(RunState, Vec<Option<Sig>>)> {
        runs.par_iter()
            .zip(sims)
            .filter_map(|(r, s)| {
                let rs = state(r, s, &w)?;
                let sigs = cat.iter().map(|e| aligned_sig(e.as_ref(), r, s, &rs.chans)).collect();
                Some((rs, sigs))
            })
            .collect()
    };
    let (mut st_t, sig_t): (Vec<RunState>, Vec<Vec<Option<Sig>>>) = mk_states(&inp.target, &sims_t).into_iter().unzip();
    let (mut st_h, sig_h): (Vec<RunState>, Vec<Vec<Option<Sig>>>) =
        mk_states(&inp.holdout, &sims_h).into_iter().unzip();
    if st_t.len() != inp.target.len() || st_h.len() != inp.holdout.len() {
        return Err("a run has no channel to compare (battery power, fuel or CO2 measured and simulated)".into());
    }

    // 3. Where (before).
    let res_t: Vec<_> = inp
        .target
        .iter()
        .zip(&sims_t)
        .map(|(r, s)| residual::residuals(r, s))
        .collect();
    let where_before = r#where::localise(
        &inp.target
            .iter()
            .zip(&sims_t)
            .zip(&res_t)
            .map(|((r, s), e)| (r, s, e))
            .collect::<Vec<_>>(),
    );

    // 4. Why: greedy selection on the target runs.
    let mut sel = select(&mut st_t, &sig_t, &cat, &allowed, &cfg.select);
    let chosen: Vec<usize> = sel.chosen.iter().map(|e| e.effect).collect();
    let mut th_t = Thetas {
        all: sel.chosen.iter().map(|e| e.fitted.theta_all.clone()).collect(),
        ins: sel.chosen.iter().map(|e| e.fitted.theta_in.clone()).collect(),
        cv: sel.chosen.iter().map(|e| e.fitted.theta_cv.clone()).collect(),
    };
    refine(
        inp,
        &cat,
        &chosen,
        &inp.target,
        &fx_t,
        &mut th_t,
        &w,
        true,
        cfg.refine_iterations,
    )?;
    for (i, ev) in sel.chosen.iter_mut().enumerate() {
        ev.fitted.theta_all = th_t.all[i].clone();
        ev.fitted.theta_in = th_t.ins[i].clone();
        ev.fitted.theta_cv = th_t.cv[i].clone();
    }

    // Holdout runs: global parameters from the target fit; per-run ones from their own alternate blocks.
    let mut theta_h: Vec<Vec<[Vec<f64>; 2]>> = Vec::new();
    let mut theta_h_in: Vec<Vec<Vec<f64>>> = Vec::new();
    for ev in &sel.chosen {
        let e = cat[ev.effect].as_ref();
        let p = e.params().len();
        let mut cv = Vec::new();
        let mut ins = Vec::new();
        for (h, rs) in st_h.iter_mut().enumerate() {
            let (tcv, tin) = match (&sig_h[h][ev.effect], e.scope()) {
                (None, _) => ([vec![0.0; p], vec![0.0; p]], vec![0.0; p]),
                (Some(_), Scope::Global) => (
                    [ev.fitted.theta_all.clone(), ev.fitted.theta_all.clone()],
                    ev.fitted.theta_all.clone(),
                ),
                (Some(sig), Scope::PerRun) => {
                    let st = stats(rs, sig, p, ((e.window_s() / rs.dt).round() as usize).max(1));
                    let f = fit_cv(&[st], Scope::PerRun, &e.bounds(), &[rs.dt]);
                    (f.theta_cv[0].clone(), f.theta_in[0].clone())
                }
            };
            if let Some(sig) = &sig_h[h][ev.effect] {
                subtract(rs, sig, &tin, &tcv);
            }
            cv.push(tcv);
            ins.push(tin);
        }
        theta_h.push(cv);
        theta_h_in.push(ins);
    }
    let mut th_h = Thetas {
        all: th_t.all.clone(),
        ins: theta_h_in,
        cv: theta_h,
    };
    refine(
        inp,
        &cat,
        &chosen,
        &inp.holdout,
        &fx_h,
        &mut th_h,
        &w,
        false,
        cfg.refine_iterations,
    )?;
    let (theta_h, theta_h_in) = (th_h.cv, th_h.ins);

    // 5. How much: closed-loop re-runs with the chosen effects.
    let fx_after_t: Vec<RunEffects> = inp
        .target
        .iter()
        .enumerate()
        .map(|(r, run)| {
            let mut f = fx_t[r].clone();
            for ev in &sel.chosen {
                let th = &ev.fitted.theta_cv[r];
                cat[ev.effect].apply_blocks(&th[1], &th[0], run, &mut f);
            }
            f
        })
        .collect();
    let fx_after_h: Vec<RunEffects> = inp
        .holdout
        .iter()
        .enumerate()
        .map(|(h, run)| {
            let mut f = fx_h[h].clone();
            for (i, ev) in sel.chosen.iter().enumerate() {
                let th = &theta_h[i][h];
                cat[ev.effect].apply_blocks(&th[1], &th[0], run, &mut f);
            }
            f
        })
        .collect();
    let after_t = replay_all(inp, &inp.target, &fx_after_t)?;
    let after_h = replay_all(inp, &inp.holdout, &fx_after_h)?;
    let res_after: Vec<_> = inp
        .target
        .iter()
        .zip(&after_t)
        .map(|(r, s)| residual::residuals(r, s))
        .collect();
    let where_after = r#where::localise(
        &inp.target
            .iter()
            .zip(&after_t)
            .zip(&res_after)
            .map(|((r, s), e)| (r, s, e))
            .collect::<Vec<_>>(),
    );

    // 6. Report.
    let chosen_names: Vec<String> = sel.chosen.iter().map(|e| cat[e.effect].name().to_string()).collect();
    let mut eff_rep = Vec::new();
    for (j, e) in cat.iter().enumerate() {
        let Some(ev) = sel.chosen.iter().find(|c| c.effect == j).or(sel.last[j].as_ref()) else {
            continue;
        };
        let rank = sel.chosen.iter().position(|c| c.effect == j);
        let mut per_run = Vec::new();
        for (r, run) in inp.target.iter().enumerate() {
            if sig_t[r][j].is_some() {
                per_run.push(PerRunValue {
                    run: run.name.clone(),
                    set: "target".into(),
                    value: e.value(&ev.fitted.theta_in[r], run, &sims_t[r]),
                });
            }
        }
        if let Some(i) = rank {
            for (h, run) in inp.holdout.iter().enumerate() {
                if sig_h[h][j].is_some() {
                    per_run.push(PerRunValue {
                        run: run.name.clone(),
                        set: "holdout".into(),
                        value: e.value(&theta_h_in[i][h], run, &sims_h[h]),
                    });
                }
            }
        }
        eff_rep.push(EffectReport {
            name: e.name().to_string(),
            scope: e.scope(),
            params: e
                .params()
                .iter()
                .zip(&ev.fitted.theta_all)
                .map(|(n, v)| (n.to_string(), *v))
                .collect(),
            selected: rank.is_some(),
            rank: rank.map(|i| i + 1),
            cv_gain: ev.gain,
            cv_score: ev.score,
            t_stat: if ev.t.is_finite() { ev.t } else { 1e9 },
            cv_gap_before: ev.gap_before,
            cv_gap_after: ev.gap_after,
            value_unit: e.value_unit().to_string(),
            per_run,
        });
    }
    let names_of = |rs: &[Run]| rs.iter().map(|r| r.name.clone()).collect::<Vec<_>>();
    let prim = residual::primary(&inp.target[0], &sims_t[0])
        .map(|c| c.name().to_string())
        .unwrap_or_default();
    let gap_t = GapPair {
        before: gap_set(&inp.target, &sims_t, inp.spec),
        after: gap_set(&inp.target, &after_t, inp.spec),
    };
    let gap_h = GapPair {
        before: gap_set(&inp.holdout, &sims_h, inp.spec),
        after: gap_set(&inp.holdout, &after_h, inp.spec),
    };
    let noise = base_after.spread();
    let verdict = if chosen_names.is_empty() {
        format!(
            "no effect reduces the held-out residual by a meaningful margin: the gap (target mean |error| {:.1} %, mean {:+.1} %) is within noise (base-run spread {:.1} %)",
            gap_t.before.energy_rel_error_mean_abs * 100.0,
            gap_t.before.mean_rel_error * 100.0,
            noise * 100.0
        )
    } else {
        format!(
            "selected {}: target held-out gap {:.1} % → {:.1} %{}",
            chosen_names.join(", "),
            gap_t.before.energy_rel_error_mean_abs * 100.0,
            gap_t.after.energy_rel_error_mean_abs * 100.0,
            if inp.holdout.is_empty() {
                String::new()
            } else {
                format!(
                    ", holdout {:.1} % → {:.1} %",
                    gap_h.before.energy_rel_error_mean_abs * 100.0,
                    gap_h.after.energy_rel_error_mean_abs * 100.0
                )
            }
        )
    };
    let traces = inp
        .target
        .iter()
        .zip(&sims_t)
        .zip(&after_t)
        .chain(inp.holdout.iter().zip(&sims_h).zip(&after_h))
        .take(6)
        .filter_map(|((r, b), a)| {
            let c = residual::primary(r, b)?;
            Some(TracePlot {
                run: r.name.clone(),
                channel: c.name().to_string(),
                dt_s: r.dt_s,
                measured: r.get(c)?.to_vec(),
                before: b.ch[&c].clone(),
                after: a.ch[&c].clone(),
            })
        })
        .collect();
    Ok(Report {
        vehicle: inp.spec.name.clone(),
        primary_channel: prim,
        runs: RunSets {
            base: names_of(&inp.base),
            target: names_of(&inp.target),
            holdout: names_of(&inp.holdout),
        },
        import: inp
            .base
            .iter()
            .chain(&inp.target)
            .chain(&inp.holdout)
            .map(|r| ImportInfo {
                run: r.name.clone(),
                offset_s: r.offset_s,
                duration_s: r.n as f64 * r.dt_s,
            })
            .collect(),
        known_input: cfg.known_aux && inp.target.iter().any(|r| r.has(Channel::AuxPower)),
        base_fit: BaseFit {
            params: base_params
                .iter()
                .flat_map(|(j, v)| {
                    cat[*j].params().iter().zip(v).map(|(n, x)| BaseParam {
                        effect: cat[*j].name().to_string(),
                        name: n.to_string(),
                        value: *x,
                    })
                })
                .collect(),
            before: base_before,
            after: base_after,
        },
        r#where: where_before,
        where_after,
        effects: eff_rep,
        selected: chosen_names,
        gap: Gap {
            target: gap_t,
            holdout: gap_h,
        },
        linear_holdout_gap_after: if st_h.is_empty() {
            0.0
        } else {
            st_h.iter().map(|s| s.rel_error_ho().abs()).sum::<f64>() / st_h.len() as f64
        },
        noise_rel: noise,
        verdict,
        traces,
    })
}
