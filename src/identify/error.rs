//! Why a strategy could not be identified or replayed.

/// Every way `emsc identify` can refuse its input.
#[derive(Debug, thiserror::Error, miette::Diagnostic)]
pub enum IdentifyError {
    #[error("strategy {strategy} marks nothing as free: there is nothing to identify")]
    #[diagnostic(
        code(emsc::identify::nothing_free),
        help("mark a value free with `fit`: `param v_stop : km/h = 22 km/h fit in [10 km/h, 40 km/h];` or `table v_hyb(trq: Nm) -> km/h fit in [0 km/h, 150 km/h] {{ … }}` (docs/identify.md)")
    )]
    NothingFree { strategy: String },

    #[error("run `{run}` has no `{channel}` channel: the replay needs it {purpose}")]
    #[diagnostic(
        code(emsc::identify::missing_channel),
        help("map the log's column to `{channel}` in the column map (docs/gap.md lists the channels and units)")
    )]
    MissingChannel {
        run: String,
        channel: &'static str,
        purpose: String,
    },

    #[error("vehicle {vehicle} calibrates `{name}`, which the strategy marks free: the fitted value written into the strategy would be overridden by the vehicle file")]
    #[diagnostic(
        code(emsc::identify::calibrated_by_vehicle),
        help("remove `{name}` from `calibration` in the vehicle file, or do not mark it `fit`")
    )]
    CalibratedByVehicle { vehicle: String, name: String },

    #[error("no run to fit on")]
    #[diagnostic(code(emsc::identify::no_runs), help("name at least one measured run with --runs"))]
    NoRuns,

    #[error("run `{run}` has {n} steps: too short to compare decisions")]
    #[diagnostic(code(emsc::identify::short_run), help("use runs of at least 10 s"))]
    ShortRun { run: String, n: usize },

    #[error("run `{run}` is on a {run_dt_s} s grid, the strategy is compiled for {strategy_dt_s} s")]
    #[diagnostic(
        code(emsc::identify::step),
        help("import the runs at the strategy's step (the CLI does this with --dt)")
    )]
    StepMismatch {
        run: String,
        run_dt_s: f64,
        strategy_dt_s: f64,
    },

    #[error("held-out steps given for {given} runs, but {runs} runs are fitted (each needs one flag per step)")]
    #[diagnostic(code(emsc::identify::held_steps))]
    HeldSteps { runs: usize, given: usize },

    #[error("every step of the fitting runs is held out: nothing is left to fit on")]
    #[diagnostic(
        code(emsc::identify::nothing_to_fit),
        help("hold out less (shorter --held-out-windows), or give more fitting runs")
    )]
    NothingToFit,

    #[error("the strategy does not compile with its prior values: {reason}")]
    #[diagnostic(code(emsc::identify::prior))]
    Prior { reason: String },
}
