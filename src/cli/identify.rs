//! `emsc identify`: fit a strategy's free calibration (`fit`) to measured
//! runs by open-loop replay, write the identified strategy (docs/identify.md).

use super::gap::Format;
use emsc::app::identify::IdentifyRequest;
use emsc::identify::{self, Agreement, Report};
use std::fmt::Write as _;
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Args, Debug)]
pub struct IdentifyArgs {
    /// Strategy (`.ems`) whose values marked `fit` are identified.
    #[arg(long)]
    pub strategy: PathBuf,
    /// Vehicle file (`vehicles/*.ron`).
    #[arg(long)]
    pub vehicle: PathBuf,
    /// Column map (`measured/<dataset>.ron`).
    #[arg(long)]
    pub columns: PathBuf,
    /// Runs to fit on: CSV files or folders of them; `FILE@FROM:TO` takes
    /// the part between FROM and TO s.
    #[arg(long, num_args = 1.., required = true)]
    pub runs: Vec<PathBuf>,
    /// Runs only judged, never fitted on.
    #[arg(long, num_args = 1..)]
    pub holdout: Vec<PathBuf>,
    /// Time windows `FROM:TO` (s) of the fitting runs held out: replayed
    /// through (the strategy's state carries over) but never fitted on;
    /// judged like held-out runs (e.g. two WLTC phases of a one-test log).
    #[arg(long, num_args = 1.., value_name = "FROM:TO")]
    pub held_out_windows: Vec<String>,
    /// Write the identified strategy here.
    #[arg(long, value_name = "OUT.ems")]
    pub emit: Option<PathBuf>,
    /// Write an HTML report (index.html with SVG plots) into this folder.
    #[arg(long, value_name = "DIR")]
    pub report: Option<PathBuf>,
    /// Only replay the strategy as it is and report the agreement.
    #[arg(long)]
    pub replay_only: bool,
    /// Start the search from the strategy's own values alone. By default it
    /// first takes values read off the runs (the speeds at the car's engine
    /// starts and stops, the SOC it holds, …) where they fit better than the
    /// strategy's own (docs/identify.md, "First guesses").
    #[arg(long)]
    pub from_prior: bool,
    /// Step of the replay, s (the logs are resampled to it); by default the
    /// largest of 0.5, 0.2, 0.1, … s that gives the strategy's shortest
    /// timer at least three steps.
    #[arg(long, value_name = "S")]
    pub dt: Option<f64>,
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
}

fn pct(x: f64) -> String {
    format!("{:5.1} %", 100.0 * x)
}

fn secs(x: Option<f64>) -> String {
    x.map(|s| format!("{s:.1} s")).unwrap_or_else(|| "n/a".into())
}

fn signed_secs(x: Option<f64>) -> String {
    x.map(|s| format!("{s:+.1} s")).unwrap_or_else(|| "n/a".into())
}

fn line(out: &mut String, label: &str, a: &Agreement) {
    let _ = writeln!(
        out,
        "  {label:<22} on-agreement {}  F1 {:.3}  on-share log {} / replica {}  starts matched {}/{} (median {}, p90 {}, bias {})  stops {}/{} (median {}, bias {})",
        pct(a.engine_on_agreement),
        a.engine_on_f1,
        pct(a.logged_on_share),
        pct(a.replica_on_share),
        a.starts.matched,
        a.starts.logged,
        secs(a.starts.median_abs_s),
        secs(a.starts.p90_abs_s),
        signed_secs(a.starts.mean_s),
        a.stops.matched,
        a.stops.logged,
        secs(a.stops.median_abs_s),
        signed_secs(a.stops.mean_s),
    );
}

fn text(r: &Report) -> String {
    let mut o = String::new();
    let _ = writeln!(o, "identify {} on {}", r.strategy, r.vehicle);
    let _ = writeln!(o, "fitted on: {}", r.fit_runs.join(", "));
    if !r.holdout_runs.is_empty() {
        let _ = writeln!(o, "held out:  {}", r.holdout_runs.join(", "));
    }
    let _ = writeln!(o, "\nvalues ({} strategy compiles + replays):", r.evaluations);
    for entry in identify::listing::listing(&r.values) {
        let v = match entry {
            identify::listing::Listed::One(v) => v,
            identify::listing::Listed::Kept { table, cells } => {
                let _ = writeln!(
                    o,
                    "  {table}: {} cells not identifiable from these runs, prior kept ({}):",
                    cells.len(),
                    cells[0].unit
                );
                for line in identify::listing::cell_labels(&cells).chunks(6) {
                    let _ = writeln!(o, "      {}", line.join("; "));
                }
                continue;
            }
        };
        let range = match (v.lo, v.hi) {
            (Some(a), Some(b)) => format!("[{a}, {b}]"),
            _ => "unbounded".into(),
        };
        let note = match (v.role, v.at_bound) {
            (identify::search::Role::Unidentified, _) => "  not identifiable from these runs: prior kept",
            (_, true) => "  AT A BOUND of its range",
            _ => "",
        };
        let plausible = match (v.std_error(), v.plausible) {
            (Some(se), _) => format!("  ± {} (one standard error)", identify::emit::short(se)),
            (None, Some((a, b))) => format!(
                "  fits as well: {}..{}{}",
                identify::emit::short(a),
                identify::emit::short(b),
                identify::trading(&v.trades_with)
            ),
            (None, None) => String::new(),
        };
        let spread = v
            .run_spread
            .map(|d| format!("  cross-fit spread ±{}", identify::emit::short(d)))
            .unwrap_or_default();
        let _ = writeln!(
            o,
            "  {:<28} {:>10} -> {:>10} {:<5} {:<18} {:?}{note}{plausible}{spread}",
            v.name,
            identify::emit::short(v.prior),
            identify::emit::short(v.fitted),
            v.unit,
            range,
            v.role
        );
    }
    let _ = writeln!(
        o,
        "\nagreement (engine on, outside ±1 s of the log's starts and stops):"
    );
    line(&mut o, "fit runs, prior", &r.fit_prior);
    line(&mut o, "fit runs, identified", &r.fit_identified);
    if let (Some(p), Some(i)) = (&r.held_windows_prior, &r.held_windows_identified) {
        line(&mut o, "held-out windows, prior", p);
        line(&mut o, "held-out windows, ident.", i);
    }
    if let (Some(p), Some(i)) = (&r.holdout_prior, &r.holdout_identified) {
        line(&mut o, "held out, prior", p);
        line(&mut o, "held out, identified", i);
    }
    let b = &r.baseline;
    let _ = write!(
        o,
        "  baseline (depth-4 tree on speed, wheel power, SOC): fit {}",
        pct(b.fit)
    );
    if let Some(x) = b.held_windows {
        let _ = write!(o, ", held-out windows {}", pct(x));
    }
    if let Some(x) = b.holdout {
        let _ = write!(o, ", held out {}", pct(x));
    }
    o.push('\n');
    for (label, prior, a) in [
        ("fit runs", Some(&r.fit_prior), Some(&r.fit_identified)),
        ("held out", r.holdout_prior.as_ref(), r.holdout_identified.as_ref()),
    ] {
        let Some(a) = a else { continue };
        if let (Some(e), Some(s)) = (a.machine_power_rmse_w, a.machine_power_rms_w) {
            let _ = writeln!(
                o,
                "  machine power error ({label}): RMSE {:.2} kW of RMS {:.2} kW",
                e / 1e3,
                s / 1e3
            );
        }
        if let (Some(e), Some(s)) = (a.engine_torque_rmse_nm, a.engine_torque_rms_nm) {
            let before = prior
                .and_then(|p| p.engine_torque_rmse_nm)
                .map(|x| format!("{x:.1} → "))
                .unwrap_or_default();
            let _ = writeln!(
                o,
                "  engine torque error from the logged fuel ({label}): RMSE {before}{e:.1} N·m of RMS {s:.1} N·m"
            );
        }
    }
    if !r.first_guesses.is_empty() {
        let _ = writeln!(o, "\nsearch started from first guesses read off the fitting runs:");
        for g in &r.first_guesses {
            let _ = writeln!(
                o,
                "  {} = {}  ({})",
                g.name,
                identify::listing::guess_values(g),
                g.source
            );
        }
    }
    if !r.assumptions.is_empty() {
        let _ = writeln!(o, "\nassumed (not in the logs):");
        for a in &r.assumptions {
            let _ = writeln!(o, "  {a}");
        }
    }
    o
}

pub fn main(a: IdentifyArgs) -> ExitCode {
    match run(a) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("{e:?}");
            ExitCode::from(1)
        }
    }
}

fn run(a: IdentifyArgs) -> miette::Result<()> {
    let req = IdentifyRequest {
        strategy: a.strategy,
        vehicle: a.vehicle,
        columns: a.columns,
        runs: a.runs,
        holdout: a.holdout,
        held_out_windows: a.held_out_windows,
        dt: a.dt,
        first_guesses: !a.from_prior,
    };
    let warn = &mut |w: &str| eprint!("{w}");
    if a.replay_only {
        let emsc::app::identify::Replay {
            runs: each,
            pooled,
            strategy,
            vehicle,
        } = emsc::app::identify::replay(&req, warn)?;
        let out = match a.format {
            Format::Json => serde_json::to_string_pretty(&serde_json::json!({ "runs": each.iter().map(|(n, g)| serde_json::json!({"name": n, "agreement": g})).collect::<Vec<_>>(), "pooled": pooled }))
                .map_err(|e| miette::miette!("{e}"))?,
            Format::Text => {
                let mut o = format!("replay of {strategy} on {vehicle} (open loop)\n");
                for (n, g) in &each {
                    line(&mut o, n, g);
                }
                line(&mut o, "pooled", &pooled);
                o
            }
        };
        let _ = std::io::stdout().write_all(out.as_bytes());
        return Ok(());
    }
    let found = emsc::app::identify::identify(&req, warn)?;
    if let Some(dir) = &a.report {
        std::fs::create_dir_all(dir)
            .and_then(|_| {
                std::fs::write(
                    dir.join("index.html"),
                    identify::html::page(&found.report, &found.pictures),
                )
            })
            .map_err(|e| miette::miette!("cannot write the report into `{}`: {e}", dir.display()))?;
    }
    if let Some(p) = &a.emit {
        std::fs::write(p, &found.text).map_err(|e| miette::miette!("cannot write `{}`: {e}", p.display()))?;
    }
    let out = match a.format {
        Format::Text => text(&found.report),
        Format::Json => serde_json::to_string_pretty(&found.report).map_err(|e| miette::miette!("{e}"))? + "\n",
    };
    let _ = std::io::stdout().write_all(out.as_bytes());
    Ok(())
}
