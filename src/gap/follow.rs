//! The follow check: did the replay drive the logged speed? A run the model
//! cannot follow (a launch it cannot make, a speed it cannot reach) is not
//! comparable with its log, and the report says so.

use super::columns::Channel;
use super::import::Run;
use super::replay::Sim;

/// A replay further off than this anywhere has not followed its log, km/h.
pub const MAX_SPEED_ERROR_KMH: f64 = 5.0;
/// ... or whose distance is off by more than this, %.
pub const MAX_DISTANCE_ERROR_PCT: f64 = 2.0;

#[derive(Clone, Debug, serde::Serialize, schemars::JsonSchema)]
pub struct Follow {
    pub max_speed_error_kmh: f64,
    /// (model − log) / log distance, %.
    pub distance_error_pct: f64,
    pub followed: bool,
}

/// The follow check of one replay (`None` without a speed channel).
pub fn check(run: &Run, sim: &Sim) -> Option<Follow> {
    let v = run.get(Channel::Speed)?;
    let n = v.len().min(sim.v.len());
    if n == 0 {
        return None;
    }
    let max_err = (0..n).map(|k| (sim.v[k] - v[k]).abs()).fold(0.0, f64::max) * 3.6;
    let (d_log, d_sim) = (v[..n].iter().sum::<f64>(), sim.v[..n].iter().sum::<f64>());
    let dist = if d_log > 0.0 {
        100.0 * (d_sim - d_log) / d_log
    } else {
        0.0
    };
    Some(Follow {
        max_speed_error_kmh: max_err,
        distance_error_pct: dist,
        followed: max_err <= MAX_SPEED_ERROR_KMH && dist.abs() <= MAX_DISTANCE_ERROR_PCT,
    })
}
