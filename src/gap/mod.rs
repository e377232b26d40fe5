//! `emsc gap`: the sim-to-real gap on measured runs (`docs/gap.md`, "The
//! three questions: where, why, how much"). Pipeline: import → base calibration on the `--base` runs
//! → replay of every run → where (localisation) → why (greedy selection of
//! catalogue effects by held-out reduction) → how much (closed-loop re-run
//! with the chosen effects, on held-out blocks, held-out runs and
//! `--holdout` runs) → report.
//!
//! The library does no file I/O except [`import::import`] (reading the
//! measured files the CLI names).

// The log import lives one layer down (`crate::measured`), shared with
// `identify`; these paths keep working.
pub use crate::measured::{columns, import};

mod assemble;
pub mod balance;
mod base_fit;
pub mod decisions;
pub mod effects;
mod energy;
pub mod error;
pub mod exclude;
pub mod fit;
pub mod follow;
pub mod forecast;
mod holdout;
pub mod html;
pub mod joint;
pub mod oscillation;
mod refine;
pub mod replay;
pub mod report;
pub mod residual;
pub mod select;
mod signatures;
pub mod split;
pub mod strategy;
pub mod r#where;

use assemble::Findings;
use columns::Channel;
pub use effects::EffectId;
pub use error::GapError;
use import::Run;
use rayon::prelude::*;
use refine::{refine, replay_cross_fitted, Fitting, Thetas};
use replay::{replay, ControllerFactory, RunEffects, Sim};
use report::Report;
use select::{select, SelectOptions};
use signatures::{states_and_signatures, weights};

/// The effects of the base calibration (the few parameters a test engineer
/// fits on nominal tests), all as global parameters; `soc_bias` here is the
/// calibration of the OCV curve (a global SOC shift).
pub const BASE_EFFECTS: [EffectId; 6] = [
    EffectId::AuxLoad,
    EffectId::DrivetrainLoss,
    EffectId::RegenLimit,
    EffectId::SocBias,
    EffectId::SignalDelay,
    EffectId::EngineEfficiency,
];

/// Weight of the voltage and SOC channels relative to the energy channel.
pub const SECONDARY_WEIGHT: f64 = 0.25;

#[derive(Clone, Debug)]
pub struct Config {
    /// Effects the tool may name.
    pub effects: Vec<EffectId>,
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
    /// Let the `strategy` effect compete (when the strategy marks values `fit`).
    pub strategy_effect: bool,
}

impl Default for Config {
    fn default() -> Self {
        Config {
            effects: effects::selectable(),
            known_aux: false,
            measured_split: false,
            select: SelectOptions::default(),
            base_iterations: 3,
            refine_iterations: 4,
            strategy_effect: true,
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

fn replay_all(inp: &Input<'_>, runs: &[Run], fx: &[RunEffects]) -> Result<Vec<Sim>, GapError> {
    runs.par_iter()
        .zip(fx)
        .map(|(r, f)| replay(inp.spec, r, inp.make, f).map_err(GapError::from))
        .collect()
}

/// Every run with the effects `fx` and its known inputs.
fn known_fx(runs: &[Run], fx: &RunEffects, cfg: &Config) -> Vec<RunEffects> {
    runs.iter().map(|r| with_known(r, fx, cfg)).collect()
}

/// Where the residual of `runs` replayed as `sims` sits.
/// Per target run: its own largest residual shares (the bins of the
/// dimension that explains most of that run's residual).
fn localise_per_run(runs: &[Run], sims: &[Sim]) -> Vec<report::RunWhere> {
    runs.iter()
        .zip(sims)
        .map(|(r, s)| {
            let shares = localise(std::slice::from_ref(r), std::slice::from_ref(s));
            let prim = residual::primary(r, s).map(|c| c.name().to_string());
            // Bins that hold much more (or less) of the residual than of the
            // time; a bin that is nearly all of the run says nothing.
            let excess = |w: &r#where::Share| (w.share_of_error - w.share_of_time).abs();
            let mut own: Vec<r#where::Share> = shares
                .into_iter()
                .filter(|w| Some(&w.channel) == prim.as_ref() && w.dimension != "time_window" && w.share_of_time < 0.95)
                .collect();
            own.sort_by(|a, b| excess(b).total_cmp(&excess(a)));
            own.truncate(3);
            report::RunWhere {
                run: r.name.clone(),
                shares: own,
            }
        })
        .collect()
}

fn localise(runs: &[Run], sims: &[Sim]) -> Vec<r#where::Share> {
    let res: Vec<_> = runs.iter().zip(sims).map(|(r, s)| residual::residuals(r, s)).collect();
    r#where::localise(
        &runs
            .iter()
            .zip(sims)
            .zip(&res)
            .map(|((r, s), e)| (r, s, e))
            .collect::<Vec<_>>(),
    )
}

/// The effects asked for can be named, and there is something to diagnose.
fn check_input(inp: &Input<'_>, cfg: &Config) -> Result<(), GapError> {
    let selectable = effects::selectable();
    if let Some(e) = cfg.effects.iter().find(|e| !selectable.contains(e)) {
        return Err(GapError::UnknownEffect {
            name: e.name().to_string(),
            catalogue: effects::names().join(", "),
        });
    }
    if inp.target.is_empty() {
        return Err(GapError::NoTarget);
    }
    for r in inp.base.iter().chain(&inp.target).chain(&inp.holdout) {
        dead_run(r)?;
    }
    Ok(())
}

/// A run whose speed, or every energy channel, is zero throughout measured
/// nothing to compare: a wrong column or unit, never a result.
fn dead_run(r: &Run) -> Result<(), GapError> {
    let zero = |c: Channel| r.get(c).is_some_and(|v| v.iter().all(|x| *x == 0.0));
    let dead = |what: String| {
        Err(GapError::DeadRun {
            run: r.name.clone(),
            what,
        })
    };
    if zero(Channel::Speed) {
        return dead("never moves: its speed is 0 throughout".into());
    }
    let energy = [Channel::BatteryPower, Channel::FuelRate, Channel::Co2Rate];
    let logged: Vec<Channel> = energy.into_iter().filter(|c| r.has(*c)).collect();
    if !logged.is_empty() && logged.iter().all(|c| zero(*c)) {
        let names: Vec<&str> = logged.iter().map(|c| c.name()).collect();
        return dead(format!("measured no energy: {} zero throughout", names.join(", ")));
    }
    Ok(())
}

/// The smallest cut of the target's mean |energy error| worth naming an
/// effect for: the configured one, raised to `cut_noise_sigmas` (2) standard
/// errors of a mean over the target runs when the base runs' scatter is known. A cut the
/// model's run-to-run scatter explains is not a finding.
pub(super) fn gap_cut_floor(cfg: &Config, base_spread: Option<f64>, target_runs: usize) -> f64 {
    let noise = base_spread.map(|s| cfg.select.cut_noise_sigmas * s / (target_runs.max(1) as f64).sqrt());
    cfg.select.min_gap_cut.max(noise.unwrap_or(f64::NEG_INFINITY))
}

/// A closed-loop re-run that widens the target's held-out gap by more than
/// this (0.05 pp: rounding) does not keep its last chosen effect.
const WIDEN_TOLERANCE: f64 = 5e-4;

/// Run the whole diagnosis: base calibration, replay, where, why (selection
/// and refinement), how much (closed-loop re-runs), report.
pub fn diagnose(inp: &Input<'_>, cfg: &Config) -> Result<Report, GapError> {
    diagnose_with(inp, cfg, None)
}

/// [`diagnose`], with the strategy's setup: when its file marks values
/// `fit`, the `strategy` effect (`strategy.rs`) competes with the physical ones.
pub fn diagnose_with(
    inp: &Input<'_>,
    cfg: &Config,
    strategy: Option<&crate::setup::Setup>,
) -> Result<Report, GapError> {
    check_input(inp, cfg)?;
    // 0. Runs the model cannot follow are left out (and listed).
    let exclude::Followed {
        input: followed,
        excluded,
        base_sims,
        oscillating,
    } = exclude::unfollowed(inp, cfg)?;
    let inp = &followed;
    let cat = effects::catalogue();
    // 1. Base calibration on the nominal runs.
    let base = base_fit::calibrate(inp, cfg, &cat, base_sims)?;
    // 2. Replay target and holdout with the base model.
    let (fx_t, fx_h) = (
        known_fx(&inp.target, &base.fx, cfg),
        known_fx(&inp.holdout, &base.fx, cfg),
    );
    let sims_t = replay_all(inp, &inp.target, &fx_t)?;
    let sims_h = replay_all(inp, &inp.holdout, &fx_h)?;
    let w = weights(&inp.target, &sims_t);
    let (mut st_t, mut sig_t) = states_and_signatures(&inp.target, &sims_t, &cat, &w)?;
    let (mut st_h, mut sig_h) = states_and_signatures(&inp.holdout, &sims_h, &cat, &w)?;
    signatures::probe_signatures(inp, &inp.target, &fx_t, &sims_t, &cat, &st_t, &mut sig_t)?;
    signatures::probe_signatures(inp, &inp.holdout, &fx_h, &sims_h, &cat, &st_h, &mut sig_h)?;
    // 3. Where (before), with the engine decisions where the split is the strategy's.
    let where_before = localise(&inp.target, &sims_t);
    let where_per_run = localise_per_run(&inp.target, &sims_t);
    let idle = inp
        .spec
        .engine
        .as_ref()
        .map(|e| e.idle_speed_rpm * std::f64::consts::PI / 30.0);
    let decisions = if cfg.measured_split {
        None
    } else {
        decisions::compare(&inp.target, &sims_t, idle)
    };
    let gaps_t = energy::gap_set(&inp.target, &sims_t, inp.spec);
    let battery_balance = if cfg.measured_split {
        None
    } else {
        balance::compare(&inp.target, &sims_t, &gaps_t, energy::lhv_j_per_g(inp.spec))
    };
    // 4. Why: greedy selection on the target runs, refined with closed-loop re-runs.
    let allowed: Vec<bool> = cat.iter().map(|e| cfg.effects.contains(&e.id())).collect();
    let sel_opts = SelectOptions {
        min_gap_cut: gap_cut_floor(cfg, base.after.spread(), inp.target.len()),
        ..cfg.select.clone()
    };
    let mut sel = select(&mut st_t, &sig_t, &cat, &allowed, &sel_opts);
    let fit = Fitting {
        inp,
        cat: &cat,
        chosen: sel.chosen.iter().map(|e| e.effect).collect(),
        w: &w,
        iterations: cfg.refine_iterations,
    };
    // 5. How much: closed-loop re-runs with the chosen effects, cross-fitted.
    // An effect whose closed-loop re-run widens the target's held-out gap
    // is not kept (the last chosen goes first; the selection judged it
    // linearised around the base replay).
    let gap_before_t = gaps_t.energy_rel_error_mean_abs;
    let mut dropped = Vec::new();
    let (fit, th_t, after_t) = loop {
        let fit = Fitting {
            chosen: sel.chosen.iter().map(|e| e.effect).collect(),
            ..fit
        };
        let mut th_t = Thetas::of(&sel);
        refine(&fit, &inp.target, &fx_t, &mut th_t, true)?;
        let after_t = replay_cross_fitted(&fit, &inp.target, &fx_t, &th_t)?;
        let gap_after = energy::gap_set(&inp.target, &after_t, inp.spec).energy_rel_error_mean_abs;
        if sel.chosen.is_empty() || gap_after <= gap_before_t + WIDEN_TOLERANCE {
            th_t.store(&mut sel);
            break (fit, th_t, after_t);
        }
        let last = sel.chosen.pop().expect("not empty");
        dropped.push(format!(
            "{} was not kept: the closed-loop re-run with it (and the effects chosen before it) widens the target's held-out gap {:.1} % → {:.1} %",
            cat[last.effect].name(),
            gap_before_t * 100.0,
            gap_after * 100.0
        ));
    };
    let mut th_h = holdout::thetas(&fit, &sel, &mut st_h, &sig_h, &th_t);
    refine(&fit, &inp.holdout, &fx_h, &mut th_h, false)?;
    let after_h = replay_cross_fitted(&fit, &inp.holdout, &fx_h, &th_h)?;
    // 5a. The forecast: the holdout runs with nothing of themselves used.
    let forecast = forecast::forecast(&fit, &th_t, &fx_h)?;
    let where_after = localise(&inp.target, &after_t);
    // 5b. The strategy effect, judged on the blocks its identification held out.
    let strategy = match (strategy, cfg.strategy_effect && !cfg.measured_split) {
        (Some(s), true) => {
            let pairing = strategy::Pairing {
                cat: &cat,
                allowed: &allowed,
                w: &w,
            };
            strategy::evaluate(inp, s, &fx_t, &sims_t, cfg.select.penalty_per_param, idle, &pairing)?.map(|mut e| {
                let best_physical = sel.chosen.first().map(|c| c.score).unwrap_or(f64::NEG_INFINITY);
                let pair = e.joint.first().filter(|j| j.score > e.score);
                let best = pair.map(|j| j.score).unwrap_or(e.score);
                e.named = best > cfg.select.margin && best > best_physical;
                e.named_with = pair.filter(|_| e.named).map(|j| j.effect.clone());
                e
            })
        }
        _ => None,
    };
    // 6. Report.
    let found = Findings {
        base,
        sel,
        sig_t,
        sig_h,
        sims_t,
        sims_h,
        after_t,
        after_h,
        forecast,
        dropped,
        where_per_run,
        th_h,
        st_h,
        where_before,
        where_after,
        decisions,
        battery_balance,
        strategy,
        excluded,
        oscillating,
    };
    Ok(assemble::report(inp, cfg, &cat, found))
}
