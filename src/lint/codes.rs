//! The documentation of each diagnostic code (`emsc explain`), kept with
//! its rule in [`super::rules`]; the code table itself is `diag::code`.

pub use crate::diag::code::{lookup, Code, CodeInfo, Level, CODES};

/// The documentation of a code: what it does, why it is bad, an example and
/// what to write instead.
pub fn doc(code: Code) -> &'static str {
    use super::rules::*;
    match code {
        Code::SyntaxError => syntax_error::DOC,
        Code::UnitMismatch => unit_mismatch::DOC,
        Code::CausalityCycle => causality_cycle::DOC,
        Code::MultipleWriters => multiple_writers::DOC,
        Code::UnassignedOutput => unassigned_output::DOC,
        Code::NonMonotonicAxis => non_monotonic_axis::DOC,
        Code::TableShapeMismatch => table_shape_mismatch::DOC,
        Code::AbsentActuator => absent_actuator::DOC,
        Code::UnknownName => unknown_name::DOC,
        Code::DuplicateDeclaration => duplicate_declaration::DOC,
        Code::TypeMismatch => type_mismatch::DOC,
        Code::UnknownPlantSignal => unknown_plant_signal::DOC,
        Code::MissingCalibration => missing_calibration::DOC,
        Code::InvalidCall => invalid_call::DOC,
        Code::InvalidAssignment => invalid_assignment::DOC,
        Code::UnknownState => unknown_state::DOC,
        Code::InvalidValue => invalid_value::DOC,
        Code::ArchitectureMismatch => architecture_mismatch::DOC,
        Code::UnreachableState => unreachable_state::DOC,
        Code::GuardNeverTrue => guard_never_true::DOC,
        Code::ShadowedTransition => shadowed_transition::DOC,
        Code::OverlappingGuards => overlapping_guards::DOC,
        Code::ChatteringRisk => chattering_risk::DOC,
        Code::AfterInConjunction => after_in_conjunction::DOC,
        Code::TableExtrapolation => table_extrapolation::DOC,
        Code::TimerBelowStep => timer_below_step::DOC,
        Code::DeadEndState => dead_end_state::DOC,
        Code::RestartingSelfLoop => restarting_self_loop::DOC,
        Code::UnusedDeclaration => unused_declaration::DOC,
        Code::RedundantDefault => redundant_default::DOC,
        Code::MagicThreshold => magic_threshold::DOC,
        Code::FloatEquality => float_equality::DOC,
    }
}
