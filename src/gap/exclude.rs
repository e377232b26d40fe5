//! Runs the model cannot follow are left out of the diagnosis. A replay
//! that falls behind its log (a launch it cannot make, a speed it cannot
//! reach) compares energies of different drives: fitted or scored, it would
//! turn a traction limit into a "gap". Each run is replayed once with the
//! vehicle as written (its known inputs only) and checked; the ones off by
//! more than the follow bounds are excluded and listed with why.

use super::error::GapError;
use super::follow::{self, Follow};
use super::import::Run;
use super::oscillation::{self, Oscillating};
use super::replay::{RunEffects, Sim};
use super::{known_fx, replay_all, Config, Input};

/// A run left out because the model did not follow it.
#[derive(Clone, Debug, serde::Serialize, schemars::JsonSchema)]
pub struct Excluded {
    pub run: String,
    /// `base`, `target` or `holdout`.
    pub set: &'static str,
    pub follow: Follow,
}

impl Excluded {
    /// One line: which run, and by how much the model fell off its log.
    pub fn why(&self) -> String {
        format!(
            "{} ({}): the model did not follow it — speed error up to {:.1} km/h, distance {:+.1} % (bounds {} km/h, {} %)",
            self.run,
            self.set,
            self.follow.max_speed_error_kmh,
            self.follow.distance_error_pct,
            follow::MAX_SPEED_ERROR_KMH,
            follow::MAX_DISTANCE_ERROR_PCT
        )
    }
}

/// What is left after the follow check.
pub(super) struct Followed<'a> {
    /// `inp` without the runs the model does not follow.
    pub input: Input<'a>,
    pub excluded: Vec<Excluded>,
    /// The kept base runs replayed with the vehicle as written (the base
    /// calibration starts from them).
    pub base_sims: Vec<Sim>,
    /// Kept runs whose replay oscillates at the model step (`oscillation.rs`).
    pub oscillating: Vec<Oscillating>,
}

/// `inp` without the runs the model does not follow, and those runs. An
/// error when every target run, or every base run given, is excluded.
pub(super) fn unfollowed<'a>(inp: &Input<'a>, cfg: &Config) -> Result<Followed<'a>, GapError> {
    let mut excluded = Vec::new();
    let mut oscillating = Vec::new();
    let mut keep = |runs: &[Run], set: &'static str| -> Result<(Vec<Run>, Vec<Sim>), GapError> {
        let sims = replay_all(inp, runs, &known_fx(runs, &RunEffects::default(), cfg))?;
        let mut kept = Vec::with_capacity(runs.len());
        let mut kept_sims = Vec::with_capacity(runs.len());
        for (r, s) in runs.iter().zip(sims) {
            match follow::check(r, &s) {
                Some(f) if !f.followed => excluded.push(Excluded {
                    run: r.name.clone(),
                    set,
                    follow: f,
                }),
                _ => {
                    kept.push(r.clone());
                    kept_sims.push(s);
                }
            }
        }
        // Without a holdout the diagnosis still stands; without base or target runs it does not.
        if kept.is_empty() && !runs.is_empty() && set != "holdout" {
            let lines: Vec<String> = excluded.iter().filter(|e| e.set == set).map(Excluded::why).collect();
            return Err(GapError::NothingFollowed {
                set,
                runs: lines.join("; "),
            });
        }
        oscillating.extend(oscillation::listed(&kept, &kept_sims, set));
        Ok((kept, kept_sims))
    };
    let (base, base_sims) = keep(&inp.base, "base")?;
    let (target, _) = keep(&inp.target, "target")?;
    let (holdout, _) = keep(&inp.holdout, "holdout")?;
    Ok(Followed {
        input: Input {
            spec: inp.spec,
            make: inp.make,
            base,
            target,
            holdout,
        },
        excluded,
        base_sims,
        oscillating,
    })
}
