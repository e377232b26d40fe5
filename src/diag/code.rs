//! The one table of diagnostic codes: one [`Code`] per kind of finding,
//! with its identifier (`EMS105`), lint name, level and summary. `EMS0xx` are
//! errors (cannot be allowed), `EMS1xx` suspicious (warn), `EMS2xx` style
//! (warn), `EMS3xx` pedantic (off unless `--pedantic`). The long
//! documentation of each code (`emsc explain`) lives with its rule in
//! `lint::rules`.

use serde::{Serialize, Serializer};

#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Level {
    Error,
    Warn,
    Pedantic,
}

/// One row of the code table.
#[derive(Debug)]
pub struct CodeInfo {
    pub code: Code,
    pub name: &'static str,
    pub level: Level,
    pub summary: &'static str,
}

macro_rules! codes {
    ($($variant:ident = $id:literal $name:literal $level:ident $summary:literal;)*) => {
        /// A diagnostic code. Ordered as the table (by number).
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
        pub enum Code {
            $( #[doc = $summary] $variant, )*
        }

        /// Every code, in number order.
        pub static CODES: &[CodeInfo] = &[
            $( CodeInfo { code: Code::$variant, name: $name, level: Level::$level, summary: $summary }, )*
        ];

        impl Code {
            /// The identifier users see and write in `allow`: `EMS105`.
            pub fn id(self) -> &'static str {
                match self {
                    $( Code::$variant => $id, )*
                }
            }
        }
    };
}

codes! {
    SyntaxError = "EMS000" "syntax-error" Error "the file does not follow the grammar";
    UnitMismatch = "EMS001" "unit-mismatch" Error "operands or assignment with different physical dimensions";
    CausalityCycle = "EMS002" "causality-cycle" Error "a same-step dependency loop between signals and machines";
    MultipleWriters = "EMS003" "multiple-writers" Error "two machines assign the same output";
    UnassignedOutput = "EMS004" "unassigned-output" Error "an output some state leaves unassigned and that has no default";
    NonMonotonicAxis = "EMS005" "non-monotonic-axis" Error "a table axis is not strictly increasing";
    TableShapeMismatch = "EMS006" "table-shape-mismatch" Error "table data length differs from the product of the axis lengths";
    AbsentActuator = "EMS007" "absent-actuator" Error "an output drives an actuator the vehicle does not have";
    UnknownName = "EMS008" "unknown-name" Error "a name that is not declared";
    DuplicateDeclaration = "EMS009" "duplicate-declaration" Error "a name declared twice in the same scope";
    TypeMismatch = "EMS010" "type-mismatch" Error "a bool, mode or number where another kind is needed";
    UnknownPlantSignal = "EMS011" "unknown-plant-signal" Error "an input or output that is not a plant signal, or with the wrong dimension";
    MissingCalibration = "EMS012" "missing-calibration" Error "a param or table has no value, neither inline nor in the vehicle calibration";
    InvalidCall = "EMS013" "invalid-call" Error "an unknown function, wrong arguments, or a time that is not constant";
    InvalidAssignment = "EMS014" "invalid-assignment" Error "assignment to something that cannot be assigned there";
    UnknownState = "EMS015" "unknown-state" Error "a transition target or `in(M.S)` names no state";
    InvalidValue = "EMS016" "invalid-value" Error "a non-finite number, an empty range or an out-of-place constant";
    ArchitectureMismatch = "EMS017" "architecture-mismatch" Error "the strategy targets another architecture than the vehicle";
    UnreachableState = "EMS101" "unreachable-state" Warn "a state no path from `initial` reaches";
    GuardNeverTrue = "EMS102" "guard-never-true" Warn "a guard that cannot be true under the declared input ranges";
    ShadowedTransition = "EMS103" "shadowed-transition" Warn "a transition that a higher-priority one always pre-empts";
    OverlappingGuards = "EMS104" "overlapping-guards" Warn "guards that can both be true, with different targets and no `prio` or the same one; a latch's set and reset that can both be true";
    ChatteringRisk = "EMS105" "chattering-risk" Warn "a threshold pair without hysteresis, `held` or `latch`";
    AfterInConjunction = "EMS106" "after-in-conjunction" Warn "`c && after(t)` counts time in state, not time `c` has held";
    TableExtrapolation = "EMS107" "table-extrapolation" Warn "a table argument's range exceeds the axis range";
    TimerBelowStep = "EMS108" "timer-below-step" Warn "a time shorter than the step, or not a whole number of steps";
    DeadEndState = "EMS109" "dead-end-state" Warn "a state with no outgoing transition that is not `final`";
    RestartingSelfLoop = "EMS110" "restarting-self-loop" Warn "a self-transition on a steady condition, restarting the state's timer every step";
    UnusedDeclaration = "EMS201" "unused-declaration" Warn "a declaration that is never read";
    RedundantDefault = "EMS202" "redundant-default" Warn "a default no state ever uses";
    MagicThreshold = "EMS301" "magic-threshold" Pedantic "a literal threshold in a guard";
    FloatEquality = "EMS302" "float-equality" Pedantic "`==` on a continuous quantity";
}

impl Code {
    /// This code's row of the table.
    pub fn info(self) -> &'static CodeInfo {
        // The table lists the variants in declaration order.
        &CODES[self as usize]
    }
    /// The lint name (`chattering-risk`).
    pub fn name(self) -> &'static str {
        self.info().name
    }
    pub fn level(self) -> Level {
        self.info().level
    }
}

/// The row of a code given by identifier (any case) or lint name.
pub fn lookup(code_or_name: &str) -> Option<&'static CodeInfo> {
    let q = code_or_name.trim();
    CODES
        .iter()
        .find(|c| c.code.id().eq_ignore_ascii_case(q) || c.name == q)
}

impl std::fmt::Display for Code {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.id())
    }
}

/// Compare with an identifier as users write it (`d.code == "EMS105"`).
impl PartialEq<&str> for Code {
    fn eq(&self, other: &&str) -> bool {
        self.id() == *other
    }
}

impl Serialize for Code {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.id())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_is_in_declaration_and_number_order() {
        for (i, c) in CODES.iter().enumerate() {
            assert_eq!(c.code as usize, i, "{}", c.code);
            assert_eq!(c.code.info().code, c.code);
        }
        assert!(CODES.windows(2).all(|w| w[0].code.id() < w[1].code.id()));
    }
}
