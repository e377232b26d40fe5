//! Vehicle description: the `.ron` file schema ([`spec`]), loading with
//! spanned diagnostics ([`load`]), physical validation ([`validate`]), the
//! calibration section the strategy binds ([`calibration`]) and the generators
//! of plausible maps from rated figures ([`generate`], written into a file's
//! marked blocks by [`maps`]).

pub mod actuators;

pub mod generate;
pub mod load;
pub mod maps;
pub mod plausible;
pub mod ron_paths;
pub mod spec;
pub mod topology;
pub mod validate;

pub use load::{parse, LoadError};
pub use spec::VehicleSpec;
