//! The `strategy` effect: the strategy's free calibration (the values its
//! file marks `fit`) re-identified on the target runs (`emsc identify`),
//! judged like the physical effects on blocks it never saw. It is fitted
//! twice, on the even and on the odd cross-validation blocks, and each
//! replay is taken only on the blocks its fit held out; its held-out gain is
//! the share of the residual it removes on the selection's own measure
//! (`joint.rs`), its score that gain less the selection's penalty per
//! identified value. It is also scored paired with each physical effect.

use super::columns::Channel;
use super::effects::Effect;
use super::energy::gap_set;
use super::import::Run;
use super::joint::{self, JointEffect, Replays};
use super::replay::{replay, RunEffects, Sim};
use super::report::GapSet;
use super::{GapError, Input};
use crate::hcu::Controller;
use crate::identify::{self, search::Role, IdentifyError};
use crate::setup::{load, Setup, SetupOptions};
use rayon::prelude::*;
use std::collections::BTreeMap;

/// Step the identification replays at (the runs are averaged onto it).
const IDENTIFY_DT_S: f64 = 0.5;

/// A value the effect moved.
#[derive(Clone, Debug, serde::Serialize, schemars::JsonSchema)]
pub struct ValueMove {
    pub name: String,
    pub unit: String,
    pub prior: f64,
    /// Fitted on the even blocks, and on the odd ones.
    pub fitted_even: f64,
    pub fitted_odd: f64,
}

/// The effect's evaluation.
#[derive(Clone, Debug, serde::Serialize, schemars::JsonSchema)]
pub struct StrategyEffect {
    /// Share of the held-out residual removed (the selection's measure).
    pub gain: f64,
    /// Gain less the penalty per identified value.
    pub score: f64,
    pub identified_values: usize,
    pub gap_before: GapSet,
    pub gap_after: GapSet,
    /// Engine-on disagreement with the car before / after (decision channel).
    pub disagreement_before: Option<f64>,
    pub disagreement_after: Option<f64>,
    pub values: Vec<ValueMove>,
    /// The strategy paired with each physical effect (`joint.rs`), best
    /// score first.
    pub joint: Vec<JointEffect>,
    /// Named by the selection: its score (or its best pair's) beats the
    /// margin and every physical effect's first-round score.
    pub named: bool,
    /// The physical effect named with it, when the pair scores best.
    pub named_with: Option<String>,
    #[serde(skip)]
    pub sims: Vec<Sim>,
}

fn setup_at(s: &Setup, dt_s: f64, text: &str) -> Result<Setup, GapError> {
    let src = crate::diag::SourceFile::new(s.strategy.name.clone(), text);
    load(
        s.vehicle.clone(),
        src,
        &SetupOptions {
            dt_s,
            ..Default::default()
        },
    )
    .map_err(|e| GapError::Strategy { reason: format!("{e}") })
}

/// The physical effects the strategy may be paired with.
pub(super) struct Pairing<'a> {
    pub cat: &'a [Box<dyn Effect>],
    pub allowed: &'a [bool],
    pub w: &'a BTreeMap<Channel, f64>,
}

/// Evaluate the effect on the target runs (replayed with the base model
/// effects `fx`, as `base_sims`), alone and paired with each physical
/// effect. `None` when the strategy marks nothing free.
pub(super) fn evaluate(
    inp: &Input<'_>,
    setup: &Setup,
    fx: &[RunEffects],
    base_sims: &[Sim],
    penalty_per_value: f64,
    idle_radps: Option<f64>,
    pairing: &Pairing<'_>,
) -> Result<Option<StrategyEffect>, GapError> {
    let free = match identify::free_values(setup) {
        Ok(f) => f,
        Err(identify::IdentifyError::NothingFree { .. }) => return Ok(None),
        Err(e) => return Err(GapError::Strategy { reason: format!("{e}") }),
    };
    let dt = inp.target.first().map(|r| r.dt_s).unwrap_or(IDENTIFY_DT_S);
    let k = ((IDENTIFY_DT_S / dt).round() as usize).max(1);
    let id_setup = setup_at(setup, dt * k as f64, &setup.strategy.text)?;
    let coarse: Vec<Run> = inp.target.iter().map(|r| r.decimated(k)).collect();
    // Fit on one parity (the other held out); the fine-grid parity of each step.
    // Held on the coarse grid: a coarse step holding any fine step of the
    // other parity (the fine grid's blocks are the ones judged).
    let fine_par: Vec<Vec<u8>> = inp.target.iter().map(|r| r.parities()).collect();
    let fit_on = |parity: u8| -> Result<identify::Identified, identify::IdentifyError> {
        let held: Vec<Vec<bool>> = coarse
            .iter()
            .zip(&fine_par)
            .map(|(c, fp)| {
                (0..c.n)
                    .map(|i| {
                        fp[(i * k).min(fp.len())..((i + 1) * k).min(fp.len())]
                            .iter()
                            .any(|&p| p != parity)
                    })
                    .collect()
            })
            .collect();
        identify::identify(&identify::Input {
            setup: &id_setup,
            fit: &coarse,
            holdout: &[],
            held_windows: &[],
            held_steps: &held,
            // As `emsc identify` does by default.
            first_guesses: true,
        })
    };
    // A target with a single block (or too short) leaves one parity
    // without steps: the effect cannot be judged, so it is not offered.
    let (even, odd) = match (fit_on(0), fit_on(1)) {
        (Ok(a), Ok(b)) => (a, b),
        (Err(IdentifyError::NothingToFit | IdentifyError::ShortRun { .. }), _)
        | (_, Err(IdentifyError::NothingToFit | IdentifyError::ShortRun { .. })) => return Ok(None),
        (Err(e), _) | (_, Err(e)) => return Err(GapError::Strategy { reason: format!("{e}") }),
    };
    // Replays: the strategy fitted on the odd blocks predicts the even ones, and back.
    let replay_with = |text: &str| -> Result<Vec<Sim>, GapError> {
        let s = setup_at(setup, dt, text)?;
        let make = || -> Box<dyn Controller> { Box::new(s.controller()) };
        inp.target
            .par_iter()
            .zip(fx)
            .map(|(r, f)| replay(inp.spec, r, &make, f).map_err(GapError::from))
            .collect()
    };
    let for_even = replay_with(&odd.text)?;
    let for_odd = replay_with(&even.text)?;
    let sims: Vec<Sim> = for_even
        .iter()
        .cloned()
        .zip(&for_odd)
        .zip(&inp.target)
        .map(|((e, o), r)| e.spliced(o, &r.parities()))
        .collect();
    let identified_values = even
        .report
        .values
        .iter()
        .zip(&odd.report.values)
        .filter(|(a, b)| a.role != Role::Unidentified || b.role != Role::Unidentified)
        .count();
    let values = free
        .iter()
        .zip(even.report.values.iter().zip(&odd.report.values))
        .filter(|(_, (a, b))| a.role != Role::Unidentified || b.role != Role::Unidentified)
        .map(|(f, (a, b))| ValueMove {
            name: f.name.clone(),
            unit: f.unit.clone(),
            prior: a.prior,
            fitted_even: a.fitted,
            fitted_odd: b.fitted,
        })
        .collect();
    let scored = joint::evaluate(
        &inp.target,
        &Replays {
            base: base_sims,
            spliced: &sims,
            fold: [&for_odd, &for_even],
        },
        pairing.cat,
        pairing.allowed,
        pairing.w,
        identified_values,
        penalty_per_value,
    )?;
    let gain = scored.gain;
    let dis = |s: &[Sim]| super::decisions::compare(&inp.target, s, idle_radps).map(|d| d.disagreement);
    Ok(Some(StrategyEffect {
        gain,
        score: gain - penalty_per_value * identified_values as f64,
        identified_values,
        gap_before: gap_set(&inp.target, base_sims, inp.spec),
        gap_after: gap_set(&inp.target, &sims, inp.spec),
        disagreement_before: dis(base_sims),
        disagreement_after: dis(&sims),
        values,
        joint: scored.pairs,
        named: false,
        named_with: None,
        sims,
    }))
}
