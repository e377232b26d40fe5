//! The integration tests, in one binary (one link of the library instead of
//! one per file). Each module is one former test file; `common` and
//! `gap_support` are their shared helpers.

mod common;
mod gap_support;

mod alloc;
mod behaviour_bev_awd;
mod behaviour_p0p3;
mod behaviour_p2p4;
mod behaviour_power_split;
mod behaviour_series;
mod behaviour_v1;
mod behaviour_v2;
mod behaviour_v3;
mod check;
mod cycles;
mod disasm;
mod docs;
mod explain_examples;
mod gap_cold_start;
mod gap_import;
mod gap_jlu;
mod gap_prius_derate;
mod gap_step;
mod gap_strategy_pair;
mod gap_synthetic;
mod gap_tum;
mod gap_user_log;
mod identify_cli;
mod identify_real;
mod identify_roundtrip;
mod identify_truth;
mod lang_smoke;
mod layers;
mod lint_soundness;
mod mdf4;
mod mutation;
mod python_package;
mod robustness;
pub mod schema;
mod sim_battery;
mod sim_compositions;
mod sim_cycles;
mod sim_determinism;
mod sim_dt;
mod sim_nan;
mod strategies_clean;
mod strategy_is_data;
mod sweep;
mod trace_snapshots;
mod vehicles;
mod vm_vs_ir;
mod wltp_ovc;
