//! A vehicle and its strategy, set up through `crate::setup`, with the
//! strategy's diagnostics rendered against both files.

use super::files::read_source;
use super::Warn;
use crate::diag::render_plain;
use crate::setup::{Setup, SetupError, SetupOptions, Vehicle};
use std::path::Path;

/// Set up `vehicle` (read from `vehicle_path`) with its default strategy
/// (its `strategy` field, relative to the vehicle file) or
/// `strategy_override`. Warnings go to `warn`; errors come back rendered,
/// all of them.
pub fn setup(
    vehicle: Vehicle,
    vehicle_path: &Path,
    strategy_override: Option<&Path>,
    opts: &SetupOptions,
    warn: Warn,
) -> miette::Result<Setup> {
    let default_path = vehicle.default_strategy_path(vehicle_path);
    let src = read_source(strategy_override.unwrap_or(&default_path))?;
    // Kept for rendering the diagnostics: `load` takes the vehicle.
    let vfile = vehicle.file.clone();
    match crate::setup::load(vehicle, src.clone(), opts) {
        Ok(s) => {
            for w in s.warnings() {
                warn(&render_plain(w, &s.strategy, Some(&s.vehicle.file), 80));
            }
            Ok(s)
        }
        Err(SetupError::Strategy {
            strategy,
            vehicle,
            diagnostics,
        }) => {
            let text: String = diagnostics
                .iter()
                .map(|d| render_plain(d, &src, Some(&vfile), 80))
                .collect();
            Err(miette::miette!(
                "strategy {strategy} does not compile for {vehicle}:\n{text}"
            ))
        }
        Err(e) => Err(miette::Report::new(e)),
    }
}

/// [`setup`] at the step `dt` when given (checked against the model's
/// range); else at the step that suits the strategy: the largest of
/// 0.5, 0.2, 0.1, … s that gives its shortest timer at least three steps
/// (`crate::compile::suited_step`), said through `warn` as a note.
pub fn setup_at_suited_step(
    vehicle_path: &Path,
    strategy_override: Option<&Path>,
    dt: Option<f64>,
    warn: Warn,
) -> miette::Result<Setup> {
    let vehicle = super::files::load(vehicle_path, warn)?;
    let dt = match dt {
        Some(dt) => {
            super::check_step(dt)?;
            dt
        }
        None => {
            // A quiet first compile at the coarsest step, only to read the timers.
            let path = strategy_override
                .map(Path::to_path_buf)
                .unwrap_or_else(|| vehicle.default_strategy_path(vehicle_path));
            let src = read_source(&path)?;
            let probe = crate::setup::load(
                vehicle.clone(),
                src,
                &SetupOptions {
                    dt_s: 0.5,
                    ..Default::default()
                },
            );
            match probe {
                Ok(s) => {
                    let (dt, shortest) = crate::compile::suited_step(&s.compiled.program, 0.5);
                    if let Some(t) = shortest {
                        warn(&format!(
                            "note: --dt not given: {dt} s, so that the strategy's shortest timer ({t} s) spans at least {} steps\n",
                            crate::compile::STEPS_PER_TIMER
                        ));
                    }
                    dt
                }
                // The real compile below reports the errors.
                Err(_) => 0.5,
            }
        }
    };
    setup(
        vehicle,
        vehicle_path,
        strategy_override,
        &SetupOptions {
            dt_s: dt,
            ..Default::default()
        },
        warn,
    )
}
