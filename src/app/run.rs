//! `emsc run` as a call: a vehicle, its strategy and a cycle read and set
//! up at the step, the cycle's grid checked against the gearbox; the run's
//! summary in the CLI's JSON form.

use super::Warn;
use crate::cycle::{Cycle, Grid};
use crate::hcu::Controller;
use crate::setup::{Setup, SetupOptions};
use crate::sim::cs_correction::CsCorrection;
use crate::sim::{PlantOptions, RoadLoadSet, SimResult};
use std::path::PathBuf;

/// What `emsc run` is asked (a single run; docs/outputs.md).
#[derive(Clone, Debug)]
pub struct RunRequest {
    pub vehicle: PathBuf,
    /// A bundled cycle name or a CSV / MDF4 file.
    pub cycle: String,
    /// Instead of the vehicle's default strategy.
    pub strategy: Option<PathBuf>,
    /// Initial displayed SOC, %; `None`: the vehicle's.
    pub soc0_pct: Option<f64>,
    pub dt: f64,
    /// `None`: NEDC's for the NEDC, WLTP's otherwise.
    pub road_load: Option<RoadLoadSet>,
}

/// A run ready to go: its setup and its cycle (whose grid at the step
/// [`Prepared::grid`] gives).
pub struct Prepared {
    pub setup: Setup,
    pub cycle: Cycle,
    pub road_load: RoadLoadSet,
}

impl Prepared {
    /// The cycle's grid at the run's step (checked when prepared).
    pub fn grid(&self) -> miette::Result<Grid<'_>> {
        Ok(Grid::new(&self.cycle, self.setup.compiled.chunk.dt_s)?)
    }
}

/// Reads and checks everything a run needs, in the CLI's order (so the
/// first error is the CLI's): the step, the vehicle, the cycle and its
/// grid, the SOC, the strategy, the cycle's gears against the gearbox.
pub fn prepare(r: &RunRequest, warn: Warn) -> miette::Result<Prepared> {
    super::check_step(r.dt)?;
    let vehicle = super::files::load(&r.vehicle, warn)?;
    let cycle = crate::cycle::load(&r.cycle)?;
    let grid = Grid::new(&cycle, r.dt)?;
    let road_load = match r.road_load {
        Some(x) => x,
        None if grid.name().eq_ignore_ascii_case("nedc") => RoadLoadSet::Nedc,
        None => RoadLoadSet::Wltp,
    };
    if let Some(s) = r.soc0_pct {
        if !(s.is_finite() && (0.0..=100.0).contains(&s)) {
            return Err(miette::miette!("--soc0 {s} % is outside 0..100"));
        }
    }
    let opts = SetupOptions {
        dt_s: r.dt,
        plant: PlantOptions {
            road_load,
            soc0: r.soc0_pct.map(|p| p / 100.0),
            ambient_c: None,
        },
        overrides: Default::default(),
    };
    let setup = super::strategy::setup(vehicle, &r.vehicle, r.strategy.as_deref(), &opts, warn)?;
    grid.check_gears(setup.vehicle.spec.transmission.gear_ratios.len())?;
    Ok(Prepared {
        setup,
        cycle,
        road_load,
    })
}

/// `--cs-correction`: the run's charge-sustaining CO2 corrected to zero
/// battery balance by the series method, from the plant's own start SOC
/// (so the series' middle run is the run itself; docs/wltp.md).
pub fn cs_correction(p: &Prepared, ctrl: &mut dyn Controller) -> miette::Result<CsCorrection> {
    let plant = &p.setup.plant;
    cs_correction_applicable(plant)?;
    let soc0_pct = plant
        .battery
        .as_ref()
        .map_or(0.0, |b| 100.0 * b.displayed_soc(plant.soc0));
    let sampled = p.cycle.resample(p.setup.compiled.chunk.dt_s)?;
    crate::sim::cs_correction::cs_correction(plant, &sampled, ctrl, soc0_pct).map_err(cs_correction_error)
}

/// Refuses `--cs-correction` for a vehicle without a traction battery or
/// an engine, before anything runs.
pub fn cs_correction_applicable(plant: &crate::sim::Plant) -> miette::Result<()> {
    crate::sim::cs_correction::applicable(plant).map_err(cs_correction_error)
}

/// A correction that cannot be made, as the CLI and the package report it.
pub fn cs_correction_error(e: crate::sim::cs_correction::CsCorrectionError) -> miette::Report {
    miette::miette!(
        help =
            "--cs-correction needs a vehicle with an engine and a traction battery whose balance the start SOC moves",
        "--cs-correction: {e}"
    )
}

/// The run's summary with its checks, as `emsc run --format json` prints it.
/// With `correction`, its `cs_correction` object too.
pub fn summary_json(r: &SimResult, correction: Option<&CsCorrection>) -> miette::Result<serde_json::Value> {
    let mut v = serde_json::to_value(&r.summary).map_err(|e| miette::miette!("{e}"))?;
    let c = serde_json::to_value(r.summary.checks()).map_err(|e| miette::miette!("{e}"))?;
    if let Some(m) = v.as_object_mut() {
        m.insert("checks".into(), c);
        if let Some(k) = correction {
            let k = serde_json::to_value(k).map_err(|e| miette::miette!("{e}"))?;
            m.insert("cs_correction".into(), k);
        }
    }
    Ok(v)
}
