//! `emsc check FILE… [--vehicle V] | --all [DIR]  [--format text|json] [--deny-warnings]`
//! Exit status: 0 clean (or warnings only), 1 warnings with `--deny-warnings`, 2 errors.

use emsc::app::files;
use emsc::diag::{render_plain, to_json, Severity};
use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Args)]
pub struct CheckArgs {
    /// Strategy files (`.ems`).
    #[arg(required_unless_present = "all", conflicts_with = "all")]
    files: Vec<PathBuf>,
    /// Vehicle file: binds calibration and checks actuators.
    #[arg(long, conflicts_with = "all")]
    vehicle: Option<PathBuf>,
    /// Check the strategy of every vehicle file in DIR against that vehicle
    /// (the pairing each vehicle file's `strategy` names).
    #[arg(long, value_name = "DIR", num_args = 0..=1, default_missing_value = "vehicles")]
    all: Option<PathBuf>,
    /// Output format.
    #[arg(long, value_enum, default_value = "text")]
    format: Format,
    /// Treat warnings as failures (exit 1).
    #[arg(long)]
    deny_warnings: bool,
    /// Also run the pedantic lints (EMS3xx).
    #[arg(long)]
    pedantic: bool,
    /// Step size the strategy will run at (time literals round to whole steps).
    #[arg(long, default_value_t = 0.1)]
    dt: f64,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum Format {
    Text,
    Json,
}

/// The (strategy, vehicle) pairs to check: the files against `--vehicle`,
/// or with `--all DIR` each vehicle file's own strategy against it.
fn pairs(a: &CheckArgs) -> Result<Vec<(PathBuf, Option<emsc::setup::Vehicle>)>, ExitCode> {
    let load = |p: &std::path::Path| {
        files::load(p, &mut |w| eprint!("{w}")).map_err(|e| {
            eprintln!("{e:?}");
            ExitCode::from(2)
        })
    };
    let Some(dir) = &a.all else {
        let veh = a.vehicle.as_deref().map(load).transpose()?;
        return Ok(a.files.iter().map(|f| (f.clone(), veh.clone())).collect());
    };
    let mut vehicles: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| {
            eprintln!("--all {}: {e}", dir.display());
            ExitCode::from(2)
        })?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "ron"))
        .collect();
    vehicles.sort();
    if vehicles.is_empty() {
        eprintln!("--all {}: no vehicle file (*.ron) there", dir.display());
        return Err(ExitCode::from(2));
    }
    vehicles
        .iter()
        .map(|p| {
            let v = load(p)?;
            Ok((v.default_strategy_path(p), Some(v)))
        })
        .collect()
}

pub fn main(a: CheckArgs) -> ExitCode {
    let pairs = match pairs(&a) {
        Ok(p) => p,
        Err(code) => return code,
    };
    let (mut errors, mut warnings) = (0usize, 0usize);
    let mut json = Vec::new();
    let width = if std::io::stderr().is_terminal() { 100 } else { 80 };
    for (path, veh) in &pairs {
        let src = match files::read_source(path) {
            Ok(s) => s,
            Err(e) => {
                eprintln!("{e:?}");
                errors += 1;
                continue;
            }
        };
        let input = emsc::CompileInput::new(&src, veh.as_ref().map(|v| v.context()), a.dt).with_pedantic(a.pedantic);
        let res = emsc::check(&input);
        let vfile = veh.as_ref().map(|v| &v.file);
        for d in &res.diagnostics {
            match d.severity {
                Severity::Error => errors += 1,
                Severity::Warning => warnings += 1,
            }
            match a.format {
                Format::Text => eprint!("{}", render_plain(d, &src, vfile, width)),
                Format::Json => json.push(to_json(d, &src, vfile, d.code.name())),
            }
        }
    }
    match a.format {
        Format::Json => {
            let doc = serde_json::json!({ "errors": errors, "warnings": warnings, "findings": json });
            println!("{}", serde_json::to_string_pretty(&doc).unwrap_or_default());
        }
        Format::Text => {
            let against = if a.all.is_some() {
                " (each against its vehicle)"
            } else if a.vehicle.is_some() {
                " (against the vehicle given)"
            } else {
                ""
            };
            let n = pairs.len();
            let what = if n == 1 { "strategy" } else { "strategies" };
            if errors + warnings > 0 {
                eprintln!("{n} {what}{against}: {errors} error(s), {warnings} warning(s)");
            } else {
                eprintln!("{n} {what} clean{against}");
            }
        }
    }
    if errors > 0 {
        ExitCode::from(2)
    } else if warnings > 0 && a.deny_warnings {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    }
}
