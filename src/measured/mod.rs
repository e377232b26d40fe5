//! Measured runs: the column map of a data set (`columns`) and the import
//! of its CSV or MDF4 (`mdf4`) files onto the model's time grid in SI units
//! (`import`). Used
//! by `emsc gap` and `emsc identify`; reads the files the CLI names (the
//! library's one file access).

pub mod columns;
pub mod import;
pub mod mdf4;
