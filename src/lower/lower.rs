//! HIR → IR: lay out the slot file, translate expressions, and expand each
//! machine into "transitions then equations" (S5) in schedule order.

use super::ir::*;
use crate::diag::Span;
use crate::sema::hir::{self, HExpr, HKind, Node, Program, Target, Ty};
use crate::syntax::ast::BinOp;

struct Layout {
    slots: Vec<SlotInfo>,
    inputs: Vec<Slot>,
    signals: Vec<Slot>,
    outputs: Vec<Slot>,
    locals: Vec<Vec<Slot>>,
    mems: Vec<Vec<Vec<Slot>>>,
    regs: Vec<Slot>,
    timers: Vec<Slot>,
    held_cnt: Vec<Slot>,
    held_val: Vec<Slot>,
    latches: Vec<Slot>,
    prevs: Vec<Slot>,
    first: Slot,
    /// Per param: its slot when it is tunable, else `None` (folded as a constant).
    params: Vec<Option<Slot>>,
}

impl Layout {
    fn add(&mut self, name: String, kind: SlotKind, init: f64) -> Slot {
        let s = Slot(self.slots.len() as u32);
        self.slots.push(SlotInfo { name, kind, init });
        s
    }
}

/// Initial value of a declared quantity's slot at reset: its default when it
/// is a constant, else 0.
fn init_of(e: Option<&HExpr>, p: &Program) -> f64 {
    e.and_then(|e| crate::sema::types::const_eval(e, &p.params))
        .unwrap_or(0.0)
}

/// Lower an analysed program to the flat IR: slots, the per-step body in
/// schedule order, and the bindings to tables, plant signals and actuators.
pub fn lower(p: &Program) -> Ir {
    lower_tunable(p, &[])
}

/// [`lower`] with the params `tunable[i]` kept as slots (`SlotKind::Param`,
/// named like the param) instead of constants.
pub fn lower_tunable(p: &Program, tunable: &[bool]) -> Ir {
    let l = layout(p, tunable);
    let body = step_body(p, &l);
    let tables = p
        .tables
        .iter()
        .map(|t| Table {
            name: t.name.clone(),
            axes: t.axes.iter().map(|a| a.points.clone()).collect(),
            data: t.data.clone(),
            extrapolate: t.extrapolate,
        })
        .collect();
    let inputs = p
        .inputs
        .iter()
        .enumerate()
        .map(|(i, x)| {
            let (lo, hi) = x.range.unwrap_or((f64::NEG_INFINITY, f64::INFINITY));
            let (lo, hi) = if x.ty == Ty::Bool { (0.0, 1.0) } else { (lo, hi) };
            InputBind {
                slot: l.inputs[i],
                signal: x.signal,
                lo,
                hi,
            }
        })
        .collect();
    let outputs = p
        .outputs
        .iter()
        .enumerate()
        .map(|(i, o)| OutputBind {
            slot: l.outputs[i],
            actuator: o.actuator,
            name: o.name.clone(),
            fallback: init_of(o.default.as_ref(), p),
        })
        .collect();
    let machines = p
        .machines
        .iter()
        .enumerate()
        .map(|(i, m)| {
            (
                m.name.clone(),
                l.regs[i],
                m.states.iter().map(|s| s.name.clone()).collect(),
            )
        })
        .collect();
    Ir {
        name: p.name.clone(),
        dt_s: p.dt_s,
        first: l.first,
        slots: l.slots,
        tables,
        inputs,
        outputs,
        body,
        machines,
    }
}

/// One slot per input, signal, output, machine local, mem, state register
/// and timer, and per `held`, `latch` and `prev`, with its initial value.
fn layout(p: &Program, tunable: &[bool]) -> Layout {
    let mut l = Layout {
        slots: Vec::new(),
        inputs: Vec::new(),
        signals: Vec::new(),
        outputs: Vec::new(),
        locals: Vec::new(),
        mems: Vec::new(),
        regs: Vec::new(),
        timers: Vec::new(),
        held_cnt: Vec::new(),
        held_val: Vec::new(),
        latches: Vec::new(),
        prevs: Vec::new(),
        first: Slot(0),
        params: Vec::new(),
    };
    for i in &p.inputs {
        let s = l.add(i.name.clone(), SlotKind::Input, 0.0);
        l.inputs.push(s);
    }
    for s in &p.signals {
        let x = l.add(s.name.clone(), SlotKind::Signal, 0.0);
        l.signals.push(x);
    }
    for o in &p.outputs {
        let x = l.add(o.name.clone(), SlotKind::Output, init_of(o.default.as_ref(), p));
        l.outputs.push(x);
    }
    for m in &p.machines {
        let locals = m
            .locals
            .iter()
            .map(|x| {
                l.add(
                    format!("{}.{}", m.name, x.name),
                    SlotKind::Local,
                    init_of(Some(&x.default), p),
                )
            })
            .collect();
        l.locals.push(locals);
        let mems = m
            .states
            .iter()
            .map(|st| {
                st.mems
                    .iter()
                    .map(|x| l.add(format!("{}.{}.{}", m.name, st.name, x.name), SlotKind::Mem, 0.0))
                    .collect()
            })
            .collect();
        l.mems.push(mems);
        let r = l.add(format!("{}.state", m.name), SlotKind::StateReg, m.initial.0 as f64);
        l.regs.push(r);
        let t = l.add(format!("{}.timer", m.name), SlotKind::Timer, 0.0);
        l.timers.push(t);
    }
    for (i, _) in p.helds.iter().enumerate() {
        let c = l.add(format!("held#{i}.count"), SlotKind::Held, 0.0);
        let v = l.add(format!("held#{i}"), SlotKind::Held, 0.0);
        l.held_cnt.push(c);
        l.held_val.push(v);
    }
    for (i, _) in p.latches.iter().enumerate() {
        let s = l.add(format!("latch#{i}"), SlotKind::Latch, 0.0);
        l.latches.push(s);
    }
    for (i, pr) in p.prevs.iter().enumerate() {
        let s = l.add(format!("prev#{i}"), SlotKind::Prev, pr.init);
        l.prevs.push(s);
    }
    l.first = l.add("first_step".into(), SlotKind::First, 1.0);
    for (i, q) in p.params.iter().enumerate() {
        let s = tunable
            .get(i)
            .copied()
            .unwrap_or(false)
            .then(|| l.add(q.name.clone(), SlotKind::Param, q.value));
        l.params.push(s);
    }
    l
}

/// The statements of one step: every schedule node in order, then the
/// `prev` updates and the end of the first step.
fn step_body(p: &Program, l: &Layout) -> Vec<Stmt> {
    let cx = Cx { p, l };
    let mut body = Vec::new();
    for node in &p.schedule {
        match *node {
            Node::Signal(s) => {
                let sig = &p.signals[s.ix()];
                body.push(Stmt::Assign {
                    dst: l.signals[s.ix()],
                    expr: cx.expr(&sig.expr),
                    span: sig.span,
                });
            }
            Node::Held(h) => {
                let info = &p.helds[h.ix()];
                let cnt = l.held_cnt[h.ix()];
                let n = info.steps as f64;
                // count := c ? min(count + 1, N) : 0 ;  held := count >= max(N, 1)
                let inc = Expr::Min(
                    Box::new(Expr::Binary(
                        BinOp::Add,
                        Box::new(Expr::Slot(cnt)),
                        Box::new(Expr::Const(1.0)),
                    )),
                    Box::new(Expr::Const(n.max(1.0))),
                );
                body.push(Stmt::Assign {
                    dst: cnt,
                    expr: Expr::Select(Box::new(cx.expr(&info.cond)), Box::new(inc), Box::new(Expr::Const(0.0))),
                    span: info.span,
                });
                body.push(Stmt::Assign {
                    dst: l.held_val[h.ix()],
                    expr: Expr::Binary(BinOp::Ge, Box::new(Expr::Slot(cnt)), Box::new(Expr::Const(n.max(1.0)))),
                    span: info.span,
                });
            }
            Node::Latch(k) => {
                let info = &p.latches[k.ix()];
                let s = l.latches[k.ix()];
                // reset wins; starts false
                let keep = Expr::Select(
                    Box::new(cx.expr(&info.set)),
                    Box::new(Expr::Const(1.0)),
                    Box::new(Expr::Slot(s)),
                );
                body.push(Stmt::Assign {
                    dst: s,
                    expr: Expr::Select(
                        Box::new(cx.expr(&info.reset)),
                        Box::new(Expr::Const(0.0)),
                        Box::new(keep),
                    ),
                    span: info.span,
                });
            }
            Node::OutputDefault(o) => {
                let out = &p.outputs[o.ix()];
                if let Some(d) = &out.default {
                    body.push(Stmt::Assign {
                        dst: l.outputs[o.ix()],
                        expr: cx.expr(d),
                        span: out.span,
                    });
                }
            }
            Node::Machine(m) => cx.machine(m, &mut body),
        }
    }
    for (i, pr) in p.prevs.iter().enumerate() {
        body.push(Stmt::Assign {
            dst: l.prevs[i],
            expr: cx.expr(&pr.source),
            span: pr.span,
        });
    }
    body.push(Stmt::Assign {
        dst: l.first,
        expr: Expr::Const(0.0),
        span: Span::default(),
    });
    body
}

struct Cx<'a> {
    p: &'a Program,
    l: &'a Layout,
}

/// Fold an operation whose operands are all constants, with the very
/// functions the VM uses, so folding is exact (S9).
fn fold(e: Expr) -> Expr {
    use crate::sema::ops;
    use crate::syntax::ast::UnOp;
    let c = |x: &Expr| if let Expr::Const(v) = x { Some(*v) } else { None };
    let v = match &e {
        Expr::Unary(UnOp::Neg, a) => c(a).map(|a| -a),
        Expr::Unary(UnOp::Not, a) => c(a).map(ops::not),
        Expr::Binary(op, a, b) => c(a).zip(c(b)).map(|(a, b)| ops::binary(*op, a, b)),
        Expr::Min(a, b) => c(a).zip(c(b)).map(|(a, b)| ops::min(a, b)),
        Expr::Max(a, b) => c(a).zip(c(b)).map(|(a, b)| ops::max(a, b)),
        Expr::Abs(a) => c(a).map(f64::abs),
        Expr::Select(k, a, b) => match c(k) {
            Some(k) if ops::truthy(k) => return *a.clone(),
            Some(_) => return *b.clone(),
            None => None,
        },
        _ => None,
    };
    match v {
        Some(v) => Expr::Const(v),
        None => e,
    }
}

impl Cx<'_> {
    fn expr(&self, e: &HExpr) -> Expr {
        fold(self.expr_raw(e))
    }

    fn expr_raw(&self, e: &HExpr) -> Expr {
        let b = |x: &HExpr| Box::new(self.expr(x));
        match &e.kind {
            HKind::Const(x) => Expr::Const(*x),
            HKind::Input(i) => Expr::Slot(self.l.inputs[i.ix()]),
            HKind::Param(i) => match self.l.params.get(i.ix()).copied().flatten() {
                Some(s) => Expr::Slot(s),
                None => Expr::Const(self.p.params[i.ix()].value),
            },
            HKind::Signal(i) => Expr::Slot(self.l.signals[i.ix()]),
            HKind::Output(i) => Expr::Slot(self.l.outputs[i.ix()]),
            HKind::Local(m, k) => Expr::Slot(self.l.locals[m.ix()][*k as usize]),
            HKind::Mem(m, s, k) => Expr::Slot(self.l.mems[m.ix()][s.ix()][*k as usize]),
            HKind::After(m, n) => Expr::Binary(
                BinOp::Ge,
                Box::new(Expr::Slot(self.l.timers[m.ix()])),
                Box::new(Expr::Const(*n as f64)),
            ),
            HKind::InState(m, s) => Expr::Binary(
                BinOp::Eq,
                Box::new(Expr::Slot(self.l.regs[m.ix()])),
                Box::new(Expr::Const(s.0 as f64)),
            ),
            HKind::Unary(op, a) => Expr::Unary(*op, b(a)),
            HKind::Binary(op, x, y) => Expr::Binary(*op, b(x), b(y)),
            HKind::If(c, x, y) => Expr::Select(b(c), b(x), b(y)),
            HKind::Min(x, y) => Expr::Min(b(x), b(y)),
            HKind::Max(x, y) => Expr::Max(b(x), b(y)),
            HKind::Abs(x) => Expr::Abs(b(x)),
            HKind::Lookup(t, args) => Expr::Lookup(t.0, args.iter().map(|a| self.expr(a)).collect()),
            HKind::Prev(i) => Expr::Slot(self.l.prevs[i.ix()]),
            HKind::Held(i) => Expr::Slot(self.l.held_val[i.ix()]),
            HKind::Latch(i) => Expr::Slot(self.l.latches[i.ix()]),
        }
    }

    /// Entering a state: mems take their initial values, then `entry` runs.
    fn enter(&self, m: usize, s: usize, out: &mut Vec<Stmt>) {
        let st = &self.p.machines[m].states[s];
        out.push(Stmt::SetState {
            reg: self.l.regs[m],
            timer: self.l.timers[m],
            state: s as u32,
            span: st.span,
        });
        for (k, mem) in st.mems.iter().enumerate() {
            out.push(Stmt::Assign {
                dst: self.l.mems[m][s][k],
                expr: self.expr(&mem.init),
                span: mem.span,
            });
        }
        for (k, e, sp) in &st.entry {
            out.push(Stmt::Assign {
                dst: self.l.mems[m][s][*k as usize],
                expr: self.expr(e),
                span: *sp,
            });
        }
    }

    fn machine(&self, m: hir::MachineId, body: &mut Vec<Stmt>) {
        let mi = &self.p.machines[m.ix()];
        let m = m.ix();
        // Transitions (S5 1-4); step 0 enters the initial state instead (S7).
        let mut first = Vec::new();
        self.enter(m, mi.initial.ix(), &mut first);
        let mut arms = Vec::new();
        for st in &mi.states {
            // Build the priority chain from the last transition backwards.
            let mut chain: Vec<Stmt> = Vec::new();
            for t in st.transitions.iter().rev() {
                let mut then = Vec::new();
                self.enter(m, t.target.ix(), &mut then);
                chain = vec![Stmt::If {
                    cond: self.expr(&t.guard),
                    then,
                    els: chain,
                    span: t.span,
                }];
            }
            arms.push(chain);
        }
        let mut later = vec![Stmt::Tick {
            timer: self.l.timers[m],
            span: mi.span,
        }];
        later.push(Stmt::Switch {
            reg: self.l.regs[m],
            arms,
            span: mi.span,
        });
        body.push(Stmt::If {
            cond: Expr::Slot(self.l.first),
            then: first,
            els: later,
            span: mi.span,
        });
        // Equations of the now-active state (S5 5): defaults, then the state's own.
        let mut arms = Vec::new();
        for st in &mi.states {
            let mut arm = Vec::new();
            for (k, loc) in mi.locals.iter().enumerate() {
                if !st.equations.iter().any(|e| e.target == Target::Local(k as u32)) {
                    arm.push(Stmt::Assign {
                        dst: self.l.locals[m][k],
                        expr: self.expr(&loc.default),
                        span: loc.span,
                    });
                }
            }
            for &o in &mi.outputs {
                if !st.equations.iter().any(|e| e.target == Target::Output(o)) {
                    if let Some(d) = &self.p.outputs[o.ix()].default {
                        arm.push(Stmt::Assign {
                            dst: self.l.outputs[o.ix()],
                            expr: self.expr(d),
                            span: self.p.outputs[o.ix()].span,
                        });
                    }
                }
            }
            for eq in &st.equations {
                let dst = match eq.target {
                    Target::Output(o) => self.l.outputs[o.ix()],
                    Target::Local(k) => self.l.locals[m][k as usize],
                };
                arm.push(Stmt::Assign {
                    dst,
                    expr: self.expr(&eq.expr),
                    span: eq.span,
                });
            }
            arms.push(arm);
        }
        body.push(Stmt::Switch {
            reg: self.l.regs[m],
            arms,
            span: mi.span,
        });
    }
}
