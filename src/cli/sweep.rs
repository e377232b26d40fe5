//! `emsc sweep SPEC.ron --out DIR`: the cases of a sweep in parallel, one
//! row each to `DIR/cases.jsonl` (in case order, as they finish in batches,
//! so an interrupted sweep resumes after its last complete row) and, at the
//! end, `DIR/cases.csv`; `--shard K/N` runs every N-th case from the K-th;
//! `emsc sweep merge --out DIR SHARD_DIR…` joins shards into exactly what
//! the unsharded sweep writes.

use emsc::sweep::shard_cases;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Args, Debug)]
#[command(args_conflicts_with_subcommands = true)]
pub struct SweepArgs {
    #[command(subcommand)]
    pub command: Option<SweepCommand>,
    /// The sweep spec (RON; docs/sweep.md).
    pub spec: Option<PathBuf>,
    /// Folder for the results (`cases.jsonl`, `cases.csv`, `sweep.json`).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Threads (default: every core).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u16).range(1..=1024))]
    pub jobs: Option<u16>,
    /// Run shard K of N (1-based): every N-th case from the K-th.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
}

#[derive(clap::Subcommand, Debug)]
pub enum SweepCommand {
    /// Join the outputs of all shards of one sweep into one folder.
    Merge {
        /// Folder for the merged results.
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
        /// The shards' folders (every shard of the sweep, any order).
        #[arg(required = true)]
        shards: Vec<PathBuf>,
    },
}

fn fail(e: impl std::fmt::Display) -> ExitCode {
    eprintln!("error: {e}");
    ExitCode::from(1)
}

pub fn main(a: SweepArgs) -> ExitCode {
    if let Some(SweepCommand::Merge { out, shards }) = &a.command {
        return match emsc::app::sweep::merge(out, shards) {
            Ok(n) => {
                eprintln!("{n} cases merged into {}", out.display());
                ExitCode::SUCCESS
            }
            Err(e) => fail(e),
        };
    }
    let (Some(spec_path), Some(out)) = (&a.spec, &a.out) else {
        return fail("give the sweep spec and --out DIR (or `emsc sweep merge --out DIR SHARD_DIR…`)");
    };
    let (k, n) = match a.shard.as_deref().map(emsc::app::sweep::parse_shard).transpose() {
        Ok(s) => s.unwrap_or((1, 1)),
        Err(e) => return fail(e),
    };
    let warn = &mut |w: &str| eprint!("{w}");
    let opened = match emsc::app::sweep::open(spec_path, warn) {
        Ok(o) => o,
        Err(e) => return fail(e),
    };
    let plan = &opened.plan;
    for note in &plan.notes {
        eprintln!("note: {note}");
    }
    let cases: Vec<usize> = shard_cases(plan.n_cases(), k, n).collect();
    match emsc::app::sweep::run_cases(&opened, &cases, out, (k, n), a.jobs, true, warn) {
        Ok(failed) => {
            eprintln!(
                "{} cases ({} failed) written to {}",
                cases.len(),
                failed,
                out.join("cases.csv").display()
            );
            ExitCode::SUCCESS
        }
        Err(e) => fail(e),
    }
}
