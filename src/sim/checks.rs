//! A run's checks of itself: does its energy balance close, did it follow
//! the cycle, is every figure a number. A run that fails one must say so
//! (docs/physics.md, "Checks of a run"), never print a normal-looking summary.

use super::summary::Summary;
use serde::Serialize;

/// Largest relative energy-audit residual of a sound run (0.5 %).
pub const MAX_AUDIT_RESIDUAL: f64 = 5e-3;
/// Largest speed deviation from the cycle of a run that followed it, km/h.
pub const MAX_SPEED_ERROR_KMH: f64 = 5.0;
/// Largest distance deviation from the cycle of a run that followed it, %.
pub const MAX_DISTANCE_ERROR_PCT: f64 = 2.0;
/// Largest share of steps whose driver request flips sign right after a
/// flip. A sound run stays under 2 % at any step (the bundled vehicles on
/// the WLTC at 0.1-1 s: ≤ 0.7 %, V2 1.7 % at 0.2 s); a speed loop that
/// oscillates at a coarse step (a strategy's one-step `prev` feedback
/// against the driver's gain) reaches 6-51 %.
pub const MAX_REQUEST_ALTERNATION: f64 = 0.05;

/// Whether a run whose driver request alternates in `share` of its steps
/// oscillates.
pub fn oscillates(share: f64) -> bool {
    share > MAX_REQUEST_ALTERNATION
}

/// What an alternation `share` says, with the bounds it is judged by (the
/// run's finding and `emsc gap`'s list both use it).
pub fn alternation_text(share: f64) -> String {
    format!(
        "the driver's request flipped between traction and braking from one step to the next in {:.1} % of the steps (a sound run: under 2 %; flagged above {} %)",
        share * 100.0,
        MAX_REQUEST_ALTERNATION * 100.0
    )
}

/// The outcome of the checks, also written into the JSON summary (`checks`).
#[derive(Clone, Debug, PartialEq, Serialize, schemars::JsonSchema)]
pub struct Checks {
    /// The energy audit closes within [`MAX_AUDIT_RESIDUAL`].
    pub audit_closes: bool,
    /// Speed and distance within [`MAX_SPEED_ERROR_KMH`] / [`MAX_DISTANCE_ERROR_PCT`] of the cycle.
    pub followed: bool,
    /// Figures that are not finite numbers (JSON path), e.g. `phases[2].co2_g_per_km`.
    pub non_finite: Vec<String>,
    /// One sentence per failed check.
    pub findings: Vec<String>,
}

impl Checks {
    pub fn all_pass(&self) -> bool {
        self.findings.is_empty()
    }
}

impl Summary {
    /// Check the run against its own energy balance and its cycle.
    pub fn checks(&self) -> Checks {
        let mut findings = Vec::new();
        let r = self.energy_audit.residual_rel;
        let audit_closes = r.is_finite() && r <= MAX_AUDIT_RESIDUAL;
        if !audit_closes {
            findings.push(format!(
                "the energy audit does not close: residual {:.2} % of the energy flows (sound runs stay below {} %); the model is outside the range it is valid for (check the vehicle's figures)",
                r * 100.0,
                MAX_AUDIT_RESIDUAL * 100.0
            ));
        }
        let d_pct = if self.target_distance_km > 0.0 {
            (self.distance_km / self.target_distance_km - 1.0) * 100.0
        } else {
            0.0
        };
        let followed = self.max_speed_error_kmh.is_finite()
            && self.max_speed_error_kmh <= MAX_SPEED_ERROR_KMH
            && d_pct.is_finite()
            && d_pct.abs() <= MAX_DISTANCE_ERROR_PCT;
        if !followed {
            findings.push(format!(
                "the car did not follow the cycle: up to {:.1} km/h off the target speed, distance {:.3} km of {:.3} km ({d_pct:+.1} %); bounds {MAX_SPEED_ERROR_KMH} km/h and {MAX_DISTANCE_ERROR_PCT} %: its figures are not the cycle's",
                self.max_speed_error_kmh, self.distance_km, self.target_distance_km
            ));
        }
        if oscillates(self.request_alternation_share) {
            findings.push(format!(
                "{}: the closed loop oscillates at this step of {} s and its figures are not the vehicle's; run with a smaller --dt (the default 0.1 s)",
                alternation_text(self.request_alternation_share),
                self.dt_s
            ));
        }
        let mut non_finite = Vec::new();
        if let Ok(v) = serde_json::to_value(self) {
            nulls(&v, String::new(), &mut non_finite);
        }
        if !non_finite.is_empty() {
            findings.push(format!("figures that are not numbers: {}", non_finite.join(", ")));
        }
        Checks {
            audit_closes,
            followed,
            non_finite,
            findings,
        }
    }
}

/// Paths of the `null`s in `v` (serde writes a NaN or an infinity as `null`).
fn nulls(v: &serde_json::Value, path: String, out: &mut Vec<String>) {
    match v {
        serde_json::Value::Null => out.push(path),
        serde_json::Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                nulls(x, format!("{path}[{i}]"), out);
            }
        }
        serde_json::Value::Object(m) => {
            for (k, x) in m {
                let p = if path.is_empty() {
                    k.clone()
                } else {
                    format!("{path}.{k}")
                };
                nulls(x, p, out);
            }
        }
        _ => {}
    }
}
