//! `emsc check FILE… [--vehicle V] [--format text|json] [--deny-warnings]`
//! Exit status: 0 clean (or warnings only), 1 warnings with `--deny-warnings`, 2 errors.

use super::files;
use emsc::diag::{render_plain, to_json, Severity};
use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Args)]
pub struct CheckArgs {
    /// Strategy files (`.ems`).
    #[arg(required = true)]
    files: Vec<PathBuf>,
    /// Vehicle file: binds calibration and checks actuators.
    #[arg(long)]
    vehicle: Option<PathBuf>,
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

pub fn main(a: CheckArgs) -> ExitCode {
    let veh = match &a.vehicle {
        Some(p) => match files::load(p) {
            Ok(v) => Some(v),
            Err(e) => {
                eprintln!("{e:?}");
                return ExitCode::from(2);
            }
        },
        None => None,
    };
    let (mut errors, mut warnings) = (0usize, 0usize);
    let mut json = Vec::new();
    let width = if std::io::stderr().is_terminal() { 100 } else { 80 };
    for path in &a.files {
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
            if errors + warnings > 0 {
                eprintln!("{} error(s), {} warning(s)", errors, warnings);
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
