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
    #[command(
        after_help = "Exit status: 0 clean, or warnings only; 1 warnings with --deny-warnings; 2 errors (or a file or vehicle that cannot be read; 2 also for a rejected command line)."
    )]
    Check(cli::check::CheckArgs),
    /// Compile a strategy and print a stage (ast, ir, bc).
    #[command(
        after_help = "Exit status: 0 printed; 2 the strategy does not compile, a file cannot be read, or the command line was rejected."
    )]
    Build(cli::build::BuildArgs),
    /// Print the documentation of a lint or error code (e.g. EMS105).
    #[command(after_help = "Exit status: 0 printed; 2 unknown code or rejected command line.")]
    Explain(cli::explain::ExplainArgs),
    /// Simulate a vehicle over a drive cycle.
    #[command(
        after_help = "Exit status: 0 the run's figures are finite and its energy audit closes; 1 an error stopped the run, or its checks failed (a non-finite figure, or an audit residual over 0.5 % without --allow-audit-residual; the summary is still printed); 2 the command line was rejected. docs/outputs.md lists every output."
    )]
    Run(cli::run::RunArgs),
    /// Diagnose the sim-to-real gap on measured runs.
    #[command(
        after_help = "Exit status: 0 diagnosed (the verdict may be \"within noise\"); 1 an error (a file, column map, run or vehicle that cannot be used); 2 the command line was rejected."
    )]
    Gap(cli::gap::GapArgs),
    /// Identify a strategy's free calibration (`fit`) from measured runs.
    #[command(
        after_help = "Exit status: 0 identified (or replayed); 1 an error (nothing marked `fit`, a missing channel, a file that cannot be used); 2 the command line was rejected."
    )]
    Identify(cli::identify::IdentifyArgs),
    /// Run many cases (vehicles × cycles × modes × SOC × params) in parallel.
    #[command(
        after_help = "Exit status: 0 every case ran (a failed case is recorded in its row, not an error); 1 an error stopped the sweep before or while it ran (a spec, vehicle, strategy or cycle that cannot be used, an output folder of another sweep, shards that do not add up); 2 the command line was rejected. docs/sweep.md describes the spec and the outputs."
    )]
    Sweep(cli::sweep::SweepArgs),
    /// Write a vehicle file's generated maps, or check a vehicle file.
    #[command(
        after_help = "Exit status: 0 done or clean; 1 `maps --check` found generated blocks out of date; 2 an error (the file does not parse or validate, or the command line was rejected)."
    )]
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
        Command::Sweep(a) => cli::sweep::main(a),
    }
}
