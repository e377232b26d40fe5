//! Semantic analysis: resolve names, bind calibration, check units and
//! types, order the step (causality). Produces a [`hir::Program`].

pub mod bind;
pub mod causality;
pub mod hir;
pub mod machines;
pub mod ops;
pub mod resolve;
pub mod types;

use crate::diag::Code;
use crate::diag::{Diagnostic, Sink};
use crate::hcu::calibration::Calibration;
use crate::hcu::Architecture;
use crate::syntax::ast;
use hir::*;
use std::collections::HashMap;

/// What the compile unit knows besides the strategy text.
#[derive(Clone, Copy, Debug)]
pub struct Options<'a> {
    /// Fixed step of the run (S1); time literals become whole steps.
    pub dt_s: f64,
    /// The vehicle's calibration section, if a vehicle is given.
    pub calibration: Option<&'a Calibration>,
    /// The vehicle file name and text, to point at calibration entries.
    pub vehicle_name: Option<&'a str>,
    pub vehicle_text: Option<&'a str>,
    /// Name of the strategy file (for messages that name both files).
    pub strategy_name: &'a str,
}

impl Default for Options<'_> {
    fn default() -> Self {
        Options {
            dt_s: 0.1,
            calibration: None,
            vehicle_name: None,
            vehicle_text: None,
            strategy_name: "strategy",
        }
    }
}

/// A global name and what it refers to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sym {
    Input(InputId),
    Output(OutputId),
    Param(ParamId),
    Table(TableId),
    Signal(SignalId),
    Machine(MachineId),
}

/// Where an expression is checked: decides which names are visible.
#[derive(Clone, Copy, Debug, Default)]
pub struct Ctx {
    pub machine: Option<MachineId>,
    pub state: Option<StateId>,
    /// In a transition guard (reading the machine's own outputs is a cycle).
    pub guard: bool,
    /// Only constants and params (param values, ranges, timer lengths).
    pub constant: bool,
}

pub(crate) struct Checker<'a> {
    pub opts: Options<'a>,
    pub ast: &'a ast::File,
    pub sink: Sink,
    pub globals: HashMap<String, Sym>,
    pub prog: Program,
    /// AST of each signal, machine, for lazy typing.
    pub signal_ast: Vec<&'a ast::SignalDecl>,
    pub machine_ast: Vec<&'a ast::MachineDecl>,
    pub param_ast: Vec<&'a ast::ParamDecl>,
    pub output_ast: Vec<&'a ast::OutputDecl>,
    /// Signal typing state: None = not started, Some(false) = in progress.
    pub signal_done: Vec<Option<bool>>,
    /// Spans of reads, per schedule node, for causality messages.
    pub reads: HashMap<Node, Vec<(Node, crate::diag::Span)>>,
    /// Which global declarations are read somewhere (for EMS201).
    pub used: std::collections::HashSet<String>,
    /// The schedule node whose expression is being checked (outside machines).
    pub current_node: Option<Node>,
    /// Timer literals that are below the step or not whole steps: (span, t, steps).
    pub timer_notes: Vec<(crate::diag::Span, f64, u32)>,
    /// The machine that writes each output.
    pub writer_of: HashMap<OutputId, MachineId>,
    /// Calibration entries no declaration takes (for EMS201).
    pub unused_calibration: Vec<UnusedCalibration>,
}

/// Analyse a parsed file. Returns the program when there was no error.
pub fn analyze(file: &ast::File, opts: Options<'_>) -> (Option<Program>, Vec<Diagnostic>) {
    let mut c = Checker::new(file, opts);
    c.run();
    let diags = c.sink.diags.clone();
    if c.sink.has_errors() {
        (None, diags)
    } else {
        (Some(c.prog), diags)
    }
}

/// Like [`analyze`] but keeps the (possibly partial) program even after
/// errors, for lints that still make sense.
pub fn analyze_partial(file: &ast::File, opts: Options<'_>) -> Analysis {
    let mut c = Checker::new(file, opts);
    c.run();
    Analysis {
        program: c.prog,
        diags: c.sink.diags,
        used: c.used,
        timer_notes: c.timer_notes,
        unused_calibration: c.unused_calibration,
    }
}

/// Everything analysis learned, for the linter.
pub struct Analysis {
    pub program: Program,
    pub diags: Vec<Diagnostic>,
    /// Names read somewhere (globals by name; mems as `m.s.name`).
    pub used: std::collections::HashSet<String>,
    /// Timer literals below the step or not whole steps: (span, t in s, steps).
    pub timer_notes: Vec<(crate::diag::Span, f64, u32)>,
    /// Calibration entries of the vehicle that the strategy does not declare.
    pub unused_calibration: Vec<UnusedCalibration>,
}

/// A calibration entry (`param` or `table`) no declaration of the strategy takes.
#[derive(Clone, Debug)]
pub struct UnusedCalibration {
    pub what: &'static str,
    pub key: String,
    /// Where the key is written in the vehicle file.
    pub span: crate::diag::Span,
}

impl<'a> Checker<'a> {
    fn new(ast: &'a ast::File, opts: Options<'a>) -> Self {
        Checker {
            opts,
            ast,
            sink: Sink::default(),
            globals: HashMap::new(),
            prog: Program {
                name: ast.name.name.clone(),
                target: None,
                dt_s: opts.dt_s,
                inputs: Vec::new(),
                outputs: Vec::new(),
                params: Vec::new(),
                tables: Vec::new(),
                signals: Vec::new(),
                machines: Vec::new(),
                prevs: Vec::new(),
                helds: Vec::new(),
                latches: Vec::new(),
                schedule: Vec::new(),
                allows: Vec::new(),
                timers_s: Vec::new(),
            },
            signal_ast: Vec::new(),
            machine_ast: Vec::new(),
            param_ast: Vec::new(),
            output_ast: Vec::new(),
            signal_done: Vec::new(),
            reads: HashMap::new(),
            used: Default::default(),
            current_node: None,
            timer_notes: Vec::new(),
            unused_calibration: Vec::new(),
            writer_of: HashMap::new(),
        }
    }

    fn run(&mut self) {
        if !(self.opts.dt_s.is_finite() && self.opts.dt_s > 0.0) {
            self.sink.push(Diagnostic::error(
                Code::InvalidValue,
                format!("step size {} s is not a positive number", self.opts.dt_s),
            ));
            return;
        }
        self.resolve_target();
        self.declare();
        self.find_writers();
        self.bind_params();
        self.bind_tables();
        self.declare_members();
        self.check_inputs();
        self.check_signals();
        self.check_outputs();
        self.check_machines();
        self.schedule();
    }

    /// `strategy x for NAME;`: NAME must be an architecture.
    fn resolve_target(&mut self) {
        let Some(t) = &self.ast.target else { return };
        match Architecture::from_name(&t.name) {
            Some(a) => self.prog.target = Some(a),
            None => {
                let names: Vec<&str> = Architecture::ALL.iter().map(|a| a.name()).collect();
                self.sink.push(
                    Diagnostic::error(Code::UnknownName, format!("unknown architecture `{}`", t.name))
                        .label(t.span, "not an architecture")
                        .help(format!("one of: {}", names.join(", "))),
                );
            }
        }
    }

    pub(crate) fn err(&mut self, d: Diagnostic) {
        self.sink.push(d);
    }
}
