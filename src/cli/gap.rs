//! `emsc gap`: diagnose the sim-to-real gap on measured runs (docs/gap.md).

use emsc::app::gap::GapRequest;
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    Text,
    Json,
}

#[derive(clap::Args, Debug)]
pub struct GapArgs {
    /// Vehicle file (`vehicles/*.ron`).
    #[arg(long)]
    pub vehicle: PathBuf,
    /// Strategy (`.ems`) instead of the vehicle's default.
    #[arg(long)]
    pub strategy: Option<PathBuf>,
    /// Column map (`measured/<dataset>.ron`).
    #[arg(long)]
    pub columns: PathBuf,
    /// Calibration runs (nominal conditions): CSV files (`.csv`, `.csv.gz`) or folders of them;
    /// `FILE@FROM:TO` takes the part of a run between FROM and TO s (TO empty: to the end).
    #[arg(long, num_args = 1.., required = true)]
    pub base: Vec<PathBuf>,
    /// Runs whose gap is diagnosed.
    #[arg(long, num_args = 1.., required = true)]
    pub target: Vec<PathBuf>,
    /// Runs not used to choose the effects or to fit their global values. Two
    /// figures: cross-fitted (per-run values fitted on each run's own
    /// alternate 60 s blocks) and forecast (nothing of the run used: per-run
    /// values predicted from covariates; docs/gap.md, "Forecast for unseen runs").
    #[arg(long, num_args = 1..)]
    pub holdout: Vec<PathBuf>,
    /// Candidate effects: `all` or a comma-separated list of catalogue names.
    #[arg(long, default_value = "all")]
    pub effects: String,
    /// Feed a mapped `aux_power` channel to the model as a known input.
    #[arg(long)]
    pub known_input: bool,
    /// Hybrids: replay with the measured torque split (engine on/off from the
    /// logged engine speed, battery energy as logged) instead of the
    /// strategy's decisions, leaving the powertrain physics as the gap.
    #[arg(long)]
    pub measured_split: bool,
    /// Model step, s (0.001 ..= 1, as for `emsc run`); by default the
    /// largest of 0.5, 0.2, 0.1, … s that gives the strategy's shortest
    /// timer at least three steps and at which no run's closed loop
    /// oscillates (down to 0.1 s).
    #[arg(long, value_name = "S")]
    pub dt: Option<f64>,
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
    /// Write an HTML report (index.html with SVG plots) into this folder.
    #[arg(long, value_name = "DIR")]
    pub report: Option<PathBuf>,
}

pub fn main(a: GapArgs) -> ExitCode {
    let req = GapRequest {
        vehicle: a.vehicle,
        strategy: a.strategy,
        columns: a.columns,
        base: a.base,
        target: a.target,
        holdout: a.holdout,
        effects: a.effects,
        known_input: a.known_input,
        measured_split: a.measured_split,
        dt: a.dt,
    };
    let report = match emsc::app::gap::diagnose(&req, &mut |w| eprint!("{w}")) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("{e:?}");
            return ExitCode::from(1);
        }
    };
    if let Some(dir) = &a.report {
        if let Err(e) = std::fs::create_dir_all(dir)
            .and_then(|_| std::fs::write(dir.join("index.html"), emsc::gap::html::page(&report)))
        {
            eprintln!("error: cannot write report into `{}`: {e}", dir.display());
            return ExitCode::from(1);
        }
    }
    let out = match a.format {
        Format::Text => report.to_text(),
        Format::Json => report.to_json(),
    };
    let _ = std::io::stdout().write_all(out.as_bytes());
    ExitCode::SUCCESS
}
