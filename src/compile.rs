//! The language pipeline as one call: parse → resolve/bind → units/types →
//! causality order → lints → flat IR → bytecode → verify (see
//! `docs/compiler.md`). The top of the language layers: it knows the vehicle
//! only through [`VehicleContext`] (calibration, actuators, architecture).

mod tunable;

use crate::diag::Code;
use crate::diag::{self, Diagnostic, Severity, SourceFile};
use crate::hcu::{Actuator, Architecture, Calibration};
use crate::{bytecode, lint, lower, sema, syntax, vm};

/// What the compiler needs to know about the vehicle a strategy runs on.
#[derive(Clone, Copy, Debug)]
pub struct VehicleContext<'a> {
    /// The vehicle file (for spans in calibration errors).
    pub file: &'a SourceFile,
    pub calibration: &'a Calibration,
    /// Actuators the vehicle has (EMS007 for writes to others).
    pub actuators: &'a [Actuator],
    pub architecture: Architecture,
}

/// One compile unit: a strategy, optionally its vehicle, and the step.
#[derive(Clone, Copy, Debug)]
pub struct CompileInput<'a> {
    pub strategy: &'a SourceFile,
    pub vehicle: Option<VehicleContext<'a>>,
    pub dt_s: f64,
    /// Also run the pedantic lints (`EMS3xx`, `emsc check --pedantic`).
    pub pedantic: bool,
    /// Params kept as slots whose value is set before a run
    /// ([`Compiled::param_slot`], `Vm::set_param`) instead of folded in.
    pub tunable: &'a [String],
}

impl<'a> CompileInput<'a> {
    /// A compile unit without pedantic lints.
    pub fn new(strategy: &'a SourceFile, vehicle: Option<VehicleContext<'a>>, dt_s: f64) -> Self {
        CompileInput {
            strategy,
            vehicle,
            dt_s,
            pedantic: false,
            tunable: &[],
        }
    }

    /// The same unit with `tunable` params kept as slots.
    pub fn with_tunable(self, tunable: &'a [String]) -> Self {
        CompileInput { tunable, ..self }
    }

    /// The same unit with the pedantic lints switched on or off.
    pub fn with_pedantic(self, pedantic: bool) -> Self {
        CompileInput { pedantic, ..self }
    }
}

/// Result of checking: every diagnostic (errors and lints) in a stable order.
#[derive(Clone, Debug)]
pub struct CheckResult {
    pub diagnostics: Vec<Diagnostic>,
}

impl CheckResult {
    pub fn has_errors(&self) -> bool {
        self.diagnostics.iter().any(|d| d.severity == Severity::Error)
    }
}

/// A strategy compiled to verified bytecode, with every stage kept.
#[derive(Clone, Debug)]
pub struct Compiled {
    pub ast: syntax::ast::File,
    pub program: sema::hir::Program,
    pub ir: lower::ir::Ir,
    pub chunk: bytecode::Chunk,
    /// Warnings (lints) found while compiling.
    pub warnings: Vec<Diagnostic>,
}

impl Compiled {
    pub fn vm(&self) -> vm::Vm {
        // emit output always verifies; a failure here is a compiler bug caught in `compile`.
        vm::Vm::new(self.chunk.clone()).unwrap_or_else(|e| unreachable!("verified chunk failed to verify: {e}"))
    }

    /// The slot of a tunable param (compiled with it in `CompileInput::tunable`).
    pub fn param_slot(&self, name: &str) -> Option<usize> {
        (0..self.chunk.n_slots())
            .find(|&i| self.chunk.slot_kinds[i] == lower::ir::SlotKind::Param && self.chunk.slot_names[i] == name)
    }

    /// The VM running the strategy as native code (feature `jit`).
    #[cfg(feature = "jit")]
    pub fn native_vm(&self) -> Result<vm::Vm, vm::NativeError> {
        self.vm().with_native()
    }
}

fn sema_opts<'a>(input: &CompileInput<'a>) -> sema::Options<'a> {
    sema::Options {
        dt_s: input.dt_s,
        calibration: input.vehicle.map(|v| v.calibration),
        vehicle_name: input.vehicle.map(|v| v.file.name.as_str()),
        vehicle_text: input.vehicle.map(|v| v.file.text.as_str()),
        strategy_name: &input.strategy.name,
    }
}

/// Parse, analyse and lint; collect every finding. Never panics.
pub fn check(input: &CompileInput<'_>) -> CheckResult {
    check_keep(input).0
}

/// [`check`], also returning the syntax tree and the analysis (whose program
/// is complete when there is no error), so that [`compile`] does not redo them.
fn check_keep(input: &CompileInput<'_>) -> (CheckResult, Option<(syntax::ast::File, sema::Analysis)>) {
    let (file, mut diags) = syntax::parse(&input.strategy.text);
    let parse_failed = !diags.is_empty();
    let mut kept = None;
    if let Some(file) = &file {
        let analysis = sema::analyze_partial(file, sema_opts(input));
        let sema_errors = analysis.diags.iter().any(|d| d.severity == Severity::Error);
        let mut found = analysis.diags.clone();
        found.extend(vehicle_checks(
            &analysis.program,
            file.target.as_ref().map(|t| t.span),
            input,
        ));
        if !sema_errors && !parse_failed {
            found.extend(lint::run(
                file,
                &analysis,
                lint::Options {
                    name: &input.strategy.name,
                    text: &input.strategy.text,
                    dt_s: input.dt_s,
                    pedantic: input.pedantic,
                },
            ));
        }
        if parse_failed {
            // Names declared in the unparsable parts are unknown: drop the
            // follow-on "not declared" errors, keep the independent ones.
            found.retain(|d| {
                !matches!(
                    d.code,
                    Code::UnknownName | Code::UnusedDeclaration | Code::UnassignedOutput | Code::UnknownState
                )
            });
        }
        diags.extend(found);
        kept = Some(analysis);
    }
    let mut sink = diag::Sink { diags };
    lint::apply_allows(&mut sink, file.as_ref());
    let result = CheckResult {
        diagnostics: sink.sorted(),
    };
    (result, file.zip(kept))
}

/// Checks that need the vehicle: actuators and architecture.
fn vehicle_checks(
    p: &sema::hir::Program,
    target_span: Option<diag::Span>,
    input: &CompileInput<'_>,
) -> Vec<Diagnostic> {
    let mut out = Vec::new();
    let Some(v) = input.vehicle else { return out };
    for o in &p.outputs {
        if o.actuator != Actuator::Mode && !v.actuators.contains(&o.actuator) {
            out.push(
                Diagnostic::error(
                    Code::AbsentActuator,
                    format!(
                        "`{}` drives {:?}, which vehicle {} does not have",
                        o.name, o.actuator, v.file.name
                    ),
                )
                .label(o.span, "no such actuator on this vehicle")
                .help(format!(
                    "remove the output, or run the strategy on a vehicle with it (architecture `{}`)",
                    v.architecture
                )),
            );
        }
    }
    if let Some(t) = &p.target {
        if *t != v.architecture {
            out.push(
                Diagnostic::error(
                    Code::ArchitectureMismatch,
                    format!(
                        "strategy targets `{t}`, vehicle {} is `{}`",
                        v.file.name, v.architecture
                    ),
                )
                .label(
                    target_span.unwrap_or_else(|| input_header_span(input.strategy)),
                    format!("written for `{t}`"),
                )
                .help("use the strategy written for this architecture, or change the `for` clause"),
            );
        }
    }
    out
}

fn input_header_span(src: &SourceFile) -> diag::Span {
    let end = src.text.find(';').map(|i| i + 1).unwrap_or(0);
    diag::Span::new(0, end)
}

/// Steps a strategy's shortest timer should span at least.
pub const STEPS_PER_TIMER: f64 = 3.0;

/// The largest step of 0.5, 0.2, 0.1, 0.05, … s that gives the program's
/// shortest timer at least [`STEPS_PER_TIMER`] steps (`default` without
/// timers, never below 1 ms), and that timer.
pub fn suited_step(program: &sema::hir::Program, default: f64) -> (f64, Option<f64>) {
    let shortest = program.timers_s.iter().copied().fold(f64::INFINITY, f64::min);
    if !shortest.is_finite() {
        return (default, None);
    }
    let steps = [0.5, 0.2, 0.1, 0.05, 0.02, 0.01, 0.005, 0.002, 0.001];
    let dt = steps
        .into_iter()
        .find(|&d| d <= default + 1e-12 && shortest >= STEPS_PER_TIMER * d - 1e-12)
        .unwrap_or(0.001);
    (dt, Some(shortest))
}

/// Compile to verified bytecode. Errors (and warnings) come back as diagnostics.
pub fn compile(input: &CompileInput<'_>) -> Result<Compiled, Vec<Diagnostic>> {
    let (checked, kept) = check_keep(input);
    if checked.has_errors() {
        return Err(checked.diagnostics);
    }
    // No error: the file parsed and its analysis is the complete program.
    let Some((file, analysis)) = kept else {
        return Err(vec![Diagnostic::error(
            Code::SyntaxError,
            "syntax error: the file could not be parsed",
        )]);
    };
    let program = analysis.program;
    if let Some(n) = input
        .tunable
        .iter()
        .find(|n| !program.params.iter().any(|p| &p.name == *n))
    {
        return Err(vec![Diagnostic::error(
            Code::UnknownName,
            format!("`{n}` is not a param of {}", input.strategy.name),
        )]);
    }
    let tunable: Vec<bool> = program.params.iter().map(|p| input.tunable.contains(&p.name)).collect();
    let ir = lower::lower::lower_tunable(&program, &tunable);
    let chunk = match bytecode::emit::emit(&ir) {
        Ok(c) => c,
        Err(e) => {
            return Err(vec![Diagnostic::error(
                Code::InvalidValue,
                format!("cannot compile: {e}"),
            )])
        }
    };
    if let Err(e) = bytecode::verify::verify(&chunk) {
        return Err(vec![Diagnostic::error(
            Code::InvalidValue,
            format!("internal compiler error: bytecode does not verify: {e}"),
        )
        .help("please report this with the strategy file")]);
    }
    let warnings = checked.diagnostics;
    Ok(Compiled {
        ast: file,
        program,
        ir,
        chunk,
        warnings,
    })
}
