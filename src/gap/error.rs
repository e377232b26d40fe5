//! Why a diagnosis cannot be made.

/// An error of `emsc gap`, pointing at the run or setting at fault.
#[derive(Debug, thiserror::Error, miette::Diagnostic)]
pub enum GapError {
    #[error("effect `{name}` cannot be named (it is part of the base calibration, or unknown)")]
    #[diagnostic(code(emsc::gap::unknown_effect), help("the catalogue has: {catalogue}"))]
    UnknownEffect { name: String, catalogue: String },
    #[error("the `strategy` effect could not be evaluated: {reason}")]
    #[diagnostic(code(emsc::gap::strategy))]
    Strategy { reason: String },
    #[error("no --target runs")]
    #[diagnostic(code(emsc::gap::no_target), help("name the measured runs to diagnose with --target"))]
    NoTarget,
    #[error("no {set} run can be compared: the model followed none of them: {runs}")]
    #[diagnostic(
        code(emsc::gap::nothing_followed),
        help("check the speed channel's unit and the vehicle's power and mass: a replay that falls behind its log compares different drives")
    )]
    NothingFollowed { set: &'static str, runs: String },
    #[error("run `{run}` has no channel to compare (battery power, fuel or CO2 measured and simulated)")]
    #[diagnostic(
        code(emsc::gap::no_channel),
        help("map a battery power, fuel or CO2 column of the run in the column map")
    )]
    NoChannel { run: String },
    #[error("run `{run}` {what}")]
    #[diagnostic(
        code(emsc::gap::dead_run),
        help("check the column map (column names, units, sign) or leave the run out")
    )]
    DeadRun { run: String, what: String },
    #[error(transparent)]
    #[diagnostic(transparent)]
    Replay(#[from] super::replay::ReplayError),
}
