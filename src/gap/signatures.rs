//! What the fits work on: each run's residual state, the effects'
//! signatures aligned with its fitted channels, the channel weights and the
//! closed-loop residual the Gauss-Newton loops minimise.

use super::columns::Channel;
use super::effects::{Ctx, Effect};
use super::error::GapError;
use super::fit::{self, RunState, Sig};
use super::import::Run;
use super::replay::Sim;
use super::{residual, SECONDARY_WEIGHT};
use rayon::prelude::*;
use std::collections::BTreeMap;

/// Marginal response of battery power and fuel to wheel power, from a replay.
pub(super) fn marginals(sim: &Sim) -> (f64, f64, f64) {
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
pub(super) fn aligned_sig(e: &dyn Effect, run: &Run, sim: &Sim, chans: &[Channel]) -> Option<Sig> {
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
    let mut raw = e.signature(&cx);
    let p = e.params().len();
    if let Some(q) = sim.equivalence {
        fuel_at_car_balance(&mut raw, q.fuel_g_per_j, p);
    }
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

/// A replay compared at the car's battery balance ([`super::balance`]): its
/// fuel less `g_per_j` × (car's − model's battery power), so what moves the
/// model's battery power moves that fuel by `g_per_j` per watt too.
fn fuel_at_car_balance(raw: &mut Vec<(Channel, Vec<Vec<f64>>)>, g_per_j: f64, p: usize) {
    let Some(bp) = raw
        .iter()
        .find(|(c, _)| *c == Channel::BatteryPower)
        .map(|(_, cols)| cols.clone())
    else {
        return;
    };
    let fi = match raw.iter().position(|(c, _)| *c == Channel::FuelRate) {
        Some(i) => i,
        None => {
            raw.push((Channel::FuelRate, vec![Vec::new(); p]));
            raw.len() - 1
        }
    };
    for (j, col) in bp.into_iter().enumerate() {
        let Some(fuel) = raw[fi].1.get_mut(j) else {
            continue;
        };
        if col.is_empty() {
            continue;
        }
        if fuel.is_empty() {
            *fuel = vec![0.0; col.len()];
        }
        for (f, b) in fuel.iter_mut().zip(&col) {
            *f += g_per_j * b;
        }
    }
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

pub(super) fn run_state(run: &Run, sim: &Sim, w: &BTreeMap<Channel, f64>) -> Option<RunState> {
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
pub(super) fn base_sse(runs: &[Run], sims: &[Sim], w: &BTreeMap<Channel, f64>) -> f64 {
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
pub(super) fn weights(runs: &[Run], sims: &[Sim]) -> BTreeMap<Channel, f64> {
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

/// Per run: its residual state; per run and catalogue effect: its signature.
pub(super) type StatesAndSignatures = (Vec<RunState>, Vec<Vec<Option<Sig>>>);

/// Each run's residual state and the signatures of every catalogue effect
/// on it; an error names the first run with nothing to compare.
pub(super) fn states_and_signatures(
    runs: &[Run],
    sims: &[Sim],
    cat: &[Box<dyn Effect>],
    w: &BTreeMap<Channel, f64>,
) -> Result<StatesAndSignatures, GapError> {
    let found: Vec<Option<(RunState, Vec<Option<Sig>>)>> = runs
        .par_iter()
        .zip(sims)
        .map(|(r, s)| {
            let rs = run_state(r, s, w)?;
            let sigs = cat.iter().map(|e| aligned_sig(e.as_ref(), r, s, &rs.chans)).collect();
            Some((rs, sigs))
        })
        .collect();
    let mut out = (Vec::with_capacity(runs.len()), Vec::with_capacity(runs.len()));
    for (r, f) in runs.iter().zip(found) {
        let (rs, sigs) = f.ok_or_else(|| GapError::NoChannel { run: r.name.clone() })?;
        out.0.push(rs);
        out.1.push(sigs);
    }
    Ok(out)
}

/// Replace the signature of every effect with [`Effect::probe_steps`] by its
/// closed-loop one: per parameter, (replay with the parameter moved by its
/// step − the replay)/step on the run's fitted channels. It reads the model
/// only, never the measured data (as every signature).
pub(super) fn probe_signatures(
    inp: &super::Input<'_>,
    runs: &[Run],
    fx: &[super::replay::RunEffects],
    sims: &[Sim],
    cat: &[Box<dyn Effect>],
    states: &[RunState],
    sigs: &mut [Vec<Option<Sig>>],
) -> Result<(), GapError> {
    let found: Vec<Vec<(usize, Option<Sig>)>> = (0..runs.len())
        .into_par_iter()
        .map(|r| -> Result<Vec<(usize, Option<Sig>)>, GapError> {
            let rs = &states[r];
            let mut out = Vec::new();
            for (j, e) in cat.iter().enumerate() {
                let Some(steps) = e.probe_steps(&sims[r]) else { continue };
                if !e.available(&runs[r], &sims[r]) {
                    out.push((j, None));
                    continue;
                }
                out.push((
                    j,
                    probed(inp, e.as_ref(), &runs[r], &fx[r], &sims[r], &rs.chans, &steps)?,
                ));
            }
            Ok(out)
        })
        .collect::<Result<_, _>>()?;
    for (r, f) in found.into_iter().enumerate() {
        for (j, sig) in f {
            sigs[r][j] = sig;
        }
    }
    Ok(())
}

/// The closed-loop signature of one run (`None` when it moves nothing).
fn probed(
    inp: &super::Input<'_>,
    e: &dyn Effect,
    run: &Run,
    fx: &super::replay::RunEffects,
    sim: &Sim,
    chans: &[Channel],
    steps: &[f64],
) -> Result<Option<Sig>, GapError> {
    let p = e.params().len();
    let mut out: Sig = chans.iter().map(|_| vec![Vec::new(); p]).collect();
    let mut any = false;
    for (j, &h) in steps.iter().enumerate() {
        if h == 0.0 {
            continue;
        }
        let mut dp = vec![0.0; p];
        dp[j] = h;
        let mut f = fx.clone();
        e.apply(&dp, run, &mut f);
        let moved = super::replay::replay(inp.spec, run, inp.make, &f)?;
        for (ci, c) in chans.iter().enumerate() {
            let (Some(a), Some(b)) = (moved.ch.get(c), sim.ch.get(c)) else {
                continue;
            };
            let col: Vec<f64> = a
                .iter()
                .zip(b)
                .map(|(x, y)| {
                    let d = (x - y) / h;
                    if d.is_finite() {
                        d
                    } else {
                        0.0
                    }
                })
                .collect();
            if col.iter().any(|x| *x != 0.0) {
                any = true;
                out[ci][j] = col;
            }
        }
    }
    Ok(any.then_some(out))
}
