//! `emsc gap`: diagnose the sim-to-real gap on measured runs (docs/gap.md).

use emsc::gap::{columns, import, Config, Input};
use emsc::hcu::Controller;
use std::io::Write;
use std::path::{Path, PathBuf};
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
    /// timer at least three steps.
    #[arg(long, value_name = "S")]
    pub dt: Option<f64>,
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
    /// Write an HTML report (index.html with SVG plots) into this folder.
    #[arg(long, value_name = "DIR")]
    pub report: Option<PathBuf>,
}

fn fail(msg: impl std::fmt::Display) -> ExitCode {
    eprintln!("error: {msg}");
    ExitCode::from(1)
}

/// Files named directly, and the `.csv` / `.csv.gz` files of named folders (sorted).
fn expand(paths: &[PathBuf]) -> miette::Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    for p in paths {
        if p.is_dir() {
            let mut v: Vec<PathBuf> = std::fs::read_dir(p)
                .map_err(|e| miette::miette!("{}: {e}", p.display()))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|f| {
                    let n = f.to_string_lossy();
                    n.ends_with(".csv") || n.ends_with(".csv.gz") || emsc::measured::mdf4::is_mdf4(f)
                })
                .collect();
            if v.is_empty() {
                return Err(miette::miette!(
                    help = "a run folder holds the logs as *.csv, *.csv.gz or *.mf4",
                    "{}: the folder holds no run",
                    p.display()
                ));
            }
            v.sort();
            out.extend(v);
        } else {
            out.push(p.clone());
        }
    }
    Ok(out)
}

/// A run argument `FILE@FROM:TO` (s; `TO` empty = to the end): the part of
/// the run in that time window, e.g. the warm phases of a cold test as base.
fn split_window(p: &Path) -> miette::Result<(PathBuf, Option<(f64, f64)>)> {
    let s = p.to_string_lossy();
    let Some((file, w)) = s.rsplit_once('@') else {
        return Ok((p.to_path_buf(), None));
    };
    if Path::new(&*s).exists() {
        return Ok((p.to_path_buf(), None));
    }
    let bad = || miette::miette!("{s}: expected FILE@FROM:TO with times in s (TO may be empty: to the end)");
    let (a, b) = w.split_once(':').ok_or_else(bad)?;
    let from: f64 = a.trim().parse().map_err(|_| bad())?;
    let to: f64 = if b.trim().is_empty() {
        f64::INFINITY
    } else {
        b.trim().parse().map_err(|_| bad())?
    };
    Ok((PathBuf::from(file), Some((from, to))))
}

pub fn load_runs(paths: &[PathBuf], map: &columns::ColumnMap, dt: f64) -> miette::Result<Vec<import::Run>> {
    use rayon::prelude::*;
    let mut plain = Vec::new();
    let mut windows = Vec::new();
    for p in paths {
        match split_window(p)? {
            (f, Some(w)) => windows.push((f, w)),
            (f, None) => plain.push(f),
        }
    }
    let files = expand(&plain)?;
    let mut runs: Vec<import::Run> = files
        .par_iter()
        .map(|f| import::import(f, map, dt))
        .collect::<Result<_, _>>()?;
    for (f, (a, b)) in windows {
        runs.push(import::import(&f, map, dt)?.window(a, b)?);
    }
    Ok(runs)
}

/// The import warnings of every run, each once (the windows of one file
/// share its warnings), on stderr.
pub fn print_warnings<'a>(runs: impl Iterator<Item = &'a import::Run>) {
    let mut seen = std::collections::BTreeSet::new();
    for w in runs.flat_map(|r| &r.warnings) {
        if seen.insert(w.as_str()) {
            eprintln!("warning: {w}");
        }
    }
}

/// Read and parse a column map.
pub fn load_map(path: &Path) -> miette::Result<columns::ColumnMap> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| miette::miette!("cannot read column map `{}`: {e}", path.display()))?;
    Ok(columns::parse(&path.display().to_string(), &text)?)
}

pub fn main(a: GapArgs) -> ExitCode {
    let map = match load_map(&a.columns) {
        Ok(m) => m,
        Err(e) => {
            eprintln!("{e:?}");
            return ExitCode::from(1);
        }
    };
    // The strategy, compiled once; each replay gets its own VM (and plant).
    let setup = match super::strategy::setup_at_suited_step(&a.vehicle, a.strategy.as_deref(), a.dt) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("{e:?}");
            return ExitCode::from(1);
        }
    };
    let dt = setup.compiled.chunk.dt_s;
    let (spec, compiled) = (&setup.vehicle.spec, &setup.compiled);
    let chunk = compiled.chunk.clone();
    let make = move || -> Box<dyn Controller> {
        Box::new(emsc::vm::Vm::new(chunk.clone()).unwrap_or_else(|e| unreachable!("verified chunk: {e}")))
    };
    let strategy_effect = a.effects == "all" || a.effects.split(',').any(|n| n.trim() == "strategy");
    let effects: Vec<emsc::gap::EffectId> = if a.effects == "all" {
        emsc::gap::effects::selectable()
    } else {
        let mut ids = Vec::new();
        for n in a
            .effects
            .split(',')
            .map(str::trim)
            .filter(|s| !s.is_empty() && *s != "strategy")
        {
            match emsc::gap::EffectId::from_name(n) {
                Some(id) => ids.push(id),
                None => {
                    return fail(format!(
                        "--effects: unknown effect `{n}`; the catalogue has: {}, strategy",
                        emsc::gap::effects::names().join(", ")
                    ))
                }
            }
        }
        ids
    };
    let runs = (|| -> miette::Result<_> {
        Ok((
            load_runs(&a.base, &map, dt)?,
            load_runs(&a.target, &map, dt)?,
            load_runs(&a.holdout, &map, dt)?,
        ))
    })();
    let (base, target, holdout) = match runs {
        Ok(r) => r,
        Err(e) => {
            eprintln!("{e:?}");
            return ExitCode::from(1);
        }
    };
    print_warnings(base.iter().chain(&target).chain(&holdout));
    let cfg = Config {
        effects,
        known_aux: a.known_input,
        measured_split: a.measured_split,
        strategy_effect,
        ..Config::default()
    };
    let input = Input {
        spec,
        make: &make,
        base,
        target,
        holdout,
    };
    let report = match emsc::gap::diagnose_with(&input, &cfg, Some(&setup)) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("{:?}", miette::Report::new(e));
            return ExitCode::from(1);
        }
    };
    if let Some(dir) = &a.report {
        if let Err(e) = std::fs::create_dir_all(dir)
            .and_then(|_| std::fs::write(dir.join("index.html"), emsc::gap::html::page(&report)))
        {
            return fail(format!("cannot write report into `{}`: {e}", dir.display()));
        }
    }
    let out = match a.format {
        Format::Text => report.to_text(),
        Format::Json => report.to_json(),
    };
    let _ = std::io::stdout().write_all(out.as_bytes());
    ExitCode::SUCCESS
}
