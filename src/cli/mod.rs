pub mod build;
pub mod check;
pub mod explain;
pub mod files;
pub mod gap;
pub mod identify;
pub mod run;
pub mod strategy;
pub mod sweep;
pub mod vehicle;

/// `--dt` within the range the model is tested over (the same for every command).
pub fn check_step(dt: f64) -> miette::Result<()> {
    let r = emsc::sim::STEP_RANGE_S;
    if dt.is_finite() && r.contains(&dt) {
        Ok(())
    } else {
        Err(miette::miette!(
            help = format!("use a step between {} s and {} s", r.start(), r.end()),
            "--dt {dt} s is out of range"
        ))
    }
}
