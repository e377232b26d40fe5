//! Declarations: register every global name, resolve declared types and
//! units, bind inputs and outputs to plant signals, lay out machines.

use super::hir::*;
use super::{Checker, Sym};
use crate::diag::Code;
use crate::diag::{Diagnostic, Span};
use crate::hcu::signals::{self as io, SignalKind};
use crate::syntax::ast::{self, Item, TypeRef, UnitRef};
use crate::units::{parse_unit, Unit};

impl<'a> Checker<'a> {
    pub(crate) fn unit(&mut self, u: &UnitRef) -> Option<Unit> {
        match parse_unit(&u.text) {
            Ok(unit) => Some(unit),
            Err(msg) => {
                self.err(Diagnostic::error(Code::UnitMismatch, format!("unknown unit `{}`", u.text)).label(u.span, msg.to_string()).help(
                    "units are written without spaces from the atoms in docs/semantics.md, e.g. `km/h`, `N/(km/h)^2`",
                ));
                None
            }
        }
    }

    pub(crate) fn type_ref(&mut self, t: &TypeRef) -> (Ty, Option<Unit>) {
        match t {
            TypeRef::Bool(_) => (Ty::Bool, None),
            TypeRef::Mode(_) => (Ty::Mode, None),
            TypeRef::Unit(u) => match self.unit(u) {
                Some(unit) => (Ty::Num(unit.dim), Some(unit)),
                None => (Ty::Unknown, None),
            },
        }
    }

    fn define(&mut self, name: &ast::Ident, sym: Sym) {
        if let Some(prev) = self.globals.get(&name.name) {
            let what = match prev {
                Sym::Input(_) => "an input",
                Sym::Output(_) => "an output",
                Sym::Param(_) => "a param",
                Sym::Table(_) => "a table",
                Sym::Signal(_) => "a signal",
                Sym::Machine(_) => "a machine",
            };
            let first = self.decl_span(*prev);
            self.err(
                Diagnostic::error(Code::DuplicateDeclaration, format!("`{}` is declared twice", name.name))
                    .label(name.span, "declared again here")
                    .label(first, format!("first declared here as {what}"))
                    .help(
                        "rename one of them; inputs, outputs, params, tables, signals and machines share one namespace",
                    ),
            );
            return;
        }
        self.globals.insert(name.name.clone(), sym);
    }

    pub(crate) fn decl_span(&self, s: Sym) -> Span {
        match s {
            Sym::Input(i) => self.prog.inputs[i.ix()].span,
            Sym::Output(i) => self.prog.outputs[i.ix()].span,
            Sym::Param(i) => self.prog.params[i.ix()].span,
            Sym::Table(i) => self.prog.tables[i.ix()].span,
            Sym::Signal(i) => self.prog.signals[i.ix()].span,
            Sym::Machine(i) => self.prog.machines[i.ix()].span,
        }
    }

    pub(crate) fn declare(&mut self) {
        let ast = self.ast;
        for item in &ast.items {
            match item {
                Item::Input(d) => {
                    let (ty, unit) = self.type_ref(&d.ty);
                    for n in &d.names {
                        let signal = self.bind_input(n, ty, &d.ty);
                        let id = InputId(self.prog.inputs.len() as u32);
                        self.prog.inputs.push(InputInfo {
                            name: n.name.clone(),
                            span: n.span,
                            ty,
                            unit: unit.clone(),
                            range: None,
                            signal: signal.unwrap_or(0),
                        });
                        self.define(n, Sym::Input(id));
                    }
                }
                Item::Output(d) => {
                    let (ty, unit) = self.type_ref(&d.ty);
                    let actuator = self.bind_output(&d.name, ty, &d.ty);
                    let id = OutputId(self.prog.outputs.len() as u32);
                    self.prog.outputs.push(OutputInfo {
                        name: d.name.name.clone(),
                        span: d.name.span,
                        ty,
                        unit,
                        default: None,
                        writer: None,
                        actuator: actuator.unwrap_or(io::Actuator::Mode),
                    });
                    self.output_ast.push(d);
                    self.define(&d.name, Sym::Output(id));
                }
                Item::Param(d) => {
                    let (ty, unit) = self.type_ref(&d.ty);
                    let id = ParamId(self.prog.params.len() as u32);
                    self.prog.params.push(ParamInfo {
                        name: d.name.name.clone(),
                        span: d.name.span,
                        ty,
                        unit,
                        value: f64::NAN,
                        from_calibration: false,
                        fit: None,
                    });
                    self.param_ast.push(d);
                    self.define(&d.name, Sym::Param(id));
                }
                Item::Table(d) => {
                    let id = TableId(self.prog.tables.len() as u32);
                    let out_unit = self.unit(&d.out_unit).unwrap_or_else(Unit::none);
                    let mut axes = Vec::new();
                    for a in &d.axes {
                        let unit = self.unit(&a.unit).unwrap_or_else(Unit::none);
                        axes.push(AxisInfo {
                            name: a.name.name.clone(),
                            unit,
                            points: Vec::new(),
                        });
                    }
                    if d.axes.len() > 2 {
                        self.err(
                            Diagnostic::error(
                                Code::TableShapeMismatch,
                                format!("table `{}` has {} axes", d.name.name, d.axes.len()),
                            )
                            .label(d.name.span, "1-D and 2-D tables are supported")
                            .help("split the table, or index a 2-D table per value of the third variable"),
                        );
                    }
                    self.prog.tables.push(TableInfo {
                        name: d.name.name.clone(),
                        span: d.name.span,
                        axes,
                        out_unit,
                        data: Vec::new(),
                        extrapolate: false,
                        from_calibration: d.body.is_none(),
                        fit: None,
                    });
                    self.define(&d.name, Sym::Table(id));
                }
                Item::Signal(d) => {
                    let id = SignalId(self.prog.signals.len() as u32);
                    self.prog.signals.push(SignalInfo {
                        name: d.name.name.clone(),
                        span: d.name.span,
                        ty: Ty::Unknown,
                        expr: HExpr {
                            kind: HKind::Const(0.0),
                            ty: Ty::Unknown,
                            span: d.span,
                        },
                    });
                    self.signal_ast.push(d);
                    self.signal_done.push(None);
                    self.define(&d.name, Sym::Signal(id));
                }
                Item::Machine(d) => self.declare_machine(d),
                Item::Allow(a) => self.declare_allow(a),
            }
        }
    }

    /// A state machine: its states (each name once) and its initial state.
    fn declare_machine(&mut self, d: &'a ast::MachineDecl) {
        let id = MachineId(self.prog.machines.len() as u32);
        let mut states: Vec<StateInfo> = Vec::new();
        for s in &d.states {
            if let Some(first) = states.iter().find(|x| x.name == s.name.name) {
                let fs = first.span;
                self.err(
                    Diagnostic::error(
                        Code::DuplicateDeclaration,
                        format!("state `{}` is declared twice in `{}`", s.name.name, d.name.name),
                    )
                    .label(s.name.span, "declared again here")
                    .label(fs, "first declared here")
                    .help("give each state of a machine its own name"),
                );
            }
            states.push(StateInfo {
                name: s.name.name.clone(),
                span: s.name.span,
                is_final: s.is_final,
                mems: Vec::new(),
                entry: Vec::new(),
                equations: Vec::new(),
                transitions: Vec::new(),
            });
        }
        let initial = match states.iter().position(|s| s.name == d.initial.name) {
            Some(i) => StateId(i as u32),
            None => {
                let names: Vec<&str> = states.iter().map(|s| s.name.as_str()).collect();
                self.err(
                    Diagnostic::error(
                        Code::UnknownState,
                        format!("machine `{}` has no state `{}`", d.name.name, d.initial.name),
                    )
                    .label(d.initial.span, "named as the initial state")
                    .help(format!("the states of `{}` are: {}", d.name.name, names.join(", "))),
                );
                StateId(0)
            }
        };
        if states.is_empty() {
            self.err(
                Diagnostic::error(Code::UnknownState, format!("machine `{}` has no states", d.name.name))
                    .label(d.name.span, "declared here")
                    .help("add at least the initial state"),
            );
        }
        self.prog.machines.push(MachineInfo {
            name: d.name.name.clone(),
            span: d.name.span,
            initial,
            initial_span: d.initial.span,
            locals: Vec::new(),
            states,
            outputs: Vec::new(),
        });
        self.machine_ast.push(d);
        self.define(&d.name, Sym::Machine(id));
    }

    /// `allow CODE "reason";`: only warnings can be allowed, and only with a reason.
    fn declare_allow(&mut self, a: &ast::AllowDecl) {
        match crate::diag::code::lookup(&a.code.name) {
            Some(c) if c.level != crate::diag::code::Level::Error => {
                if a.reason.trim().is_empty() {
                    self.err(
                        Diagnostic::error(Code::InvalidValue, "an `allow` needs a reason")
                            .label(a.span, "no reason given")
                            .help(format!("say why: `allow {} \"…\";`", c.code)),
                    );
                }
                self.prog.allows.push(Allow {
                    code: c.code,
                    reason: a.reason.clone(),
                    span: a.span,
                })
            }
            Some(c) => self.err(
                Diagnostic::error(
                    Code::InvalidValue,
                    format!("`{}` ({}) is an error and cannot be allowed", c.code, c.name),
                )
                .label(a.code.span, "errors cannot be allowed")
                .help("fix the error instead"),
            ),
            None => self.err(
                Diagnostic::error(Code::UnknownName, format!("unknown lint `{}`", a.code.name))
                    .label(a.code.span, "not a lint code or name")
                    .help("`emsc explain` lists the codes; write e.g. `allow EMS105 \"reason\";`"),
            ),
        }
    }

    fn bind_input(&mut self, n: &ast::Ident, ty: Ty, tref: &TypeRef) -> Option<usize> {
        let Some(ix) = io::input_signal(&n.name) else {
            let names: Vec<&str> = io::INPUTS.iter().map(|s| s.name).collect();
            let near = closest(&n.name, &names);
            self.err(
                Diagnostic::error(Code::UnknownPlantSignal, format!("`{}` is not a plant signal", n.name))
                    .label(n.span, "no such input")
                    .help(match near {
                        Some(c) => format!("did you mean `{c}`? inputs: {}", names.join(", ")),
                        None => format!("inputs the plant provides: {}", names.join(", ")),
                    }),
            );
            return None;
        };
        self.check_kind(n, io::INPUTS[ix].kind, ty, tref);
        Some(ix)
    }

    fn bind_output(&mut self, n: &ast::Ident, ty: Ty, tref: &TypeRef) -> Option<io::Actuator> {
        let Some(ix) = io::output_signal(&n.name) else {
            let names: Vec<&str> = io::OUTPUTS.iter().map(|s| s.name).collect();
            let near = closest(&n.name, &names);
            self.err(
                Diagnostic::error(
                    Code::UnknownPlantSignal,
                    format!("`{}` is not an actuator request", n.name),
                )
                .label(n.span, "no such output")
                .help(match near {
                    Some(c) => format!("did you mean `{c}`? outputs: {}", names.join(", ")),
                    None => format!(
                        "outputs the plant accepts: {}; use a `signal` for internal values",
                        names.join(", ")
                    ),
                }),
            );
            return None;
        };
        self.check_kind(n, io::OUTPUTS[ix].kind, ty, tref);
        Some(io::OUTPUTS[ix].actuator)
    }

    fn check_kind(&mut self, n: &ast::Ident, kind: SignalKind, ty: Ty, tref: &TypeRef) {
        let ok = match (kind, ty) {
            (_, Ty::Unknown) => true,
            (SignalKind::Bool, Ty::Bool) | (SignalKind::Mode, Ty::Mode) => true,
            (SignalKind::Num(d), Ty::Num(e)) => d == e,
            _ => false,
        };
        if !ok {
            let want = match kind {
                SignalKind::Bool => "bool".to_string(),
                SignalKind::Mode => "mode".to_string(),
                SignalKind::Num(d) => d.describe(),
            };
            self.err(
                Diagnostic::error(
                    Code::UnknownPlantSignal,
                    format!("`{}` is {want}, declared as {}", n.name, ty.describe()),
                )
                .label(tref.span(), format!("expected {want}"))
                .help(format!("declare `{}` with a unit of {want}", n.name)),
            );
        }
    }
}

/// The candidate with the smallest edit distance, if it is close.
pub fn closest<'b>(name: &str, candidates: &[&'b str]) -> Option<&'b str> {
    let mut best: Option<(usize, &str)> = None;
    for c in candidates {
        let d = edit_distance(name, c);
        if d <= 2.max(name.len() / 3) && best.is_none_or(|(bd, _)| d < bd) {
            best = Some((d, c));
        }
    }
    best.map(|b| b.1)
}

fn edit_distance(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.chars().collect();
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for i in 1..=a.len() {
        let mut cur = vec![i; b.len() + 1];
        for j in 1..=b.len() {
            let cost = usize::from(a[i - 1] != b[j - 1]);
            cur[j] = (prev[j] + 1).min(cur[j - 1] + 1).min(prev[j - 1] + cost);
        }
        prev = cur;
    }
    prev[b.len()]
}
