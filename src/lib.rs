//! emsc: a virtual test rig for hybrid-vehicle energy management.
//!
//! The library is pure: no filesystem access, no printing. The `emsc` binary
//! (`src/main.rs`) does the I/O. Pipeline (see `docs/compiler.md`):
//! parse → resolve/bind → units/types → causality order → lints → flat IR →
//! bytecode → verify → VM; the VM drives the physics loop in `sim`.

pub mod app;
pub mod bytecode;
pub mod compile;
pub mod cycle;
pub mod diag;
pub mod gap;
pub mod hcu;
pub mod identify;
pub mod lint;
pub mod lower;
pub mod mdf4;
pub mod measured;
pub mod physics;
pub mod plot;
pub mod run_report;
pub mod schema;
pub mod sema;
pub mod setup;
pub mod sim;
pub mod sweep;
pub mod syntax;
pub mod units;
pub mod vehicle;
pub mod vm;

pub use compile::{check, compile, CheckResult, CompileInput, Compiled, VehicleContext};
