//! The commands as library calls: the files a command names are read here,
//! the results come back as values (nothing printed). The `emsc` binary and
//! the Python package (`python/`) both go through this layer, so a figure
//! from Python is the CLI's figure to the bit.
//!
//! Warnings are handed to a callback ([`Warn`]) as they arise: the CLI
//! prints them on stderr in the order it always has, the Python package
//! turns them into Python warnings.

pub mod files;
pub mod gap;
pub mod identify;
pub mod logs;
pub mod run;
pub mod strategy;
pub mod sweep;

/// Where a call's warnings go: each is a complete text (ending in a newline).
pub type Warn<'a> = &'a mut dyn FnMut(&str);

/// `--dt` within the range the model is tested over (the same for every command).
pub fn check_step(dt: f64) -> miette::Result<()> {
    let r = crate::sim::STEP_RANGE_S;
    if dt.is_finite() && r.contains(&dt) {
        Ok(())
    } else {
        Err(miette::miette!(
            help = format!("use a step between {} s and {} s", r.start(), r.end()),
            "--dt {dt} s is out of range"
        ))
    }
}
