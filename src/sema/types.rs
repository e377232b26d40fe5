//! Expressions: name lookup in scope, unit/type checking, SI conversion of
//! literals, desugaring of built-in functions; and the per-declaration
//! checks of signals, outputs and machines.

use super::hir::*;
use super::{Checker, Ctx, Sym};
use crate::diag::Code;
use crate::diag::{Diagnostic, Span};
use crate::hcu::Mode;
use crate::syntax::ast::{self, BinOp, Expr, ExprKind, UnOp};
use crate::units::{si_name, Dim};

/// "velocity in km/h" (a dimension and the unit it is written in), "dimensionless".
fn dim_in(d: Dim, unit: &str) -> String {
    if d.is_none() {
        return "dimensionless".to_string();
    }
    let name = d.describe();
    let bare = name.split(" (").next().unwrap_or(&name).to_string();
    format!("{bare} in {unit}")
}

fn mk(kind: HKind, ty: Ty, span: Span) -> HExpr {
    HExpr { kind, ty, span }
}

fn unknown(span: Span) -> HExpr {
    mk(HKind::Const(0.0), Ty::Unknown, span)
}

/// Fold constant expressions (literals and params) exactly as the VM would compute them.
pub fn const_eval(e: &HExpr, params: &[ParamInfo]) -> Option<f64> {
    Some(match &e.kind {
        HKind::Const(x) => *x,
        HKind::Param(p) => params.get(p.ix())?.value,
        HKind::Unary(UnOp::Neg, a) => -const_eval(a, params)?,
        HKind::Unary(UnOp::Not, a) => crate::sema::ops::not(const_eval(a, params)?),
        HKind::Binary(op, a, b) => crate::sema::ops::binary(*op, const_eval(a, params)?, const_eval(b, params)?),
        HKind::Min(a, b) => crate::sema::ops::min(const_eval(a, params)?, const_eval(b, params)?),
        HKind::Max(a, b) => crate::sema::ops::max(const_eval(a, params)?, const_eval(b, params)?),
        HKind::Abs(a) => const_eval(a, params)?.abs(),
        HKind::If(c, a, b) => {
            if const_eval(c, params)? != 0.0 {
                const_eval(a, params)?
            } else {
                const_eval(b, params)?
            }
        }
        _ => return None,
    })
}

/// The first `n` arguments' expressions.
fn positional(args: &[ast::Arg], n: usize) -> Vec<&Expr> {
    args.iter().take(n).map(|a| &a.expr).collect()
}

impl<'a> Checker<'a> {
    /// A readable unit for an expression, for help texts.
    pub(crate) fn unit_hint(&self, e: &HExpr) -> String {
        let declared = match &e.kind {
            HKind::Input(i) => self.prog.inputs[i.ix()].unit.as_ref().map(|u| u.text.clone()),
            HKind::Param(i) => self.prog.params[i.ix()].unit.as_ref().map(|u| u.text.clone()),
            HKind::Output(i) => self.prog.outputs[i.ix()].unit.as_ref().map(|u| u.text.clone()),
            HKind::Lookup(t, _) => Some(self.prog.tables[t.ix()].out_unit.text.clone()),
            _ => None,
        };
        match (declared, e.ty) {
            (Some(u), _) => u,
            (None, Ty::Num(d)) => si_name(d),
            (None, t) => t.describe(),
        }
    }

    fn note_read(&mut self, ctx: &Ctx, to: Node, span: Span) {
        let from = match ctx.machine {
            Some(m) => Node::Machine(m),
            None => match self.current_node {
                Some(n) => n,
                None => return,
            },
        };
        // A machine reads its own locals and outputs in order (machines.rs
        // checks that); any other node reading itself is a one-node loop (EMS002).
        if from == to && matches!(from, Node::Machine(_)) {
            return;
        }
        self.reads.entry(from).or_default().push((to, span));
    }

    pub(crate) fn expr(&mut self, e: &Expr, ctx: &Ctx) -> HExpr {
        let sp = e.span;
        match &e.kind {
            ExprKind::Num(x, unit) => {
                if !x.is_finite() {
                    self.err(
                        Diagnostic::error(Code::InvalidValue, "number out of range")
                            .label(sp, "does not fit a 64-bit float")
                            .help("use a smaller number or a larger unit"),
                    );
                    return unknown(sp);
                }
                match unit {
                    None => mk(HKind::Const(*x), Ty::Num(Dim::NONE), sp),
                    Some(u) => match self.unit(u) {
                        Some(u) => mk(HKind::Const(x * u.scale), Ty::Num(u.dim), sp),
                        None => unknown(sp),
                    },
                }
            }
            ExprKind::Bool(b) => mk(HKind::Const(f64::from(u8::from(*b))), Ty::Bool, sp),
            ExprKind::ModeLit(m) => match Mode::from_name(m) {
                Some(mode) => mk(HKind::Const(mode as u8 as f64), Ty::Mode, sp),
                None => {
                    let names: Vec<String> = Mode::ALL.iter().map(|m| format!("#{}", m.name())).collect();
                    self.err(
                        Diagnostic::error(Code::UnknownName, format!("unknown mode `#{m}`"))
                            .label(sp, "not a mode")
                            .help(format!("modes: {}", names.join(", "))),
                    );
                    unknown(sp)
                }
            },
            ExprKind::Name(n) => self.name(n, ctx),
            ExprKind::Path(m, x) => self.path(m, x, ctx),
            ExprKind::InState(m, s) => {
                if ctx.constant {
                    return self.not_constant(sp);
                }
                let Some(Sym::Machine(mid)) = self.globals.get(&m.name).copied() else {
                    self.err(
                        Diagnostic::error(Code::UnknownName, format!("no machine `{}`", m.name))
                            .label(m.span, "not a machine")
                            .help("`in(Machine.State)` names a machine and one of its states"),
                    );
                    return unknown(sp);
                };
                self.used.insert(m.name.clone());
                let mi = &self.prog.machines[mid.ix()];
                match mi.states.iter().position(|st| st.name == s.name) {
                    Some(six) => {
                        if ctx.machine != Some(mid) {
                            self.note_read(ctx, Node::Machine(mid), sp);
                        }
                        mk(HKind::InState(mid, StateId(six as u32)), Ty::Bool, sp)
                    }
                    None => {
                        let names: Vec<String> = mi.states.iter().map(|x| x.name.clone()).collect();
                        self.err(
                            Diagnostic::error(
                                Code::UnknownState,
                                format!("machine `{}` has no state `{}`", m.name, s.name),
                            )
                            .label(s.span, "no such state")
                            .help(format!(
                                "the states of `{}` are: {}",
                                m.name,
                                names.join(", ")
                            )),
                        );
                        unknown(sp)
                    }
                }
            }
            ExprKind::Unary(op, a) => {
                let ha = self.expr(a, ctx);
                match (op, ha.ty) {
                    (_, Ty::Unknown) => unknown(sp),
                    (UnOp::Neg, Ty::Num(d)) => mk(HKind::Unary(UnOp::Neg, Box::new(ha)), Ty::Num(d), sp),
                    (UnOp::Not, Ty::Bool) => mk(HKind::Unary(UnOp::Not, Box::new(ha)), Ty::Bool, sp),
                    (UnOp::Neg, t) => {
                        self.type_err(a.span, "a number", t, "`-` negates numbers");
                        unknown(sp)
                    }
                    (UnOp::Not, t) => {
                        self.type_err(
                            a.span,
                            "a bool",
                            t,
                            "`!` negates conditions; compare first, e.g. `x > 0 Nm`",
                        );
                        unknown(sp)
                    }
                }
            }
            ExprKind::Binary(op, a, b) => {
                let ha = self.expr(a, ctx);
                let hb = self.expr(b, ctx);
                self.binary(*op, ha, hb, sp)
            }
            ExprKind::If(c, a, b) => {
                let hc = self.expr(c, ctx);
                let ha = self.expr(a, ctx);
                let hb = self.expr(b, ctx);
                if !matches!(hc.ty, Ty::Bool | Ty::Unknown) {
                    self.type_err(
                        c.span,
                        "a bool condition",
                        hc.ty,
                        "`if` needs a condition such as `v_veh > 20 km/h`",
                    );
                }
                let ty = self.same_ty(&ha, &hb, "the two branches of `if`");
                mk(HKind::If(Box::new(hc), Box::new(ha), Box::new(hb)), ty, sp)
            }
            ExprKind::Call(f, args) => self.call(f, args, ctx, sp),
        }
    }

    fn not_constant(&mut self, sp: Span) -> HExpr {
        self.err(
            Diagnostic::error(Code::InvalidValue, "a constant is needed here")
                .label(sp, "changes at run time")
                .help("use literals and params only (e.g. `2 s`, `soc_cs + 3 %`)"),
        );
        unknown(sp)
    }

    pub(crate) fn type_err(&mut self, sp: Span, want: &str, got: Ty, help: &str) {
        self.err(
            Diagnostic::error(Code::TypeMismatch, format!("expected {want}, found {}", got.describe()))
                .label(sp, format!("this is {}", got.describe()))
                .help(help.to_string()),
        );
    }

    /// Types of `a` and `b` must agree (numbers: same dimension).
    pub(crate) fn same_ty(&mut self, a: &HExpr, b: &HExpr, what: &str) -> Ty {
        match (a.ty, b.ty) {
            (Ty::Unknown, t) | (t, Ty::Unknown) => t,
            (x, y) if x == y => x,
            (Ty::Num(da), Ty::Num(db)) => {
                self.unit_mismatch(a, b, da, db, what);
                Ty::Unknown
            }
            (x, y) => {
                self.err(
                    Diagnostic::error(
                        Code::TypeMismatch,
                        format!("{what} have different kinds: {} and {}", x.describe(), y.describe()),
                    )
                    .label(a.span, x.describe())
                    .label(b.span, y.describe())
                    .help("both sides must be numbers of one dimension, both bools or both modes"),
                );
                Ty::Unknown
            }
        }
    }

    fn unit_mismatch(&mut self, a: &HExpr, b: &HExpr, da: Dim, db: Dim, what: &str) {
        let (ua, ub) = (self.unit_hint(a), self.unit_hint(b));
        // A bare number against a quantity: the classic `v > 60`.
        let bare = |e: &HExpr| matches!(e.kind, HKind::Const(_)) && e.ty == Ty::Num(Dim::NONE);
        let help = if bare(b) && !da.is_none() {
            format!("write the unit on the number: `… {ua}`")
        } else if bare(a) && !db.is_none() {
            format!("write the unit on the number: `… {ub}`")
        } else {
            "convert one side (multiply or divide by a quantity) so both have the same dimension".to_string()
        };
        self.err(
            Diagnostic::error(
                Code::UnitMismatch,
                format!("unit mismatch in {what}: {} vs {}", da.describe(), db.describe()),
            )
            .label(a.span, dim_in(da, &ua))
            .label(b.span, dim_in(db, &ub))
            .help(help),
        );
    }

    fn binary(&mut self, op: BinOp, a: HExpr, b: HExpr, sp: Span) -> HExpr {
        if a.ty == Ty::Unknown || b.ty == Ty::Unknown {
            return mk(
                HKind::Binary(op, Box::new(a), Box::new(b)),
                if op.is_comparison() || matches!(op, BinOp::And | BinOp::Or) {
                    Ty::Bool
                } else {
                    Ty::Unknown
                },
                sp,
            );
        }
        let ty = match op {
            BinOp::And | BinOp::Or => {
                for x in [&a, &b] {
                    if x.ty != Ty::Bool {
                        self.type_err(x.span, "a bool", x.ty, "`&&` and `||` combine conditions");
                    }
                }
                Ty::Bool
            }
            BinOp::Eq | BinOp::Ne => {
                self.same_ty(&a, &b, &format!("the operands of `{}`", op.symbol()));
                Ty::Bool
            }
            BinOp::Lt | BinOp::Le | BinOp::Gt | BinOp::Ge => {
                for x in [&a, &b] {
                    if !matches!(x.ty, Ty::Num(_)) {
                        self.type_err(x.span, "a number", x.ty, "only numbers can be ordered");
                    }
                }
                if let (Ty::Num(_), Ty::Num(_)) = (a.ty, b.ty) {
                    self.same_ty(&a, &b, &format!("the operands of `{}`", op.symbol()));
                }
                Ty::Bool
            }
            BinOp::Add | BinOp::Sub => {
                for x in [&a, &b] {
                    if !matches!(x.ty, Ty::Num(_)) {
                        self.type_err(x.span, "a number", x.ty, "arithmetic needs numbers");
                        return unknown(sp);
                    }
                }
                self.same_ty(&a, &b, &format!("the operands of `{}`", op.symbol()))
            }
            BinOp::Mul | BinOp::Div => match (a.ty, b.ty) {
                (Ty::Num(da), Ty::Num(db)) => Ty::Num(if op == BinOp::Mul { da.times(db) } else { da.per(db) }),
                _ => {
                    let bad = if matches!(a.ty, Ty::Num(_)) { &b } else { &a };
                    self.type_err(
                        bad.span,
                        "a number",
                        bad.ty,
                        "arithmetic needs numbers; use `if c then x else y` to choose by a condition",
                    );
                    return unknown(sp);
                }
            },
        };
        mk(HKind::Binary(op, Box::new(a), Box::new(b)), ty, sp)
    }

    fn name(&mut self, n: &ast::Ident, ctx: &Ctx) -> HExpr {
        let sp = n.span;
        // Innermost scope first: mems of the current state, locals of the machine.
        if let (Some(m), Some(s)) = (ctx.machine, ctx.state) {
            let st = &self.prog.machines[m.ix()].states[s.ix()];
            if let Some(i) = st.mems.iter().position(|x| x.name == n.name) {
                let ty = st.mems[i].ty;
                if ctx.constant {
                    return self.not_constant(sp);
                }
                self.used.insert(format!("{}.{}.{}", m.ix(), s.ix(), n.name));
                return mk(HKind::Mem(m, s, i as u32), ty, sp);
            }
        }
        if let Some(m) = ctx.machine {
            let mi = &self.prog.machines[m.ix()];
            if let Some(i) = mi.locals.iter().position(|x| x.name == n.name) {
                let ty = mi.locals[i].ty;
                if ctx.constant {
                    return self.not_constant(sp);
                }
                if ctx.guard {
                    self.own_read_in_guard(n, m);
                }
                return mk(HKind::Local(m, i as u32), ty, sp);
            }
        }
        let Some(sym) = self.globals.get(&n.name).copied() else {
            let mut names: Vec<&str> = self.globals.keys().map(|s| s.as_str()).collect();
            names.sort();
            let near = super::resolve::closest(&n.name, &names);
            self.err(
                Diagnostic::error(Code::UnknownName, format!("`{}` is not declared", n.name))
                    .label(sp, "unknown name")
                    .help(match near {
                        Some(c) => format!("did you mean `{c}`?"),
                        None => "declare it as an input, param, signal or output".to_string(),
                    }),
            );
            return unknown(sp);
        };
        self.used.insert(n.name.clone());
        if ctx.constant && !matches!(sym, Sym::Param(_)) {
            return self.not_constant(sp);
        }
        match sym {
            Sym::Input(i) => mk(HKind::Input(i), self.prog.inputs[i.ix()].ty, sp),
            Sym::Param(i) => mk(HKind::Param(i), self.prog.params[i.ix()].ty, sp),
            Sym::Signal(i) => {
                let ty = self.signal_type(i);
                self.note_read(ctx, Node::Signal(i), sp);
                mk(HKind::Signal(i), ty, sp)
            }
            Sym::Output(o) => {
                let ty = self.prog.outputs[o.ix()].ty;
                if let Some(m) = ctx.machine {
                    if ctx.guard && self.writes_output(m, o) {
                        self.own_read_in_guard(n, m);
                    }
                }
                match self.output_writer(o) {
                    Some(w) => {
                        if ctx.machine != Some(w) {
                            self.note_read(ctx, Node::Machine(w), sp)
                        }
                    }
                    None => self.note_read(ctx, Node::OutputDefault(o), sp),
                }
                mk(HKind::Output(o), ty, sp)
            }
            Sym::Table(_) => {
                self.err(
                    Diagnostic::error(Code::TypeMismatch, format!("table `{}` used as a value", n.name))
                        .label(sp, "a table")
                        .help(format!("look it up with arguments: `{}(x)`", n.name)),
                );
                unknown(sp)
            }
            Sym::Machine(_) => {
                self.err(
                    Diagnostic::error(Code::TypeMismatch, format!("machine `{}` used as a value", n.name))
                        .label(sp, "a machine")
                        .help(format!(
                            "test its state with `in({}.State)` or read a local with `{}.name`",
                            n.name, n.name
                        )),
                );
                unknown(sp)
            }
        }
    }

    fn own_read_in_guard(&mut self, n: &ast::Ident, m: MachineId) {
        let mname = self.prog.machines[m.ix()].name.clone();
        self.err(
            Diagnostic::error(
                Code::CausalityCycle,
                format!("the guard reads `{}`, which `{mname}` itself writes this step", n.name),
            )
            .label(
                n.span,
                "written by this machine's state equations, after its transitions",
            )
            .help(format!("read last step's value with `prev({})`", n.name)),
        );
    }

    fn path(&mut self, m: &ast::Ident, x: &ast::Ident, ctx: &Ctx) -> HExpr {
        let sp = m.span.join(x.span);
        let Some(Sym::Machine(mid)) = self.globals.get(&m.name).copied() else {
            self.err(
                Diagnostic::error(Code::UnknownName, format!("no machine `{}`", m.name))
                    .label(m.span, "not a machine")
                    .help("`Machine.name` reads a machine's `local`"),
            );
            return unknown(sp);
        };
        if ctx.constant {
            return self.not_constant(sp);
        }
        self.used.insert(m.name.clone());
        let mi = &self.prog.machines[mid.ix()];
        match mi.locals.iter().position(|l| l.name == x.name) {
            Some(i) => {
                let ty = mi.locals[i].ty;
                if ctx.machine == Some(mid) && ctx.guard {
                    self.own_read_in_guard(x, mid);
                }
                if ctx.machine != Some(mid) {
                    self.note_read(ctx, Node::Machine(mid), sp);
                }
                mk(HKind::Local(mid, i as u32), ty, sp)
            }
            None => {
                let names: Vec<String> = mi.locals.iter().map(|l| l.name.clone()).collect();
                self.err(
                    Diagnostic::error(
                        Code::UnknownName,
                        format!("machine `{}` has no local `{}`", m.name, x.name),
                    )
                    .label(x.span, "no such local")
                    .help(if names.is_empty() {
                        format!("declare it in `{}`: `local {}: … = …;`", m.name, x.name)
                    } else {
                        format!("locals of `{}`: {}", m.name, names.join(", "))
                    }),
                );
                unknown(sp)
            }
        }
    }

    /// A constant time argument converted to whole steps, rounded up (S1).
    fn steps(&mut self, e: &Expr, ctx: &Ctx, fname: &str) -> Option<(u32, f64)> {
        let c = Ctx { constant: true, ..*ctx };
        let h = self.expr(e, &c);
        match h.ty {
            Ty::Unknown => return None,
            Ty::Num(d) if d == Dim::TIME => {}
            t => {
                self.err(
                    Diagnostic::error(
                        Code::UnitMismatch,
                        format!("`{fname}` takes a time, found {}", t.describe()),
                    )
                    .label(e.span, "not a time")
                    .help("write a duration such as `1.5 s` or `300 ms`"),
                );
                return None;
            }
        }
        let t = const_eval(&h, &self.prog.params)?;
        if t.is_nan() {
            return None; // a param without value, already reported
        }
        if !(0.0..=1e7).contains(&t) {
            self.err(
                Diagnostic::error(
                    Code::InvalidValue,
                    format!("`{fname}` needs a duration between 0 s and 10^7 s, found {t} s"),
                )
                .label(e.span, "out of range")
                .help("use a non-negative duration"),
            );
            return None;
        }
        let dt = self.opts.dt_s;
        // Round up, forgiving float noise (0.3/0.1 = 2.9999999999999996 steps is 3).
        let steps = ((t / dt) - 1e-9).ceil().max(0.0) as u32;
        Some((steps, t))
    }

    /// A call of a built-in function (`min`, `max`, `abs`, `clamp`; the
    /// temporal ones in [`Checker::temporal_call`]) or a table lookup.
    fn call(&mut self, f: &ast::Ident, args: &[ast::Arg], ctx: &Ctx, sp: Span) -> HExpr {
        let name = f.name.as_str();
        if matches!(name, "held" | "latch" | "prev" | "after") {
            if ctx.constant {
                return self.not_constant(sp);
            }
            return self.temporal_call(name, args, ctx, sp);
        }
        match name {
            "min" | "max" => {
                if !self.arity(name, sp, "a, b, …", args.len() >= 2) {
                    return unknown(sp);
                }
                let hs: Vec<HExpr> = args.iter().map(|a| self.expr(&a.expr, ctx)).collect();
                let mut acc = hs[0].clone();
                for h in hs.into_iter().skip(1) {
                    let ty = self.same_ty(&acc, &h, &format!("the arguments of `{name}`"));
                    if !matches!(ty, Ty::Num(_) | Ty::Unknown) {
                        self.type_err(h.span, "a number", ty, "min and max take numbers");
                    }
                    let s = acc.span.join(h.span);
                    acc = if name == "min" {
                        mk(HKind::Min(Box::new(acc), Box::new(h)), ty, s)
                    } else {
                        mk(HKind::Max(Box::new(acc), Box::new(h)), ty, s)
                    };
                }
                acc.span = sp;
                acc
            }
            "abs" => {
                if !self.arity(name, sp, "x", args.len() == 1) {
                    return unknown(sp);
                }
                let h = self.expr(&args[0].expr, ctx);
                if !matches!(h.ty, Ty::Num(_) | Ty::Unknown) {
                    self.type_err(h.span, "a number", h.ty, "abs takes a number");
                }
                let ty = h.ty;
                mk(HKind::Abs(Box::new(h)), ty, sp)
            }
            "clamp" => {
                if !self.arity(name, sp, "x, lo, hi", args.len() == 3) {
                    return unknown(sp);
                }
                let p = positional(args, 3);
                let (x, lo, hi) = (self.expr(p[0], ctx), self.expr(p[1], ctx), self.expr(p[2], ctx));
                let t1 = self.same_ty(&x, &lo, "the arguments of `clamp`");
                let ty = self.same_ty(&x, &hi, "the arguments of `clamp`");
                let ty = if t1 == Ty::Unknown { Ty::Unknown } else { ty };
                // clamp(x, lo, hi) = min(max(x, lo), hi)
                let inner = mk(HKind::Max(Box::new(x), Box::new(lo)), ty, sp);
                mk(HKind::Min(Box::new(inner), Box::new(hi)), ty, sp)
            }
            _ => self.lookup(f, args, ctx, sp),
        }
    }

    /// `after(t)`, `held(c, t)`, `latch(set: a, reset: b)`, `prev(x[, init])`:
    /// the calls that keep state from step to step.
    fn temporal_call(&mut self, name: &str, args: &[ast::Arg], ctx: &Ctx, sp: Span) -> HExpr {
        match name {
            "after" => {
                if !self.arity(name, sp, "t", args.len() == 1) {
                    return unknown(sp);
                }
                let Some(m) = ctx.machine else {
                    self.err(
                        Diagnostic::error(Code::InvalidCall, "`after` outside a machine")
                            .label(sp, "time in which state?")
                            .help("`after(t)` counts time in the current state; outside machines use `held(c, t)`"),
                    );
                    return unknown(sp);
                };
                match self.steps(&args[0].expr, ctx, "after") {
                    Some((n, t)) => {
                        self.timer_lint(t, n, args[0].expr.span);
                        mk(HKind::After(m, n), Ty::Bool, sp)
                    }
                    None => unknown(sp),
                }
            }
            "held" => {
                if !self.arity(name, sp, "c, t", args.len() == 2) {
                    return unknown(sp);
                }
                let c = self.expr(&args[0].expr, &Ctx { guard: false, ..*ctx });
                if !matches!(c.ty, Ty::Bool | Ty::Unknown) {
                    self.type_err(
                        c.span,
                        "a bool",
                        c.ty,
                        "`held(c, t)` is true when condition c has been true for t",
                    );
                }
                let Some((n, t)) = self.steps(&args[1].expr, ctx, "held") else {
                    return unknown(sp);
                };
                self.timer_lint(t, n, args[1].expr.span);
                let id = HeldId(self.prog.helds.len() as u32);
                self.prog.helds.push(HeldInfo {
                    cond: c,
                    steps: n,
                    span: sp,
                    owner: ctx.machine,
                });
                self.with_node(Node::Held(id), |c| c.collect_reads_of_held(id));
                self.note_read(ctx, Node::Held(id), sp);
                mk(HKind::Held(id), Ty::Bool, sp)
            }
            "latch" => {
                let (mut set, mut reset) = (None, None);
                for (k, a) in args.iter().enumerate() {
                    match (a.label.as_ref().map(|l| l.name.as_str()), k) {
                        (Some("set"), _) | (None, 0) => set = Some(&a.expr),
                        (Some("reset"), _) | (None, 1) => reset = Some(&a.expr),
                        _ => {}
                    }
                }
                let (Some(se), Some(re)) = (set, reset) else {
                    self.arity(name, sp, "set: a, reset: b", false);
                    return unknown(sp);
                };
                if args.len() != 2 {
                    self.arity(name, sp, "set: a, reset: b", false);
                    return unknown(sp);
                }
                let c2 = Ctx { guard: false, ..*ctx };
                let hs = self.expr(se, &c2);
                let hr = self.expr(re, &c2);
                for h in [&hs, &hr] {
                    if !matches!(h.ty, Ty::Bool | Ty::Unknown) {
                        self.type_err(h.span, "a bool", h.ty, "latch(set: a, reset: b) takes two conditions");
                    }
                }
                let id = LatchId(self.prog.latches.len() as u32);
                self.prog.latches.push(LatchInfo {
                    set: hs,
                    reset: hr,
                    span: sp,
                });
                self.with_node(Node::Latch(id), |c| c.collect_reads_of_latch(id));
                self.note_read(ctx, Node::Latch(id), sp);
                mk(HKind::Latch(id), Ty::Bool, sp)
            }
            "prev" => {
                if !self.arity(name, sp, "x[, init]", args.len() == 1 || args.len() == 2) {
                    return unknown(sp);
                }
                // prev reads last step's value: no same-step dependency.
                let src = {
                    let saved = std::mem::take(&mut self.reads);
                    let prev_node = self.current_node.take();
                    let h = self.expr(&args[0].expr, &Ctx { guard: false, ..*ctx });
                    self.reads = saved;
                    self.current_node = prev_node;
                    h
                };
                if !matches!(
                    src.kind,
                    HKind::Input(_) | HKind::Signal(_) | HKind::Output(_) | HKind::Local(..) | HKind::Const(_)
                ) {
                    self.err(
                        Diagnostic::error(Code::InvalidCall, "`prev` takes a name")
                            .label(args[0].expr.span, "not an input, signal, output or local")
                            .help("declare a signal for the expression and take `prev` of it"),
                    );
                    return unknown(sp);
                }
                let init = if args.len() == 2 {
                    let h = self.expr(&args[1].expr, &Ctx { constant: true, ..*ctx });
                    self.same_ty(&src, &h, "`prev`'s value and its initial value");
                    const_eval(&h, &self.prog.params).unwrap_or(0.0)
                } else {
                    0.0
                };
                let ty = src.ty;
                let id = PrevId(self.prog.prevs.len() as u32);
                self.prog.prevs.push(PrevInfo {
                    source: src,
                    init,
                    span: sp,
                });
                mk(HKind::Prev(id), ty, sp)
            }
            _ => unknown(sp),
        }
    }

    /// `ok`, or an EMS013 saying how `name` is called.
    fn arity(&mut self, name: &str, sp: Span, want: &str, ok: bool) -> bool {
        if !ok {
            self.err(
                Diagnostic::error(Code::InvalidCall, format!("wrong arguments to `{name}`"))
                    .label(sp, format!("expected {want}"))
                    .help(format!("call it as `{name}({want})`")),
            );
        }
        ok
    }

    fn timer_lint(&mut self, t: f64, steps: u32, sp: Span) {
        if t > 0.0 && t.is_finite() {
            self.prog.timers_s.push(t);
        }
        let dt = self.opts.dt_s;
        if t > 0.0 && (t < dt || ((steps as f64) * dt - t).abs() > 1e-9 * t.max(1.0)) {
            self.timer_notes.push((sp, t, steps));
        }
    }

    fn lookup(&mut self, f: &ast::Ident, args: &[ast::Arg], ctx: &Ctx, sp: Span) -> HExpr {
        let Some(Sym::Table(t)) = self.globals.get(&f.name).copied() else {
            self.err(
                Diagnostic::error(Code::InvalidCall, format!("`{}` is not a function or table", f.name))
                    .label(f.span, "unknown function")
                    .help("built-ins: min, max, abs, clamp, prev, held, latch, after; or a declared table"),
            );
            return unknown(sp);
        };
        self.used.insert(f.name.clone());
        let n_axes = self.prog.tables[t.ix()].axes.len();
        if args.len() != n_axes {
            self.err(
                Diagnostic::error(
                    Code::InvalidCall,
                    format!("table `{}` has {n_axes} axes, called with {}", f.name, args.len()),
                )
                .label(sp, format!("expected {n_axes} arguments"))
                .help("pass one argument per axis, in declaration order"),
            );
            return unknown(sp);
        }
        let mut hs = Vec::new();
        for (k, a) in args.iter().enumerate() {
            let h = self.expr(&a.expr, ctx);
            let ax = &self.prog.tables[t.ix()].axes[k];
            let (ad, aname, au) = (ax.unit.dim, ax.name.clone(), ax.unit.text.clone());
            match h.ty {
                Ty::Unknown => {}
                Ty::Num(d) if d == ad => {}
                other => {
                    self.err(
                        Diagnostic::error(
                            Code::UnitMismatch,
                            format!(
                                "argument {} of `{}` is {}, axis `{aname}` is {}",
                                k + 1,
                                f.name,
                                other.describe(),
                                ad.describe()
                            ),
                        )
                        .label(a.expr.span, other.describe())
                        .help(format!("pass a value in {au}")),
                    );
                }
            }
            hs.push(h);
        }
        let ty = Ty::Num(self.prog.tables[t.ix()].out_unit.dim);
        mk(HKind::Lookup(t, hs), ty, sp)
    }

    fn with_node<R>(&mut self, n: Node, f: impl FnOnce(&mut Self) -> R) -> R {
        let saved = self.current_node.replace(n);
        let r = f(self);
        self.current_node = saved;
        r
    }

    // held/latch arguments were checked in the caller's context; record
    // their reads as the hidden node's own dependencies.
    fn collect_reads_of_held(&mut self, id: HeldId) {
        let e = self.prog.helds[id.ix()].cond.clone();
        self.reads_of(&e, Node::Held(id));
    }
    fn collect_reads_of_latch(&mut self, id: LatchId) {
        let l = self.prog.latches[id.ix()].clone();
        self.reads_of(&l.set, Node::Latch(id));
        self.reads_of(&l.reset, Node::Latch(id));
    }

    /// Same-step dependencies of an already-checked expression.
    pub(crate) fn reads_of(&mut self, e: &HExpr, from: Node) {
        let mut deps = Vec::new();
        e.walk(&mut |x| match &x.kind {
            HKind::Signal(s) => deps.push((Node::Signal(*s), x.span)),
            HKind::Held(h) => deps.push((Node::Held(*h), x.span)),
            HKind::Latch(l) => deps.push((Node::Latch(*l), x.span)),
            HKind::Local(m, _) | HKind::InState(m, _) => deps.push((Node::Machine(*m), x.span)),
            HKind::Output(o) => deps.push((Node::OutputDefault(*o), x.span)),
            _ => {}
        });
        for (mut n, sp) in deps {
            if let Node::OutputDefault(o) = n {
                if let Some(w) = self.output_writer(o) {
                    n = Node::Machine(w);
                }
            }
            if n != from {
                self.reads.entry(from).or_default().push((n, sp));
            }
        }
    }

    pub(crate) fn output_writer(&self, o: OutputId) -> Option<MachineId> {
        self.writer_of.get(&o).copied()
    }

    fn writes_output(&self, m: MachineId, o: OutputId) -> bool {
        self.output_writer(o) == Some(m)
    }

    pub(crate) fn signal_type(&mut self, i: SignalId) -> Ty {
        match self.signal_done[i.ix()] {
            Some(_) => self.prog.signals[i.ix()].ty,
            None => {
                self.check_signal(i);
                self.prog.signals[i.ix()].ty
            }
        }
    }

    fn check_signal(&mut self, i: SignalId) {
        self.signal_done[i.ix()] = Some(false);
        let d = self.signal_ast[i.ix()];
        let declared = d.ty.as_ref().map(|t| self.type_ref(t).0);
        if let Some(t) = declared {
            // Declared type known up front: lets cycles type-check.
            self.prog.signals[i.ix()].ty = t;
        }
        let h = self.with_node(Node::Signal(i), |c| {
            let ctx = Ctx::default();
            c.expr(&d.expr, &ctx)
        });
        if let Some(t) = declared {
            let probe = HExpr {
                kind: HKind::Const(0.0),
                ty: t,
                span: d.ty.as_ref().map(|x| x.span()).unwrap_or(d.span),
            };
            self.same_ty(&probe, &h, "the declared type and the value of the signal");
        }
        self.prog.signals[i.ix()].ty = declared.unwrap_or(h.ty);
        self.prog.signals[i.ix()].expr = h;
        self.signal_done[i.ix()] = Some(true);
    }

    pub(crate) fn check_signals(&mut self) {
        for i in 0..self.prog.signals.len() {
            if self.signal_done[i].is_none() {
                self.check_signal(SignalId(i as u32));
            }
        }
    }

    pub(crate) fn check_inputs(&mut self) {
        let ast = self.ast;
        let mut k = 0;
        for item in &ast.items {
            let ast::Item::Input(d) = item else { continue };
            for _ in &d.names {
                if let Some((lo, hi)) = &d.range {
                    let ctx = Ctx {
                        constant: true,
                        ..Ctx::default()
                    };
                    let (hl, hh) = (self.expr(lo, &ctx), self.expr(hh_or(hi), &ctx));
                    let probe = HExpr {
                        kind: HKind::Const(0.0),
                        ty: self.prog.inputs[k].ty,
                        span: d.ty.span(),
                    };
                    self.same_ty(&probe, &hl, "the input and its range");
                    self.same_ty(&probe, &hh, "the input and its range");
                    if let (Some(a), Some(b)) = (const_eval(&hl, &self.prog.params), const_eval(&hh, &self.prog.params))
                    {
                        if a > b {
                            self.err(
                                Diagnostic::error(Code::InvalidValue, "empty input range")
                                    .label(lo.span.join(hi.span), "the lower bound exceeds the upper bound")
                                    .help("write the range as `in [low, high]`"),
                            );
                        } else if !a.is_nan() && !b.is_nan() {
                            self.prog.inputs[k].range = Some((a, b));
                        }
                    }
                }
                k += 1;
            }
        }
    }

    pub(crate) fn check_outputs(&mut self) {
        for o in 0..self.prog.outputs.len() {
            let d = self.output_ast[o];
            let Some(def) = &d.default else { continue };
            let node = Node::OutputDefault(OutputId(o as u32));
            // A default is evaluated where the output is computed: inside the
            // writing machine, or as its own node when no machine writes it.
            let writer = self.output_writer(OutputId(o as u32));
            let h = match writer {
                Some(m) => {
                    let ctx = Ctx {
                        machine: Some(m),
                        ..Ctx::default()
                    };
                    self.expr(def, &ctx)
                }
                None => self.with_node(node, |c| c.expr(def, &Ctx::default())),
            };
            let probe = HExpr {
                kind: HKind::Const(0.0),
                ty: self.prog.outputs[o].ty,
                span: d.ty.span(),
            };
            self.same_ty(&probe, &h, "the output and its default");
            self.prog.outputs[o].default = Some(h);
        }
    }
}

fn hh_or(e: &Expr) -> &Expr {
    e
}
