//! Lints over the checked program (`EMS1xx`–`EMS3xx`), one rule a file in
//! `rules/`. Every rule is a `check(&LintCtx, &mut Vec<Diagnostic>)`; the
//! rules that reason about values share the interval analysis of
//! [`interval`]. Error codes (`EMS0xx`) are produced by the parser and sema;
//! their documentation lives in `rules/` too, so that `emsc explain` knows
//! every code.

pub mod codes;
pub mod interval;
pub mod rules;

use crate::diag::Code;
use crate::diag::{Diagnostic, Sink, Span};
use crate::sema::hir::{HExpr, MachineId, Program, StateId, TransitionInfo};
use crate::sema::Analysis;
use crate::syntax::ast;
use codes::Level;
use interval::Ranges;

/// What the lints need of the compile unit.
#[derive(Clone, Copy, Debug)]
pub struct Options<'a> {
    /// The strategy file's name and source text (the spans point into it).
    pub name: &'a str,
    pub text: &'a str,
    pub dt_s: f64,
    /// Also run the pedantic lints (`EMS3xx`).
    pub pedantic: bool,
}

/// What a lint rule may look at: the syntax tree, everything analysis
/// learned, the compile unit (text, step, options) and the shared value
/// analysis.
pub struct LintCtx<'a> {
    pub file: &'a ast::File,
    pub analysis: &'a Analysis,
    pub input: Options<'a>,
    /// `&analysis.program`, for brevity.
    pub program: &'a Program,
    /// Interval analysis over the declared input ranges.
    pub ranges: Ranges<'a>,
}

impl<'a> LintCtx<'a> {
    pub fn new(file: &'a ast::File, analysis: &'a Analysis, input: Options<'a>) -> Self {
        let program = &analysis.program;
        LintCtx {
            file,
            analysis,
            input,
            program,
            ranges: Ranges::new(program),
        }
    }

    /// The source text of a span ("" when the span is not in the file).
    pub fn text(&self, sp: Span) -> &'a str {
        self.input.text.get(sp.start..sp.end).unwrap_or("")
    }

    /// Every transition: (machine, state, index in firing order, transition).
    pub fn transitions(&self) -> impl Iterator<Item = (MachineId, StateId, usize, &'a TransitionInfo)> + 'a {
        let p = self.program;
        p.machines.iter().enumerate().flat_map(|(mi, m)| {
            m.states.iter().enumerate().flat_map(move |(si, s)| {
                s.transitions
                    .iter()
                    .enumerate()
                    .map(move |(k, t)| (MachineId(mi as u32), StateId(si as u32), k, t))
            })
        })
    }

    /// `A -> B` for a transition of machine `m` leaving state `s`.
    pub fn transition_name(&self, m: MachineId, s: StateId, t: &TransitionInfo) -> String {
        let mi = &self.program.machines[m.ix()];
        format!(
            "{}.{} -> {}",
            mi.name,
            mi.states[s.ix()].name,
            mi.states[t.target.ix()].name
        )
    }

    /// Every expression of the program with a short description of where it
    /// sits, for rules that look at all of them.
    pub fn expressions(&self) -> Vec<&'a HExpr> {
        let p = self.program;
        let mut v: Vec<&'a HExpr> = Vec::new();
        v.extend(p.signals.iter().map(|s| &s.expr));
        v.extend(p.outputs.iter().filter_map(|o| o.default.as_ref()));
        for m in &p.machines {
            v.extend(m.locals.iter().map(|l| &l.default));
            for s in &m.states {
                v.extend(s.mems.iter().map(|x| &x.init));
                v.extend(s.entry.iter().map(|(_, e, _)| e));
                v.extend(s.equations.iter().map(|e| &e.expr));
                v.extend(s.transitions.iter().map(|t| &t.guard));
            }
        }
        v.extend(p.helds.iter().map(|h| &h.cond));
        for l in &p.latches {
            v.push(&l.set);
            v.push(&l.reset);
        }
        v.extend(p.prevs.iter().map(|x| &x.source));
        v
    }
}

/// A lint rule: its code and its check.
pub struct Rule {
    pub code: Code,
    pub check: fn(&LintCtx, &mut Vec<Diagnostic>),
}

/// Every lint rule, in code order.
pub static RULES: &[Rule] = &[
    Rule {
        code: Code::UnreachableState,
        check: rules::unreachable_state::check,
    },
    Rule {
        code: Code::GuardNeverTrue,
        check: rules::guard_never_true::check,
    },
    Rule {
        code: Code::ShadowedTransition,
        check: rules::shadowed_transition::check,
    },
    Rule {
        code: Code::OverlappingGuards,
        check: rules::overlapping_guards::check,
    },
    Rule {
        code: Code::ChatteringRisk,
        check: rules::chattering_risk::check,
    },
    Rule {
        code: Code::AfterInConjunction,
        check: rules::after_in_conjunction::check,
    },
    Rule {
        code: Code::TableExtrapolation,
        check: rules::table_extrapolation::check,
    },
    Rule {
        code: Code::TimerBelowStep,
        check: rules::timer_below_step::check,
    },
    Rule {
        code: Code::DeadEndState,
        check: rules::dead_end_state::check,
    },
    Rule {
        code: Code::RestartingSelfLoop,
        check: rules::restarting_self_loop::check,
    },
    Rule {
        code: Code::UnusedDeclaration,
        check: rules::unused_declaration::check,
    },
    Rule {
        code: Code::RedundantDefault,
        check: rules::redundant_default::check,
    },
    Rule {
        code: Code::MagicThreshold,
        check: rules::magic_threshold::check,
    },
    Rule {
        code: Code::FloatEquality,
        check: rules::float_equality::check,
    },
];

/// Run every lint rule (pedantic ones only when asked). Only called on
/// programs without errors.
pub fn run(file: &ast::File, a: &Analysis, input: Options<'_>) -> Vec<Diagnostic> {
    let ctx = LintCtx::new(file, a, input);
    let mut out = Vec::new();
    for r in RULES {
        let level = r.code.level();
        if level == Level::Pedantic && !input.pedantic {
            continue;
        }
        (r.check)(&ctx, &mut out);
    }
    out
}

/// Drop warnings the file allows (`allow EMS105 "reason";`). Errors stay.
pub fn apply_allows(sink: &mut Sink, file: Option<&ast::File>) {
    let Some(file) = file else { return };
    let allowed: Vec<Code> = file
        .items
        .iter()
        .filter_map(|i| match i {
            ast::Item::Allow(a) => codes::lookup(&a.code.name).map(|c| c.code),
            _ => None,
        })
        .collect();
    sink.diags
        .retain(|d| d.severity == crate::diag::Severity::Error || !allowed.contains(&d.code));
}

/// A number for messages: integers without decimals, others with up to four.
pub fn fmt_num(x: f64) -> String {
    if !x.is_finite() {
        return if x.is_nan() {
            "NaN".into()
        } else if x > 0.0 {
            "inf".into()
        } else {
            "-inf".into()
        };
    }
    let r = x.round();
    if x.abs() < 1e15 && (x - r).abs() <= 1e-9 * x.abs().max(1.0) {
        return format!("{}", r as i64);
    }
    if x.abs() >= 1e15 || x.abs() < 1e-4 {
        return format!("{x:e}");
    }
    let s = format!("{x:.4}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    s.to_string()
}

/// A value in a unit: `16.67` m/s in `km/h` is "60 km/h"; unit `1` prints no unit.
pub fn fmt_in(x_si: f64, unit: Option<&crate::units::Unit>) -> String {
    match unit {
        Some(u) if u.text != "1" && u.scale != 0.0 => {
            format!("{} {}", fmt_num(x_si / u.scale), u.text)
        }
        _ => fmt_num(x_si),
    }
}

/// `[lo, hi] unit` for messages.
pub fn fmt_range(lo: f64, hi: f64, unit: Option<&crate::units::Unit>) -> String {
    match unit {
        Some(u) if u.text != "1" && u.scale != 0.0 => {
            format!("[{}, {}] {}", fmt_num(lo / u.scale), fmt_num(hi / u.scale), u.text)
        }
        _ => format!("[{}, {}]", fmt_num(lo), fmt_num(hi)),
    }
}

/// The direct sub-expressions of an expression.
pub fn children(e: &HExpr) -> Vec<&HExpr> {
    use crate::sema::hir::HKind;
    match &e.kind {
        HKind::Unary(_, a) | HKind::Abs(a) => vec![a],
        HKind::Binary(_, a, b) | HKind::Min(a, b) | HKind::Max(a, b) => vec![a, b],
        HKind::If(c, a, b) => vec![c, a, b],
        HKind::Lookup(_, args) => args.iter().collect(),
        _ => Vec::new(),
    }
}

impl LintCtx<'_> {
    /// Inputs an expression reads, directly or through signals, in declaration order.
    pub fn inputs_read(&self, e: &HExpr) -> Vec<crate::sema::hir::InputId> {
        use crate::sema::hir::{HKind, InputId};
        let p = self.program;
        let mut seen_sig = vec![false; p.signals.len()];
        let mut found = vec![false; p.inputs.len()];
        let mut stack: Vec<&HExpr> = vec![e];
        while let Some(x) = stack.pop() {
            x.walk(&mut |y| match &y.kind {
                HKind::Input(i) => {
                    if let Some(f) = found.get_mut(i.ix()) {
                        *f = true;
                    }
                }
                HKind::Signal(s) => {
                    if let Some(seen) = seen_sig.get_mut(s.ix()) {
                        if !*seen {
                            *seen = true;
                            stack.push(&p.signals[s.ix()].expr);
                        }
                    }
                }
                HKind::Held(h) => {
                    if let Some(hi) = p.helds.get(h.ix()) {
                        stack.push(&hi.cond);
                    }
                }
                HKind::Latch(l) => {
                    if let Some(li) = p.latches.get(l.ix()) {
                        stack.push(&li.set);
                        stack.push(&li.reset);
                    }
                }
                _ => {}
            });
        }
        (0..p.inputs.len())
            .filter(|&i| found[i])
            .map(|i| InputId(i as u32))
            .collect()
    }

    /// "`v_veh` in [0, 200] km/h" (declared range, as the VM clamps it).
    pub fn describe_input(&self, i: crate::sema::hir::InputId) -> String {
        let x = &self.program.inputs[i.ix()];
        if x.ty == crate::sema::hir::Ty::Bool {
            return format!("`{}` is a bool", x.name);
        }
        match x.range {
            Some((lo, hi)) => format!("`{}` in {}", x.name, fmt_range(lo, hi, x.unit.as_ref())),
            None => format!("`{}` unbounded", x.name),
        }
    }
}
