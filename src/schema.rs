//! JSON Schemas of the command outputs (`docs/schema/*.schema.json`),
//! generated from the very types that serialize them, so the schema cannot
//! drift from the output: `tests/it/schema.rs` fails when the committed
//! files differ (`EMSC_BLESS=1` rewrites them) and validates real outputs
//! against them.

use crate::sim::checks::Checks;
use crate::sim::summary::Summary;

/// `emsc run --format json` (a single run): the summary with its checks.
#[derive(schemars::JsonSchema)]
#[allow(dead_code)] // only its schema is used
struct RunOutput {
    #[serde(flatten)]
    summary: Summary,
    checks: Checks,
    /// With `--cs-correction`.
    #[serde(skip_serializing_if = "Option::is_none")]
    cs_correction: Option<crate::sim::cs_correction::CsCorrection>,
}

/// Every schema: (file name under `docs/schema/`, its JSON text).
pub fn all() -> Vec<(&'static str, String)> {
    let text = |s: schemars::Schema| serde_json::to_string_pretty(&s).unwrap_or_default() + "\n";
    vec![
        ("run.schema.json", text(schemars::schema_for!(RunOutput))),
        (
            "run_wltp_ovc.schema.json",
            text(schemars::schema_for!(crate::sim::wltp::OvcReport)),
        ),
        (
            "gap.schema.json",
            text(schemars::schema_for!(crate::gap::report::Report)),
        ),
        (
            "identify.schema.json",
            text(schemars::schema_for!(crate::identify::Report)),
        ),
    ]
}
