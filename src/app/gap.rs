//! `emsc gap` as a call: the files named, read; the diagnosis returned.

use super::logs::{load_map, load_runs, warn_once};
use super::Warn;
use crate::gap::report::Report;
use crate::gap::{Config, EffectId, Input};
use crate::hcu::Controller;
use std::path::PathBuf;

/// What `emsc gap` is asked (its command-line options, docs/gap.md).
#[derive(Clone, Debug, Default)]
pub struct GapRequest {
    pub vehicle: PathBuf,
    pub strategy: Option<PathBuf>,
    pub columns: PathBuf,
    pub base: Vec<PathBuf>,
    pub target: Vec<PathBuf>,
    pub holdout: Vec<PathBuf>,
    /// `all` or a comma-separated list of catalogue names (and `strategy`).
    pub effects: String,
    pub known_input: bool,
    pub measured_split: bool,
    /// `None`: the step that suits the strategy's timers.
    pub dt: Option<f64>,
}

/// The candidate effects `list` names, and whether the `strategy` effect is among them.
pub fn effects(list: &str) -> miette::Result<(Vec<EffectId>, bool)> {
    if list == "all" {
        return Ok((crate::gap::effects::selectable(), true));
    }
    let strategy = list.split(',').any(|n| n.trim() == "strategy");
    let mut ids = Vec::new();
    for n in list
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty() && *s != "strategy")
    {
        match EffectId::from_name(n) {
            Some(id) => ids.push(id),
            None => {
                return Err(miette::miette!(
                    "--effects: unknown effect `{n}`; the catalogue has: {}, strategy",
                    crate::gap::effects::names().join(", ")
                ))
            }
        }
    }
    Ok((ids, strategy))
}

/// Finest step the choice of `emsc gap`'s model step goes down to: the
/// default of `emsc run`, sound for every bundled vehicle.
const FINEST_CHOSEN_STEP_S: f64 = 0.1;

/// Coarser steps tried before it, coarsest first.
const CHOSEN_STEPS_S: [f64; 3] = [0.5, 0.2, FINEST_CHOSEN_STEP_S];

/// A strategy set up at a step, and the runs imported at that step.
struct AtStep {
    setup: crate::setup::Setup,
    base: Vec<crate::gap::import::Run>,
    target: Vec<crate::gap::import::Run>,
    holdout: Vec<crate::gap::import::Run>,
}

fn factory(setup: &crate::setup::Setup) -> impl Fn() -> Box<dyn Controller> + Sync {
    let chunk = setup.compiled.chunk.clone();
    move || -> Box<dyn Controller> {
        Box::new(crate::vm::Vm::new(chunk.clone()).unwrap_or_else(|e| unreachable!("verified chunk: {e}")))
    }
}

/// Diagnose the gap: the strategy compiled once (each replay gets its own
/// VM and plant), the runs imported at its step, the effects selected.
/// Without `--dt` the step is the coarsest that suits the strategy's timers
/// and at which no run's closed-loop replay oscillates (down to 0.1 s;
/// `crate::gap::oscillation`): a coarse step is faster, but one that
/// oscillates would diagnose the oscillation.
pub fn diagnose(r: &GapRequest, warn: Warn) -> miette::Result<Report> {
    let map = load_map(&r.columns)?;
    let (effects, strategy_effect) = effects(&r.effects)?;
    let cfg = Config {
        effects,
        known_aux: r.known_input,
        measured_split: r.measured_split,
        strategy_effect,
        ..Config::default()
    };
    let at = |setup: crate::setup::Setup| -> miette::Result<AtStep> {
        let dt = setup.compiled.chunk.dt_s;
        Ok(AtStep {
            base: load_runs(&r.base, &map, dt)?,
            target: load_runs(&r.target, &map, dt)?,
            holdout: load_runs(&r.holdout, &map, dt)?,
            setup,
        })
    };
    let mut cur = at(super::strategy::setup_at_suited_step(
        &r.vehicle,
        r.strategy.as_deref(),
        r.dt,
        warn,
    )?)?;
    if r.dt.is_none() {
        loop {
            let dt = cur.setup.compiled.chunk.dt_s;
            let Some(&finer) = CHOSEN_STEPS_S.iter().find(|&&d| d < dt - 1e-12) else {
                break;
            };
            let make = factory(&cur.setup);
            let probe = Input {
                spec: &cur.setup.vehicle.spec,
                make: &make,
                base: cur.base.clone(),
                target: cur.target.clone(),
                holdout: cur.holdout.clone(),
            };
            let osc = crate::gap::oscillation::oscillating_runs(&probe, &cfg)?;
            let Some(worst) = osc
                .iter()
                .max_by(|a, b| a.request_alternation_share.total_cmp(&b.request_alternation_share))
            else {
                break;
            };
            warn(&format!(
                "note: --dt not given: at {dt} s the closed loop oscillates on {} of the runs (the worst, {}, flips its request in {:.1} % of the steps), so the model steps at {finer} s\n",
                osc.len(),
                worst.run,
                worst.request_alternation_share * 100.0
            ));
            let vehicle = cur.setup.vehicle.clone();
            let opts = crate::setup::SetupOptions {
                dt_s: finer,
                ..Default::default()
            };
            // The strategy's warnings were said at the first step.
            cur = at(super::strategy::setup(
                vehicle,
                &r.vehicle,
                r.strategy.as_deref(),
                &opts,
                &mut |_| {},
            )?)?;
        }
    }
    let AtStep {
        setup,
        base,
        target,
        holdout,
    } = cur;
    warn_once(base.iter().chain(&target).chain(&holdout), warn);
    let make = factory(&setup);
    let input = Input {
        spec: &setup.vehicle.spec,
        make: &make,
        base,
        target,
        holdout,
    };
    Ok(crate::gap::diagnose_with(&input, &cfg, Some(&setup))?)
}
