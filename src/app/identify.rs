//! `emsc identify` as a call: the files named, read; the identified
//! strategy (its text and report) or the replay's agreement returned.

use super::logs::{load_map, load_runs, warn_once};
use super::Warn;
use crate::identify::{Agreement, Identified, Input};
use std::path::PathBuf;

/// What `emsc identify` is asked (its command-line options, docs/identify.md).
#[derive(Clone, Debug, Default)]
pub struct IdentifyRequest {
    pub strategy: PathBuf,
    pub vehicle: PathBuf,
    pub columns: PathBuf,
    pub runs: Vec<PathBuf>,
    pub holdout: Vec<PathBuf>,
    /// `FROM:TO` windows (s) of the fitting runs held out.
    pub held_out_windows: Vec<String>,
    /// `None`: the step that suits the strategy's timers.
    pub dt: Option<f64>,
    /// Start from first guesses read off the runs (the default; `--from-prior`
    /// turns it off; docs/identify.md).
    pub first_guesses: bool,
}

/// What the request's files give: the strategy set up and the runs imported at its step.
struct Loaded {
    setup: crate::setup::Setup,
    fit: Vec<crate::measured::import::Run>,
    holdout: Vec<crate::measured::import::Run>,
}

fn load(r: &IdentifyRequest, warn: Warn) -> miette::Result<Loaded> {
    let map = load_map(&r.columns)?;
    let setup = super::strategy::setup_at_suited_step(&r.vehicle, Some(&r.strategy), r.dt, warn)?;
    let dt = setup.compiled.chunk.dt_s;
    let fit = load_runs(&r.runs, &map, dt)?;
    let holdout = load_runs(&r.holdout, &map, dt)?;
    warn_once(fit.iter().chain(&holdout), warn);
    Ok(Loaded { setup, fit, holdout })
}

/// Fit the strategy's free values to the runs.
pub fn identify(r: &IdentifyRequest, warn: Warn) -> miette::Result<Identified> {
    let l = load(r, warn)?;
    let windows = super::logs::parse_windows(&r.held_out_windows, "--held-out-windows")?;
    Ok(crate::identify::identify(&Input {
        setup: &l.setup,
        fit: &l.fit,
        holdout: &l.holdout,
        held_windows: &windows,
        held_steps: &[],
        first_guesses: r.first_guesses,
    })?)
}

/// The open-loop replay of a strategy as it is.
pub struct Replay {
    /// Each run's agreement, by run name.
    pub runs: Vec<(String, Agreement)>,
    pub pooled: Agreement,
    pub strategy: String,
    pub vehicle: String,
}

/// The strategy as it is, replayed open loop on every run (fitting and held out).
pub fn replay(r: &IdentifyRequest, warn: Warn) -> miette::Result<Replay> {
    let mut l = load(r, warn)?;
    l.fit.append(&mut l.holdout);
    let (runs, pooled) = crate::identify::replay_runs(&l.setup, &l.fit)?;
    Ok(Replay {
        runs,
        pooled,
        strategy: l.setup.strategy.name.clone(),
        vehicle: l.setup.vehicle.file.name.clone(),
    })
}
