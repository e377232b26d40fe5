//! `emsc run VEHICLE --cycle C`: one simulation, a summary on stdout, the
//! trace as CSV on request.

use emsc::app::run::RunRequest;
use emsc::hcu::Controller;
use emsc::sim::trace::{CsvRows, Trace};
use emsc::sim::{RoadLoadSet, SimOptions, Simulation};
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    Text,
    Json,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum RoadLoadArg {
    Nedc,
    Wltp,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Procedure {
    /// One run of the cycle.
    Single,
    /// WLTP for off-vehicle-charging hybrids: charge-depleting cycles until
    /// the break-off, then the charge-sustaining test, utility-factor weighting.
    WltpOvc,
}

#[derive(clap::Args, Debug)]
pub struct RunArgs {
    /// Vehicle file (`vehicles/*.ron`).
    pub vehicle: PathBuf,
    /// Drive cycle: a bundled name (nedc, wltc3b, ...) or a CSV file.
    #[arg(long)]
    pub cycle: String,
    /// Strategy (`.ems`) instead of the vehicle's default.
    #[arg(long)]
    pub strategy: Option<PathBuf>,
    /// Initial displayed SOC, %.
    #[arg(long, value_name = "PCT")]
    pub soc0: Option<f64>,
    /// Time step, s (0.001 ..= 1, as for `emsc gap`).
    #[arg(long, default_value_t = 0.1, value_name = "S")]
    pub dt: f64,
    /// Road-load set (and test mass); by default NEDC for the NEDC, WLTP otherwise.
    #[arg(long, value_enum)]
    pub road_load: Option<RoadLoadArg>,
    /// Write the per-step trace as CSV (streamed to the file as the run goes).
    #[arg(long, value_name = "FILE")]
    pub trace: Option<PathBuf>,
    /// With --trace: write every N-th step only (from the first).
    #[arg(long, value_name = "N", default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..=1_000_000))]
    pub trace_every: u64,
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
    /// Test procedure.
    #[arg(long, value_enum, default_value_t = Procedure::Single)]
    pub procedure: Procedure,
    /// WLTP OVC: at most this many charge-depleting cycles, confirmation cycle included (2..=50).
    #[arg(long, default_value_t = 12, value_parser = clap::value_parser!(u16).range(2..=50))]
    pub max_cycles: u16,
    /// Write an HTML page with the run's plots (speed, SOC, torque split,
    /// modes, cumulative fuel and battery energy) and its summary.
    #[arg(long, value_name = "FILE.html")]
    pub report: Option<std::path::PathBuf>,
    /// Also correct the charge-sustaining CO2 to a zero battery balance by
    /// the regulations' series method: the same cycle from the start SOC
    /// and ±1, ±2 points, CO2 regressed on the battery energy per km
    /// (docs/wltp.md, "Battery balance").
    #[arg(long)]
    pub cs_correction: bool,
    /// Report an energy audit that does not close (residual over 0.5 %) as a
    /// warning instead of failing the run.
    #[arg(long)]
    pub allow_audit_residual: bool,
}

fn report(e: impl Into<miette::Report>) -> ExitCode {
    eprintln!("{:?}", e.into());
    ExitCode::from(1)
}

pub fn main(a: RunArgs) -> ExitCode {
    let name = a.vehicle.display().to_string();
    let req = RunRequest {
        vehicle: a.vehicle.clone(),
        cycle: a.cycle.clone(),
        strategy: a.strategy.clone(),
        soc0_pct: a.soc0,
        dt: a.dt,
        road_load: a.road_load.map(|r| match r {
            RoadLoadArg::Nedc => RoadLoadSet::Nedc,
            RoadLoadArg::Wltp => RoadLoadSet::Wltp,
        }),
    };
    let prepared = match emsc::app::run::prepare(&req, &mut |w| eprint!("{w}")) {
        Ok(p) => p,
        Err(e) => return report(e),
    };
    // The run walks the cycle's grid: no stored resampling, so its memory
    // does not grow with the number of steps.
    let grid = match prepared.grid() {
        Ok(g) => g,
        Err(e) => return report(e),
    };
    let (setup, cycle, road_load) = (&prepared.setup, &prepared.cycle, prepared.road_load);
    let spec = &setup.vehicle.spec;
    let plant = &setup.plant;
    let mut vm = setup.controller();
    let ctrl: &mut dyn Controller = &mut vm;
    if a.cs_correction {
        if let Err(e) = emsc::app::run::cs_correction_applicable(plant) {
            return report(e);
        }
    }
    if a.procedure == Procedure::WltpOvc {
        return wltp_ovc(&a, &name, spec, plant, cycle, ctrl);
    }
    // The trace is streamed to its file; only the HTML page keeps one in
    // memory (it plots it).
    ctrl.reset();
    let mut sim = Simulation::on_grid(
        plant,
        grid.clone(),
        &SimOptions {
            record_trace: false,
            ..Default::default()
        },
    );
    let kept = a.report.as_ref().map(|_| Trace::new(grid.n, plant.trace_columns()));
    let csv = match &a.trace {
        Some(path) => {
            let every = usize::try_from(a.trace_every).unwrap_or(usize::MAX);
            match open_trace(path, &trace_metadata(&a, setup, &grid, road_load), plant, every) {
                Ok(w) => Some(w),
                Err(e) => return report(miette::miette!("cannot write trace `{}`: {e}", path.display())),
            }
        }
        None => None,
    };
    let mut sinks = (csv, kept);
    sim.run_into(ctrl, &mut sinks);
    let (csv, kept) = sinks;
    if let (Some(path), Some(rows)) = (&a.trace, csv) {
        if let Err(e) = rows.finish() {
            return report(miette::miette!("cannot write trace `{}`: {e}", path.display()));
        }
    }
    let r = sim.finish();
    let checks = r.summary.checks();
    let correction = if a.cs_correction {
        match emsc::app::run::cs_correction(&prepared, ctrl) {
            Ok(c) => Some(c),
            Err(e) => return report(e),
        }
    } else {
        None
    };
    let out = match a.format {
        Format::Text => r.summary.to_text() + &correction.as_ref().map(|c| c.to_text()).unwrap_or_default(),
        Format::Json => match emsc::app::run::summary_json(&r, correction.as_ref()) {
            Ok(v) => serde_json::to_string_pretty(&v).unwrap_or_default() + "\n",
            Err(e) => return report(e),
        },
    };
    let _ = std::io::stdout().write_all(out.as_bytes());
    if let Some(path) = &a.trace {
        eprintln!("trace written to {}", path.display());
    }
    if let Some(path) = &a.report {
        match std::fs::write(
            path,
            emsc::run_report::page(&r.summary, kept.as_ref().unwrap_or(&r.trace)),
        ) {
            Ok(()) => eprintln!("report written to {}", path.display()),
            Err(e) => return report(miette::miette!("cannot write report `{}`: {e}", path.display())),
        }
    }
    for f in &checks.findings {
        eprintln!("warning: {f}");
    }
    // A run whose figures are not numbers, or whose energy balance does not
    // close, has no result to give: its exit status says so.
    if !checks.non_finite.is_empty() || (!checks.audit_closes && !a.allow_audit_residual) {
        eprintln!(
            "error: the run's figures cannot be trusted (see the warnings above){}",
            if checks.audit_closes {
                ""
            } else {
                "; --allow-audit-residual reports them anyway"
            }
        );
        return ExitCode::from(1);
    }
    ExitCode::SUCCESS
}

/// `--procedure wltp-ovc`: the CD and CS tests, the report on stdout, the page with `--report`.
fn wltp_ovc(
    a: &RunArgs,
    name: &str,
    spec: &emsc::vehicle::VehicleSpec,
    plant: &emsc::sim::Plant,
    cycle: &emsc::cycle::Cycle,
    ctrl: &mut dyn Controller,
) -> ExitCode {
    if a.trace.is_some() {
        return report(miette::miette!(
            help = "`--report FILE.html` plots both tests of the procedure; for a CSV trace run a cycle alone (`--procedure single --soc0 …`)",
            "--trace is written for a single run only, not for --procedure wltp-ovc"
        ));
    }
    if spec.battery.is_none() || spec.engine.is_none() {
        return report(miette::miette!(
            help = "the OVC procedure needs an engine and a traction battery",
            "vehicle `{name}` is not a plug-in hybrid"
        ));
    }
    // The CD test starts from a full battery unless --soc0 says otherwise.
    let plant = if a.soc0.is_none() {
        plant.clone().with_initial_soc(1.0)
    } else {
        plant.clone()
    };
    let run = match emsc::sim::wltp::ovc_procedure_traced(&plant, cycle, ctrl, a.dt, None, usize::from(a.max_cycles)) {
        Ok(r) => r,
        Err(e) => return report(e),
    };
    if let Some(path) = &a.report {
        match std::fs::write(path, emsc::run_report::ovc_page(&run)) {
            Ok(()) => eprintln!("report written to {}", path.display()),
            Err(e) => return report(miette::miette!("cannot write report `{}`: {e}", path.display())),
        }
    }
    let mut rep = run.report;
    if a.cs_correction {
        let corrected = cycle.resample(a.dt).map_err(miette::Report::from).and_then(|c| {
            rep.correct_cs(&plant, &c, ctrl)
                .map_err(emsc::app::run::cs_correction_error)
        });
        if let Err(e) = corrected {
            return report(e);
        }
    }
    let out = match a.format {
        Format::Text => rep.to_text(),
        Format::Json => serde_json::to_string_pretty(&rep).unwrap_or_default() + "\n",
    };
    let _ = std::io::stdout().write_all(out.as_bytes());
    ExitCode::SUCCESS
}

/// The trace file, its metadata and header written: rows are added as the run produces them.
fn open_trace(
    path: &std::path::Path,
    meta: &str,
    plant: &emsc::sim::Plant,
    every: usize,
) -> std::io::Result<CsvRows<std::io::BufWriter<std::fs::File>>> {
    let mut w = std::io::BufWriter::new(std::fs::File::create(path)?);
    w.write_all(meta.as_bytes())?;
    CsvRows::new(w, plant.trace_columns(), every)
}

/// The trace's first lines (`# key: value`, before the CSV header): what
/// produced it, so a trace file read months later says how to reproduce it.
fn trace_metadata(
    a: &RunArgs,
    setup: &emsc::setup::Setup,
    grid: &emsc::cycle::Grid<'_>,
    road_load: RoadLoadSet,
) -> String {
    let p = &setup.plant;
    let soc0 = match &p.battery {
        Some(b) => format!(
            "{:.2} % (displayed; true {:.2} %)",
            100.0 * b.displayed_soc(p.soc0),
            100.0 * p.soc0
        ),
        None => "n/a (no traction battery)".into(),
    };
    format!(
        "# emsc {} trace\n# vehicle: {} ({})\n# strategy: {} (FNV-1a 64 of its text: {:016x})\n# cycle: {} ({} steps)\n# dt_s: {}\n# soc0: {soc0}\n# road_load: {}\n",
        env!("CARGO_PKG_VERSION"),
        a.vehicle.display(),
        setup.vehicle.spec.name,
        setup.strategy.name,
        emsc::app::files::Fnv1a::of(setup.strategy.text.as_bytes()),
        grid.name(),
        grid.n,
        grid.dt_s,
        match road_load {
            RoadLoadSet::Nedc => "NEDC",
            RoadLoadSet::Wltp => "WLTP",
        },
    )
}
