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

/// Diagnose the gap: the strategy compiled once (each replay gets its own
/// VM and plant), the runs imported at its step, the effects selected.
pub fn diagnose(r: &GapRequest, warn: Warn) -> miette::Result<Report> {
    let map = load_map(&r.columns)?;
    let setup = super::strategy::setup_at_suited_step(&r.vehicle, r.strategy.as_deref(), r.dt, warn)?;
    let dt = setup.compiled.chunk.dt_s;
    let chunk = setup.compiled.chunk.clone();
    let make = move || -> Box<dyn Controller> {
        Box::new(crate::vm::Vm::new(chunk.clone()).unwrap_or_else(|e| unreachable!("verified chunk: {e}")))
    };
    let (effects, strategy_effect) = effects(&r.effects)?;
    let base = load_runs(&r.base, &map, dt)?;
    let target = load_runs(&r.target, &map, dt)?;
    let holdout = load_runs(&r.holdout, &map, dt)?;
    warn_once(base.iter().chain(&target).chain(&holdout), warn);
    let cfg = Config {
        effects,
        known_aux: r.known_input,
        measured_split: r.measured_split,
        strategy_effect,
        ..Config::default()
    };
    let input = Input {
        spec: &setup.vehicle.spec,
        make: &make,
        base,
        target,
        holdout,
    };
    Ok(crate::gap::diagnose_with(&input, &cfg, Some(&setup))?)
}
