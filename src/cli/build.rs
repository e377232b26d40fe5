//! `emsc build FILE [--vehicle V] [--emit ast|ir|bc] [--dt S]`: print a compiler stage.

use emsc::app::files;
use emsc::diag::render_plain;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Args)]
pub struct BuildArgs {
    /// Strategy file (`.ems`).
    file: PathBuf,
    /// Vehicle file supplying the calibration.
    #[arg(long)]
    vehicle: Option<PathBuf>,
    /// Which stage to print.
    #[arg(long, value_enum, default_value = "bc")]
    emit: Emit,
    /// Step size (time literals become whole steps).
    #[arg(long, default_value_t = 0.1)]
    dt: f64,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum Emit {
    Ast,
    Ir,
    Bc,
}

pub fn main(a: BuildArgs) -> ExitCode {
    let src = match files::read_source(&a.file) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("{e:?}");
            return ExitCode::from(2);
        }
    };
    let veh = match &a.vehicle {
        Some(p) => match files::load(p, &mut |w| eprint!("{w}")) {
            Ok(v) => Some(v),
            Err(e) => {
                eprintln!("{e:?}");
                return ExitCode::from(2);
            }
        },
        None => None,
    };
    let input = emsc::CompileInput::new(&src, veh.as_ref().map(|v| v.context()), a.dt);
    match emsc::compile(&input) {
        Ok(c) => {
            for w in &c.warnings {
                eprint!("{}", render_plain(w, &src, veh.as_ref().map(|v| &v.file), 80));
            }
            match a.emit {
                Emit::Ast => print!("{}", emsc::syntax::print::dump(&c.ast)),
                Emit::Ir => print!("{}", emsc::lower::print::print(&c.ir, Some(&src))),
                Emit::Bc => print!("{}", emsc::bytecode::disasm::disassemble(&c.chunk, Some(&src))),
            }
            ExitCode::SUCCESS
        }
        Err(diags) => {
            for d in &diags {
                eprint!("{}", render_plain(d, &src, veh.as_ref().map(|v| &v.file), 80));
            }
            ExitCode::from(2)
        }
    }
}
