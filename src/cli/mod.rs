pub mod build;
pub mod check;
pub mod explain;
pub mod gap;
pub mod identify;
pub mod run;
pub mod sweep;
pub mod vehicle;
