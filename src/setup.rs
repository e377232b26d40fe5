//! One entry point from file text to a runnable setup: the vehicle parsed
//! once, its plant built, its strategy compiled against its calibration
//! (with any overrides) at the run's step. The CLI, the tests, the benches
//! and any binding use this; the library reads no file (the caller hands
//! in the texts, named for the diagnostics).

use crate::compile::{compile, CompileInput, Compiled, VehicleContext};
use crate::diag::{Diagnostic, SourceFile};
use crate::hcu::{Actuator, Calibration};
use crate::sim::{Plant, PlantError, PlantOptions};
use crate::vehicle::{LoadError, VehicleSpec};
use crate::vm::Vm;
use std::path::{Path, PathBuf};

/// A vehicle file, parsed and validated once.
#[derive(Clone, Debug)]
pub struct Vehicle {
    /// The file (name and text, for the spans of calibration errors).
    pub file: SourceFile,
    pub spec: VehicleSpec,
    /// The actuators its components bring (for EMS007 and the VM binding).
    pub actuators: Vec<Actuator>,
}

impl Vehicle {
    /// Parse and validate a vehicle file.
    // A `LoadError` carries the file's text for its report; it is made once per file.
    #[allow(clippy::result_large_err)]
    pub fn parse(file: SourceFile) -> Result<Vehicle, LoadError> {
        let spec = crate::vehicle::parse(&file.name, &file.text)?;
        Ok(Vehicle {
            actuators: spec.actuators(),
            spec,
            file,
        })
    }

    /// What the compiler needs to know of this vehicle, with `calibration`
    /// in place of the file's own (e.g. with overrides).
    pub fn context_with<'a>(&'a self, calibration: &'a Calibration) -> VehicleContext<'a> {
        VehicleContext {
            file: &self.file,
            calibration,
            actuators: &self.actuators,
            architecture: self.spec.architecture(),
        }
    }

    /// [`Vehicle::context_with`] the file's own calibration.
    pub fn context(&self) -> VehicleContext<'_> {
        self.context_with(&self.spec.calibration)
    }

    /// Where its default strategy is: the file's `strategy` field, relative
    /// to the folder of the vehicle file at `vehicle_path`.
    pub fn default_strategy_path(&self, vehicle_path: &Path) -> PathBuf {
        vehicle_path
            .parent()
            .unwrap_or(Path::new("."))
            .join(&self.spec.strategy)
    }
}

/// How to set a run up.
#[derive(Clone, Debug, Default)]
pub struct SetupOptions {
    /// The fixed step the strategy is compiled for, s.
    pub dt_s: f64,
    pub plant: PlantOptions,
    /// Calibration values that replace (or add to) the vehicle file's.
    pub overrides: Calibration,
}

/// A vehicle ready to run: its plant and its compiled strategy.
#[derive(Debug)]
pub struct Setup {
    pub vehicle: Vehicle,
    pub strategy: SourceFile,
    pub plant: Plant,
    pub compiled: Compiled,
}

impl Setup {
    /// A fresh controller: the compiled strategy's VM at step 0.
    pub fn controller(&self) -> Vm {
        self.compiled.vm()
    }

    /// The lints the strategy raised (it compiled, so no error).
    pub fn warnings(&self) -> &[Diagnostic] {
        &self.compiled.warnings
    }
}

/// Why a setup could not be made.
#[derive(Debug, thiserror::Error, miette::Diagnostic)]
pub enum SetupError {
    #[error(transparent)]
    #[diagnostic(transparent)]
    Plant(#[from] PlantError),
    /// The strategy does not compile for this vehicle; `diagnostics` say why
    /// (render them with `diag::render_plain` against the two files).
    #[error("strategy {strategy} does not compile for {vehicle}")]
    #[diagnostic(code(emsc::setup::strategy))]
    Strategy {
        strategy: String,
        vehicle: String,
        diagnostics: Vec<Diagnostic>,
    },
}

/// The calibration of `base` with `overrides` put over it.
pub fn merged(base: &Calibration, overrides: &Calibration) -> Calibration {
    let mut c = base.clone();
    c.params.extend(overrides.params.iter().map(|(k, v)| (k.clone(), *v)));
    c.tables
        .extend(overrides.tables.iter().map(|(k, v)| (k.clone(), v.clone())));
    c
}

/// Build the plant of `vehicle` and compile `strategy` for it.
pub fn load(vehicle: Vehicle, strategy: SourceFile, opts: &SetupOptions) -> Result<Setup, SetupError> {
    let plant = Plant::from_spec(&vehicle.spec, &opts.plant)?;
    let calibration = merged(&vehicle.spec.calibration, &opts.overrides);
    let input = CompileInput::new(&strategy, Some(vehicle.context_with(&calibration)), opts.dt_s);
    let compiled = compile(&input).map_err(|diagnostics| SetupError::Strategy {
        strategy: strategy.name.clone(),
        vehicle: vehicle.file.name.clone(),
        diagnostics,
    })?;
    Ok(Setup {
        vehicle,
        strategy,
        plant,
        compiled,
    })
}
