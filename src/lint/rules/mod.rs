//! One rule a file. Lint rules (`EMS1xx`–`EMS3xx`) have a `DOC` and a
//! `check`; error codes (`EMS0xx`, reported by the parser and sema) have
//! only a `DOC`, so that `emsc explain` covers every code.

// Errors (docs only).
pub mod absent_actuator;
pub mod architecture_mismatch;
pub mod causality_cycle;
pub mod duplicate_declaration;
pub mod invalid_assignment;
pub mod invalid_call;
pub mod invalid_value;
pub mod missing_calibration;
pub mod multiple_writers;
pub mod non_monotonic_axis;
pub mod syntax_error;
pub mod table_shape_mismatch;
pub mod type_mismatch;
pub mod unassigned_output;
pub mod unit_mismatch;
pub mod unknown_name;
pub mod unknown_plant_signal;
pub mod unknown_state;

// Lints.
pub mod after_in_conjunction;
pub mod chattering_risk;
pub mod dead_end_state;
pub mod float_equality;
pub mod guard_never_true;
pub mod magic_threshold;
pub mod overlapping_guards;
pub mod redundant_default;
pub mod restarting_self_loop;
pub mod shadowed_transition;
pub mod table_extrapolation;
pub mod timer_below_step;
pub mod unreachable_state;
pub mod unused_declaration;
