//! `emsc` command-line interface. All file and terminal I/O lives here and in `cli/`.

mod cli;

use clap::{CommandFactory, FromArgMatches, Subcommand};
use std::process::ExitCode;

#[derive(clap::Parser)]
#[command(
    name = "emsc",
    version,
    about = "Virtual test rig for hybrid-vehicle energy management"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Check `.ems` strategies: errors and lints.
    Check(cli::check::CheckArgs),
    /// Compile a strategy and print a stage (ast, ir, bc).
    Build(cli::build::BuildArgs),
    /// Print the documentation of a lint or error code (e.g. EMS105).
    Explain(cli::explain::ExplainArgs),
    /// Simulate a vehicle over a drive cycle.
    Run(cli::run::RunArgs),
    /// Diagnose the sim-to-real gap on measured runs.
    Gap(cli::gap::GapArgs),
    /// Identify a strategy's free calibration (`fit`) from measured runs.
    Identify(cli::identify::IdentifyArgs),
    /// Write a vehicle file's generated maps, or check a vehicle file.
    Vehicle(cli::vehicle::VehicleArgs),
}

/// Every option value may be a negative number (`--dt -0.1` reaches the
/// range check and its message, instead of being read as a flag).
fn negative_numbers_as_values(cmd: clap::Command) -> clap::Command {
    cmd.mut_args(|a| {
        if a.get_action().takes_values() {
            a.allow_negative_numbers(true)
        } else {
            a
        }
    })
    .mut_subcommands(negative_numbers_as_values)
}

fn main() -> ExitCode {
    let matches = negative_numbers_as_values(Cli::command()).get_matches();
    let cli = Cli::from_arg_matches(&matches).unwrap_or_else(|e| e.exit());
    match cli.command {
        Command::Check(a) => cli::check::main(a),
        Command::Build(a) => cli::build::main(a),
        Command::Explain(a) => cli::explain::main(a),
        Command::Run(a) => cli::run::main(a),
        Command::Gap(a) => cli::gap::main(a),
        Command::Identify(a) => cli::identify::main(a),
        Command::Vehicle(a) => cli::vehicle::main(a),
    }
}
