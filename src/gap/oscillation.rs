//! Runs whose closed-loop replay oscillates at the model step. At a coarse
//! step a strategy that feeds back its previous output (`prev(eng_trq)`)
//! can fight the driver's speed loop: the request flips between traction
//! and braking every step and the replay's energy is the oscillation's,
//! not the car's (docs/physics.md, "Checks of a run"). Such a run is kept
//! (every run at that step is usually alike) but listed, and `emsc gap`
//! without `--dt` refines its step until none is left.

use super::error::GapError;
use super::import::Run;
use super::replay::{RunEffects, Sim};
use super::{known_fx, replay_all, Config, Input};
use crate::sim::checks;

/// A run whose replay with the vehicle as written oscillates.
#[derive(Clone, Debug, PartialEq, serde::Serialize, schemars::JsonSchema)]
pub struct Oscillating {
    pub run: String,
    /// `base`, `target` or `holdout`.
    pub set: &'static str,
    /// Share of the steps whose driver request flipped sign right after a flip.
    pub request_alternation_share: f64,
    /// The model step it was replayed at, s.
    pub dt_s: f64,
}

impl Oscillating {
    /// One line: which run, how much of it alternates, at which step.
    pub fn why(&self) -> String {
        format!(
            "{} ({}) at {} s: {}",
            self.run,
            self.set,
            self.dt_s,
            checks::alternation_text(self.request_alternation_share)
        )
    }
}

/// The runs of `set` whose replays `sims` oscillate.
pub(super) fn listed(runs: &[Run], sims: &[Sim], set: &'static str) -> Vec<Oscillating> {
    runs.iter()
        .zip(sims)
        .filter(|(_, s)| checks::oscillates(s.request_alternation_share))
        .map(|(r, s)| Oscillating {
            run: r.name.clone(),
            set,
            request_alternation_share: s.request_alternation_share,
            dt_s: r.dt_s,
        })
        .collect()
}

/// Every run of `inp` replayed once with the vehicle as written (its known
/// inputs only), and the ones whose closed loop oscillates: what the choice
/// of the model step probes before a diagnosis.
pub fn oscillating_runs(inp: &Input<'_>, cfg: &Config) -> Result<Vec<Oscillating>, GapError> {
    let mut out = Vec::new();
    for (runs, set) in [(&inp.base, "base"), (&inp.target, "target"), (&inp.holdout, "holdout")] {
        let sims = replay_all(inp, runs, &known_fx(runs, &RunEffects::default(), cfg))?;
        out.extend(listed(runs, &sims, set));
    }
    Ok(out)
}
