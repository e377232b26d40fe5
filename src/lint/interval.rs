//! Interval analysis of expressions over the declared input ranges, shared
//! by the lints that reason about values (EMS102–EMS105, EMS107).
//!
//! # What it computes
//!
//! [`Ranges::eval`] gives, for an expression and a *box* of variable
//! ranges, an [`Iv`]: a closed interval of the f64 values the expression can
//! take plus a flag saying whether it can be NaN. Booleans are the values
//! 0 and 1, so a condition's interval reads as three-valued logic: `[0, 0]`
//! never true, `[1, 1]` always true, `[0, 1]` unknown.
//!
//! # Why it is sound
//!
//! *Variables* are the inputs (clamped into their declared range at step
//! start, S2; `bool` inputs in [0, 1]; without a range (−∞, ∞)), the time a
//! machine has spent in its state (a whole number of steps ≥ 0) and
//! *opaque atoms*: everything whose value depends on the past or on another
//! node (`held`, `latch`, `prev`, `after`, `in(M.S)`, locals, mems,
//! outputs). An opaque atom ranges over its type ([0, 1] for bools, the
//! mode codes for modes, (−∞, ∞) plus NaN for numbers) independently of
//! every other atom, except that two occurrences that are structurally the
//! same expression (`held(c, 1 s)` written twice) are the same variable,
//! because they are computed from the same values in the same step. Params
//! are their bound SI value; a param without value (NaN) is unknown.
//! Signals are evaluated by substituting their expression (so correlations
//! between a signal and the input it reads are kept), with a guard against
//! depth and an evaluation budget; when either runs out the result is the
//! type's full range.
//!
//! The VM computes `a + b` as `fl(a + b)` (round to nearest). Rounding is
//! monotone, so `fl(a ∘ b)` is monotone in each argument wherever `a ∘ b`
//! is, and the extreme values over a box are taken at its corners:
//! computing the bounds with the same f64 operations gives exact bounds of
//! what the VM can compute, with no outward rounding needed. Division by an
//! interval containing zero, any NaN at a corner (∞ − ∞, 0 · ∞) and
//! extrapolating tables give the full range with NaN. Table lookups without
//! extrapolation are convex combinations of the data, widened by a relative
//! 1e-9 for the rounding of the interpolation.
//!
//! # Refinement
//!
//! [`Ranges::refine`] narrows a box to (a superset of) the points where a
//! condition has a given truth value: `x < e` lowers the upper bound of
//! the variable `x` to the upper bound of `e`, `a && b` refines by both,
//! `a || b` takes the hull of the two refinements, `!a` flips, `held(c, t)`
//! being true implies `c` is true in this step, a `latch` being true implies
//! its reset is false. Every narrowing keeps every point where the condition
//! holds (strict comparisons narrow to the closed bound), so "the refined box
//! is empty" or "the expression cannot be true on the refined box" proves
//! the condition is never true. Anything the refinement does not understand
//! leaves the box as it is, which is always sound.
//!
//! # Exact boxes
//!
//! [`Ranges::simple_conj`] is the exact counterpart for EMS104: a guard
//! that is a conjunction of comparisons of one variable with a constant
//! (open or closed), bool variables and `after(t)` is exactly a box, so two
//! such boxes intersecting means both guards really are true at a point.

use crate::sema::hir::*;
use crate::syntax::ast::{BinOp, UnOp};
use std::cell::{Cell, RefCell};

const INF: f64 = f64::INFINITY;
const NEG_INF: f64 = f64::NEG_INFINITY;

/// How deep signals may be substituted into each other.
const MAX_DEPTH: u32 = 48;
/// Expression nodes one query may visit before giving up (soundly).
const BUDGET: u32 = 200_000;

/// A closed interval `[lo, hi]` of f64 values (empty when `lo > hi`), and
/// whether NaN is possible. `lo` and `hi` are never NaN.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Iv {
    pub lo: f64,
    pub hi: f64,
    pub nan: bool,
}

impl Iv {
    /// Nothing is known.
    pub const TOP: Iv = Iv {
        lo: NEG_INF,
        hi: INF,
        nan: true,
    };
    /// No value at all (unreachable).
    pub const BOTTOM: Iv = Iv {
        lo: INF,
        hi: NEG_INF,
        nan: false,
    };
    pub const BOOL: Iv = Iv {
        lo: 0.0,
        hi: 1.0,
        nan: false,
    };
    pub const TRUE: Iv = Iv {
        lo: 1.0,
        hi: 1.0,
        nan: false,
    };
    pub const FALSE: Iv = Iv {
        lo: 0.0,
        hi: 0.0,
        nan: false,
    };
    /// A number that is never NaN but otherwise unknown.
    pub const REAL: Iv = Iv {
        lo: NEG_INF,
        hi: INF,
        nan: false,
    };

    /// `[lo, hi]`; a NaN bound gives [`Iv::TOP`].
    pub fn new(lo: f64, hi: f64) -> Iv {
        if lo.is_nan() || hi.is_nan() {
            return Iv::TOP;
        }
        if lo > hi {
            return Iv::BOTTOM;
        }
        Iv { lo, hi, nan: false }
    }

    pub fn point(x: f64) -> Iv {
        if x.is_nan() {
            Iv {
                nan: true,
                ..Iv::BOTTOM
            }
        } else {
            Iv {
                lo: x,
                hi: x,
                nan: false,
            }
        }
    }

    /// Is there a non-NaN value?
    pub fn has_num(&self) -> bool {
        self.lo <= self.hi
    }

    pub fn is_bottom(&self) -> bool {
        !self.has_num() && !self.nan
    }

    /// Finite at both ends and never NaN.
    pub fn is_bounded(&self) -> bool {
        self.has_num() && self.lo.is_finite() && self.hi.is_finite() && !self.nan
    }

    pub fn hull(self, o: Iv) -> Iv {
        Iv {
            lo: self.lo.min(o.lo),
            hi: self.hi.max(o.hi),
            nan: self.nan || o.nan,
        }
        .norm()
    }

    pub fn meet(self, o: Iv) -> Iv {
        Iv {
            lo: self.lo.max(o.lo),
            hi: self.hi.min(o.hi),
            nan: self.nan && o.nan,
        }
        .norm()
    }

    fn norm(self) -> Iv {
        if self.lo > self.hi {
            Iv {
                nan: self.nan,
                ..Iv::BOTTOM
            }
        } else {
            self
        }
    }

    /// Can the value be truthy (≠ 0; NaN is truthy)?
    pub fn can_truthy(&self) -> bool {
        self.nan || (self.has_num() && !(self.lo == 0.0 && self.hi == 0.0))
    }

    /// Can the value be 0?
    pub fn can_falsy(&self) -> bool {
        self.has_num() && self.lo <= 0.0 && self.hi >= 0.0
    }

    /// A boolean from what it can be.
    pub fn tri(can_true: bool, can_false: bool) -> Iv {
        match (can_true, can_false) {
            (true, true) => Iv::BOOL,
            (true, false) => Iv::TRUE,
            (false, true) => Iv::FALSE,
            (false, false) => Iv::BOTTOM,
        }
    }

    /// The range of values a type allows.
    pub fn of_type(ty: Ty) -> Iv {
        match ty {
            Ty::Bool => Iv::BOOL,
            Ty::Mode => Iv::new(0.0, (crate::hcu::Mode::ALL.len() - 1) as f64),
            Ty::Num(_) | Ty::Unknown => Iv::TOP,
        }
    }
}

/// `f` applied at the corners of the box `a × b`: exact bounds for any `f`
/// that is monotone in each argument (the rounded arithmetic operations).
fn corners(a: Iv, b: Iv, f: impl Fn(f64, f64) -> f64) -> Iv {
    if a.is_bottom() || b.is_bottom() {
        return Iv::BOTTOM;
    }
    let nan = a.nan || b.nan;
    if !a.has_num() || !b.has_num() {
        return Iv { nan, ..Iv::BOTTOM };
    }
    let c = [f(a.lo, b.lo), f(a.lo, b.hi), f(a.hi, b.lo), f(a.hi, b.hi)];
    if c.iter().any(|x| x.is_nan()) {
        return Iv::TOP;
    }
    let lo = c.iter().copied().fold(INF, f64::min);
    let hi = c.iter().copied().fold(NEG_INF, f64::max);
    Iv { lo, hi, nan }
}

pub fn add(a: Iv, b: Iv) -> Iv {
    corners(a, b, |x, y| x + y)
}

pub fn sub(a: Iv, b: Iv) -> Iv {
    corners(a, b, |x, y| x - y)
}

pub fn mul(a: Iv, b: Iv) -> Iv {
    corners(a, b, |x, y| x * y)
}

pub fn div(a: Iv, b: Iv) -> Iv {
    if b.has_num() && b.lo <= 0.0 && b.hi >= 0.0 {
        return Iv::TOP;
    }
    corners(a, b, |x, y| x / y)
}

pub fn neg(a: Iv) -> Iv {
    if !a.has_num() {
        return a;
    }
    Iv {
        lo: -a.hi,
        hi: -a.lo,
        nan: a.nan,
    }
}

pub fn abs(a: Iv) -> Iv {
    if !a.has_num() {
        return a;
    }
    if a.lo >= 0.0 {
        a
    } else if a.hi <= 0.0 {
        neg(a)
    } else {
        Iv {
            lo: 0.0,
            hi: (-a.lo).max(a.hi),
            nan: a.nan,
        }
    }
}

/// `f64::min` / `f64::max`: NaN operands are ignored.
fn min_max(a: Iv, b: Iv, is_min: bool) -> Iv {
    if a.is_bottom() || b.is_bottom() {
        return Iv::BOTTOM;
    }
    let mut r = Iv {
        nan: a.nan && b.nan,
        ..Iv::BOTTOM
    };
    if a.has_num() && b.has_num() {
        r = r.hull(if is_min {
            Iv {
                lo: a.lo.min(b.lo),
                hi: a.hi.min(b.hi),
                nan: false,
            }
        } else {
            Iv {
                lo: a.lo.max(b.lo),
                hi: a.hi.max(b.hi),
                nan: false,
            }
        });
    }
    if a.nan && b.has_num() {
        r = r.hull(Iv { nan: false, ..b });
    }
    if b.nan && a.has_num() {
        r = r.hull(Iv { nan: false, ..a });
    }
    r
}

pub fn min(a: Iv, b: Iv) -> Iv {
    min_max(a, b, true)
}

pub fn max(a: Iv, b: Iv) -> Iv {
    min_max(a, b, false)
}

/// A comparison as a three-valued boolean (NaN compares false, `!=` true).
pub fn cmp(op: BinOp, a: Iv, b: Iv) -> Iv {
    if a.is_bottom() || b.is_bottom() {
        return Iv::BOTTOM;
    }
    let nan = a.nan || b.nan;
    let both = a.has_num() && b.has_num();
    let meets = both && a.lo <= b.hi && b.lo <= a.hi;
    let same_point = both && a.lo == a.hi && b.lo == b.hi && a.lo == b.lo;
    let (t, f) = match op {
        BinOp::Lt => (both && a.lo < b.hi, nan || (both && a.hi >= b.lo)),
        BinOp::Le => (both && a.lo <= b.hi, nan || (both && a.hi > b.lo)),
        BinOp::Gt => (both && a.hi > b.lo, nan || (both && a.lo <= b.hi)),
        BinOp::Ge => (both && a.hi >= b.lo, nan || (both && a.lo < b.hi)),
        BinOp::Eq => (meets, nan || (both && !same_point)),
        BinOp::Ne => (nan || (both && !same_point), meets),
        _ => (true, true),
    };
    Iv::tri(t, f)
}

pub fn and(a: Iv, b: Iv) -> Iv {
    if a.is_bottom() || b.is_bottom() {
        return Iv::BOTTOM;
    }
    Iv::tri(a.can_truthy() && b.can_truthy(), a.can_falsy() || b.can_falsy())
}

pub fn or(a: Iv, b: Iv) -> Iv {
    if a.is_bottom() || b.is_bottom() {
        return Iv::BOTTOM;
    }
    Iv::tri(a.can_truthy() || b.can_truthy(), a.can_falsy() && b.can_falsy())
}

pub fn not(a: Iv) -> Iv {
    if a.is_bottom() {
        return Iv::BOTTOM;
    }
    Iv::tri(a.can_falsy(), a.can_truthy())
}

/// `if c then a else b`.
pub fn select(c: Iv, a: Iv, b: Iv) -> Iv {
    let mut r = Iv::BOTTOM;
    if c.can_truthy() {
        r = r.hull(a);
    }
    if c.can_falsy() {
        r = r.hull(b);
    }
    r
}

pub fn binary(op: BinOp, a: Iv, b: Iv) -> Iv {
    match op {
        BinOp::Add => add(a, b),
        BinOp::Sub => sub(a, b),
        BinOp::Mul => mul(a, b),
        BinOp::Div => div(a, b),
        BinOp::And => and(a, b),
        BinOp::Or => or(a, b),
        _ => cmp(op, a, b),
    }
}

/// The comparison that is true exactly when `op` is false (for non-NaN operands).
pub fn negate(op: BinOp) -> BinOp {
    match op {
        BinOp::Lt => BinOp::Ge,
        BinOp::Le => BinOp::Gt,
        BinOp::Gt => BinOp::Le,
        BinOp::Ge => BinOp::Lt,
        BinOp::Eq => BinOp::Ne,
        BinOp::Ne => BinOp::Eq,
        other => other,
    }
}

/// `a op b` ⇔ `b (flip op) a`.
pub fn flip(op: BinOp) -> BinOp {
    match op {
        BinOp::Lt => BinOp::Gt,
        BinOp::Le => BinOp::Ge,
        BinOp::Gt => BinOp::Lt,
        BinOp::Ge => BinOp::Le,
        other => other,
    }
}

/// A variable of a box.
#[derive(Clone, Copy, Debug)]
pub enum Var<'a> {
    Input(InputId),
    /// Whole steps machine `m` has spent in its current state.
    Timer(MachineId),
    /// An opaque leaf (`held`, `latch`, `prev`, `in`, local, mem, output).
    Atom(&'a HExpr),
}

/// Ranges of some variables; the others have their declared range.
#[derive(Clone, Debug, Default)]
pub struct Env<'a> {
    vars: Vec<(Var<'a>, Iv)>,
}

impl Env<'_> {
    pub fn is_base(&self) -> bool {
        self.vars.is_empty()
    }
}

/// Structural equality of two expressions, ignoring spans. Two equal
/// expressions have the same value in the same step.
pub fn same(p: &Program, a: &HExpr, b: &HExpr) -> bool {
    use HKind::*;
    match (&a.kind, &b.kind) {
        (Const(x), Const(y)) => x.to_bits() == y.to_bits(),
        (Input(x), Input(y)) => x == y,
        (Param(x), Param(y)) => x == y,
        (Signal(x), Signal(y)) => x == y,
        (Output(x), Output(y)) => x == y,
        (Local(m, k), Local(n, l)) => m == n && k == l,
        (Mem(m, s, k), Mem(n, t, l)) => m == n && s == t && k == l,
        (After(m, k), After(n, l)) => m == n && k == l,
        (InState(m, s), InState(n, t)) => m == n && s == t,
        (Unary(o, x), Unary(q, y)) => o == q && same(p, x, y),
        (Binary(o, x1, x2), Binary(q, y1, y2)) => o == q && same(p, x1, y1) && same(p, x2, y2),
        (If(c, x1, x2), If(d, y1, y2)) => same(p, c, d) && same(p, x1, y1) && same(p, x2, y2),
        (Min(x1, x2), Min(y1, y2)) | (Max(x1, x2), Max(y1, y2)) => same(p, x1, y1) && same(p, x2, y2),
        (Abs(x), Abs(y)) => same(p, x, y),
        (Lookup(t, xs), Lookup(u, ys)) => {
            t == u && xs.len() == ys.len() && xs.iter().zip(ys).all(|(x, y)| same(p, x, y))
        }
        (Prev(x), Prev(y)) => {
            x == y
                || match (p.prevs.get(x.ix()), p.prevs.get(y.ix())) {
                    (Some(a), Some(b)) => a.init.to_bits() == b.init.to_bits() && same(p, &a.source, &b.source),
                    _ => false,
                }
        }
        (Held(x), Held(y)) => {
            x == y
                || match (p.helds.get(x.ix()), p.helds.get(y.ix())) {
                    (Some(a), Some(b)) => a.steps == b.steps && same(p, &a.cond, &b.cond),
                    _ => false,
                }
        }
        (Latch(x), Latch(y)) => {
            x == y
                || match (p.latches.get(x.ix()), p.latches.get(y.ix())) {
                    (Some(a), Some(b)) => same(p, &a.set, &b.set) && same(p, &a.reset, &b.reset),
                    _ => false,
                }
        }
        _ => false,
    }
}

/// Does the expression read the past or time (`held`, `latch`, `after`),
/// directly or through the signals it reads?
pub fn uses_timing(p: &Program, e: &HExpr) -> bool {
    fn go(p: &Program, e: &HExpr, depth: u32) -> bool {
        let mut found = false;
        e.walk(&mut |x| match &x.kind {
            HKind::Held(_) | HKind::Latch(_) | HKind::After(..) => found = true,
            HKind::Signal(s) if depth < MAX_DEPTH && !found => {
                if let Some(si) = p.signals.get(s.ix()) {
                    found |= go(p, &si.expr, depth + 1);
                }
            }
            _ => {}
        });
        found
    }
    go(p, e, 0)
}

/// Is the expression a constant (literals and params with a value)?
pub fn const_value(p: &Program, e: &HExpr) -> Option<f64> {
    let has_var = {
        let mut v = false;
        e.walk(&mut |x| {
            if !matches!(
                x.kind,
                HKind::Const(_)
                    | HKind::Param(_)
                    | HKind::Unary(..)
                    | HKind::Binary(..)
                    | HKind::Min(..)
                    | HKind::Max(..)
                    | HKind::Abs(_)
                    | HKind::If(..)
            ) {
                v = true;
            }
        });
        v
    };
    if has_var {
        return None;
    }
    crate::sema::types::const_eval(e, &p.params).filter(|x| x.is_finite())
}

/// One side of an interval with its openness.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bound {
    pub lo: f64,
    pub lo_open: bool,
    pub hi: f64,
    pub hi_open: bool,
}

impl Bound {
    pub const ALL: Bound = Bound {
        lo: NEG_INF,
        lo_open: false,
        hi: INF,
        hi_open: false,
    };

    pub fn closed(lo: f64, hi: f64) -> Bound {
        Bound {
            lo,
            lo_open: false,
            hi,
            hi_open: false,
        }
    }

    pub fn meet(self, o: Bound) -> Bound {
        let (lo, lo_open) = if self.lo > o.lo {
            (self.lo, self.lo_open)
        } else if o.lo > self.lo {
            (o.lo, o.lo_open)
        } else {
            (self.lo, self.lo_open || o.lo_open)
        };
        let (hi, hi_open) = if self.hi < o.hi {
            (self.hi, self.hi_open)
        } else if o.hi < self.hi {
            (o.hi, o.hi_open)
        } else {
            (self.hi, self.hi_open || o.hi_open)
        };
        Bound {
            lo,
            lo_open,
            hi,
            hi_open,
        }
    }

    /// No f64 satisfies the bounds.
    pub fn is_empty(&self) -> bool {
        if self.lo.is_nan() || self.hi.is_nan() || self.lo > self.hi {
            return true;
        }
        match (self.lo_open, self.hi_open) {
            (false, false) => false,
            (true, false) | (false, true) => self.lo >= self.hi,
            (true, true) => self.lo >= self.hi || self.lo.next_up() >= self.hi,
        }
    }

    /// A value inside (the bounds must not be empty).
    pub fn witness(&self) -> f64 {
        let (lo_ok, hi_ok) = (self.lo.is_finite(), self.hi.is_finite());
        if lo_ok && !self.lo_open {
            self.lo
        } else if hi_ok && !self.hi_open {
            self.hi
        } else if lo_ok && hi_ok {
            let m = self.lo + (self.hi - self.lo) / 2.0;
            if m > self.lo && m < self.hi {
                m
            } else {
                self.lo.next_up()
            }
        } else if lo_ok {
            self.lo + self.lo.abs().max(1.0)
        } else if hi_ok {
            self.hi - self.hi.abs().max(1.0)
        } else {
            0.0
        }
    }
}

/// A guard that is exactly a conjunction of bounds on variables.
#[derive(Clone, Debug, Default)]
pub struct Conj<'a> {
    pub terms: Vec<(Var<'a>, Bound)>,
}

/// What a signal's value depends on (through the signals it reads).
#[derive(Clone, Debug, Default)]
struct Deps {
    /// Inputs, sorted.
    inputs: Vec<u32>,
    /// Timers or opaque atoms.
    opaque: bool,
}

fn signal_deps(p: &Program) -> Vec<Deps> {
    fn go(p: &Program, s: usize, memo: &mut Vec<Option<Deps>>, busy: &mut Vec<bool>) -> Deps {
        if let Some(d) = &memo[s] {
            return d.clone();
        }
        if busy[s] {
            return Deps {
                inputs: Vec::new(),
                opaque: true,
            };
        }
        busy[s] = true;
        let mut d = Deps::default();
        let mut sigs = Vec::new();
        p.signals[s].expr.walk(&mut |x| match &x.kind {
            HKind::Input(i) => d.inputs.push(i.0),
            HKind::Signal(t) if t.ix() < p.signals.len() => sigs.push(t.ix()),
            HKind::Signal(_)
            | HKind::After(..)
            | HKind::Local(..)
            | HKind::Mem(..)
            | HKind::Output(_)
            | HKind::InState(..)
            | HKind::Held(_)
            | HKind::Latch(_)
            | HKind::Prev(_) => d.opaque = true,
            _ => {}
        });
        for t in sigs {
            let e = go(p, t, memo, busy);
            d.inputs.extend(e.inputs);
            d.opaque |= e.opaque;
        }
        d.inputs.sort_unstable();
        d.inputs.dedup();
        busy[s] = false;
        memo[s] = Some(d.clone());
        d
    }
    let n = p.signals.len();
    let (mut memo, mut busy) = (vec![None; n], vec![false; n]);
    (0..n).map(|s| go(p, s, &mut memo, &mut busy)).collect()
}

/// The interval analysis of one program.
pub struct Ranges<'a> {
    p: &'a Program,
    /// Signal ranges in the base box (computed on first use).
    sig_cache: RefCell<Vec<Option<Iv>>>,
    sig_busy: RefCell<Vec<bool>>,
    sig_deps: Vec<Deps>,
    budget: Cell<u32>,
}

impl<'a> Ranges<'a> {
    pub fn new(p: &'a Program) -> Self {
        let n = p.signals.len();
        Ranges {
            p,
            sig_cache: RefCell::new(vec![None; n]),
            sig_busy: RefCell::new(vec![false; n]),
            sig_deps: signal_deps(p),
            budget: Cell::new(BUDGET),
        }
    }

    /// Does `env` narrow anything signal `s` depends on?
    fn touches(&self, s: SignalId, env: &Env<'a>) -> bool {
        let Some(d) = self.sig_deps.get(s.ix()) else {
            return true;
        };
        env.vars.iter().any(|(v, _)| match v {
            Var::Input(i) => d.inputs.binary_search(&i.0).is_ok(),
            Var::Timer(_) | Var::Atom(_) => d.opaque,
        })
    }

    pub fn program(&self) -> &'a Program {
        self.p
    }

    fn tick(&self) -> bool {
        let b = self.budget.get();
        if b == 0 {
            return false;
        }
        self.budget.set(b - 1);
        true
    }

    fn fresh(&self) {
        self.budget.set(BUDGET);
    }

    /// The declared range of an input (S2), as the VM clamps it.
    pub fn input_range(&self, i: InputId) -> Iv {
        let Some(x) = self.p.inputs.get(i.ix()) else {
            return Iv::TOP;
        };
        if x.ty == Ty::Bool {
            return Iv::BOOL;
        }
        match x.range {
            Some((lo, hi)) => Iv::new(lo, hi),
            // Unclamped: any value, but a NaN sample is replaced by 0.
            None => Iv::REAL,
        }
    }

    fn base(&self, v: &Var<'a>) -> Iv {
        match v {
            Var::Input(i) => self.input_range(*i),
            Var::Timer(_) => Iv::new(0.0, INF),
            Var::Atom(e) => Iv::of_type(e.ty),
        }
    }

    pub fn same_var(&self, a: &Var<'a>, b: &Var<'a>) -> bool {
        match (a, b) {
            (Var::Input(x), Var::Input(y)) => x == y,
            (Var::Timer(x), Var::Timer(y)) => x == y,
            (Var::Atom(x), Var::Atom(y)) => std::ptr::eq(*x, *y) || same(self.p, x, y),
            _ => false,
        }
    }

    pub fn get(&self, env: &Env<'a>, v: &Var<'a>) -> Iv {
        for (w, iv) in &env.vars {
            if self.same_var(v, w) {
                return *iv;
            }
        }
        self.base(v)
    }

    /// Narrow `v` to `iv`; `None` when nothing is left.
    fn narrow(&self, mut env: Env<'a>, v: Var<'a>, iv: Iv) -> Option<Env<'a>> {
        let cur = self.get(&env, &v);
        let new = cur.meet(iv);
        if new.is_bottom() {
            return None;
        }
        if new != cur {
            match env.vars.iter_mut().find(|(w, _)| self.same_var(&v, w)) {
                Some(slot) => slot.1 = new,
                None => env.vars.push((v, new)),
            }
        }
        Some(env)
    }

    /// The box hull of two refinements.
    fn join(&self, a: Option<Env<'a>>, b: Option<Env<'a>>) -> Option<Env<'a>> {
        match (a, b) {
            (None, x) | (x, None) => x,
            (Some(a), Some(b)) => {
                let mut out = Env::default();
                for (v, _) in a.vars.iter().chain(b.vars.iter()) {
                    if out.vars.iter().any(|(w, _)| self.same_var(v, w)) {
                        continue;
                    }
                    let h = self.get(&a, v).hull(self.get(&b, v));
                    if h != self.base(v) {
                        out.vars.push((*v, h));
                    }
                }
                Some(out)
            }
        }
    }

    /// The variable an expression is, if it is one (through alias signals).
    pub fn var_of(&self, e: &'a HExpr) -> Option<Var<'a>> {
        self.var_of_d(e, 0)
    }

    fn var_of_d(&self, e: &'a HExpr, depth: u32) -> Option<Var<'a>> {
        match &e.kind {
            HKind::Input(i) => Some(Var::Input(*i)),
            HKind::Local(..)
            | HKind::Mem(..)
            | HKind::Output(_)
            | HKind::InState(..)
            | HKind::Held(_)
            | HKind::Latch(_)
            | HKind::Prev(_) => Some(Var::Atom(e)),
            HKind::Signal(s) if depth < MAX_DEPTH => self
                .p
                .signals
                .get(s.ix())
                .and_then(|si| self.var_of_d(&si.expr, depth + 1)),
            _ => None,
        }
    }

    /// Values `e` can take when the variables range over `env`.
    pub fn eval(&self, e: &'a HExpr, env: &Env<'a>) -> Iv {
        self.fresh();
        self.ev(e, env, 0)
    }

    /// A superset of the points of `env` where `e` is truthy (`want`) or
    /// false (`!want`); `None` when there is none.
    pub fn refine(&self, e: &'a HExpr, want: bool, env: Env<'a>) -> Option<Env<'a>> {
        self.fresh();
        let env = self.rf(e, want, env, 0)?;
        // A second pass uses what later conjuncts learned for earlier ones.
        self.rf(e, want, env, 0)
    }

    /// Can `e` be truthy (`want`) or false (`!want`) somewhere in `env`?
    pub fn can_be(&self, e: &'a HExpr, want: bool, env: &Env<'a>) -> bool {
        match self.refine(e, want, env.clone()) {
            None => false,
            Some(r) => {
                let iv = self.eval(e, &r);
                if want {
                    iv.can_truthy()
                } else {
                    iv.can_falsy()
                }
            }
        }
    }

    /// The declared range of every input (the base box).
    pub fn base_env(&self) -> Env<'a> {
        Env::default()
    }

    /// Range of a table's values (without extrapolation: within its data).
    pub fn table_range(&self, t: TableId) -> Iv {
        let Some(t) = self.p.tables.get(t.ix()) else {
            return Iv::TOP;
        };
        if t.extrapolate || t.data.is_empty() || t.data.iter().any(|x| !x.is_finite() || x.abs() > 1e300) {
            return Iv::TOP;
        }
        let lo = t.data.iter().copied().fold(INF, f64::min);
        let hi = t.data.iter().copied().fold(NEG_INF, f64::max);
        let eps = 1e-9 * lo.abs().max(hi.abs()) + f64::MIN_POSITIVE;
        let mut r = Iv::new(lo - eps, hi + eps);
        let want: usize = t.axes.iter().map(|a| a.points.len()).product();
        if t.data.len() < want {
            r = r.hull(Iv::point(0.0));
        }
        r
    }

    fn signal(&self, s: SignalId, env: &Env<'a>, depth: u32) -> Iv {
        let Some(si) = self.p.signals.get(s.ix()) else {
            return Iv::TOP;
        };
        if depth >= MAX_DEPTH || self.sig_busy.borrow().get(s.ix()).copied().unwrap_or(true) {
            return Iv::of_type(si.ty);
        }
        // Where the box does not narrow what the signal reads, its range is
        // the one in the base box.
        let base = !self.touches(s, env);
        if base {
            if let Some(iv) = self.sig_cache.borrow()[s.ix()] {
                return iv;
            }
        }
        self.sig_busy.borrow_mut()[s.ix()] = true;
        let empty = Env::default();
        let iv = self.ev(&si.expr, if base { &empty } else { env }, depth + 1);
        // Bools are 0 or 1 and modes their codes, whatever the analysis lost.
        let iv = if matches!(si.ty, Ty::Bool | Ty::Mode) {
            iv.meet(Iv::of_type(si.ty))
        } else {
            iv
        };
        self.sig_busy.borrow_mut()[s.ix()] = false;
        if base && self.budget.get() > 0 {
            self.sig_cache.borrow_mut()[s.ix()] = Some(iv);
        }
        iv
    }

    fn ev(&self, e: &'a HExpr, env: &Env<'a>, depth: u32) -> Iv {
        if !self.tick() {
            return Iv::of_type(e.ty);
        }
        match &e.kind {
            HKind::Const(x) => Iv::point(*x),
            HKind::Input(i) => self.get(env, &Var::Input(*i)),
            HKind::Param(p) => match self.p.params.get(p.ix()) {
                Some(pi) if !pi.value.is_nan() => Iv::point(pi.value),
                _ => Iv::TOP,
            },
            HKind::Signal(s) => self.signal(*s, env, depth),
            HKind::After(m, n) => {
                let t = self.get(env, &Var::Timer(*m));
                let n = *n as f64;
                Iv::tri(t.hi >= n, t.lo < n)
            }
            HKind::Local(..)
            | HKind::Mem(..)
            | HKind::Output(_)
            | HKind::InState(..)
            | HKind::Held(_)
            | HKind::Latch(_)
            | HKind::Prev(_) => self.get(env, &Var::Atom(e)),
            HKind::Unary(UnOp::Neg, a) => neg(self.ev(a, env, depth)),
            HKind::Unary(UnOp::Not, a) => not(self.ev(a, env, depth)),
            HKind::Binary(op, a, b) => binary(*op, self.ev(a, env, depth), self.ev(b, env, depth)),
            HKind::If(c, a, b) => {
                let ic = self.ev(c, env, depth);
                let mut r = Iv::BOTTOM;
                if ic.can_truthy() {
                    if let Some(e2) = self.rf(c, true, env.clone(), depth) {
                        r = r.hull(self.ev(a, &e2, depth));
                    }
                }
                if ic.can_falsy() {
                    if let Some(e2) = self.rf(c, false, env.clone(), depth) {
                        r = r.hull(self.ev(b, &e2, depth));
                    }
                }
                r
            }
            HKind::Min(a, b) => min(self.ev(a, env, depth), self.ev(b, env, depth)),
            HKind::Max(a, b) => max(self.ev(a, env, depth), self.ev(b, env, depth)),
            HKind::Abs(a) => abs(self.ev(a, env, depth)),
            HKind::Lookup(t, _) => self.table_range(*t),
        }
    }

    /// Keep `env` if `e` can have the wanted truth value in it.
    fn leaf(&self, e: &'a HExpr, want: bool, env: Env<'a>, depth: u32) -> Option<Env<'a>> {
        let iv = self.ev(e, &env, depth);
        let ok = if want { iv.can_truthy() } else { iv.can_falsy() };
        ok.then_some(env)
    }

    fn rf(&self, e: &'a HExpr, want: bool, env: Env<'a>, depth: u32) -> Option<Env<'a>> {
        if !self.tick() {
            return Some(env);
        }
        match &e.kind {
            HKind::Binary(BinOp::And, a, b) if want => {
                let env = self.rf(a, true, env, depth)?;
                self.rf(b, true, env, depth)
            }
            HKind::Binary(BinOp::Or, a, b) if !want => {
                let env = self.rf(a, false, env, depth)?;
                self.rf(b, false, env, depth)
            }
            HKind::Binary(BinOp::And, a, b) | HKind::Binary(BinOp::Or, a, b) => {
                let x = self.rf(a, want, env.clone(), depth);
                let y = self.rf(b, want, env, depth);
                self.join(x, y)
            }
            HKind::Unary(UnOp::Not, a) => self.rf(a, !want, env, depth),
            HKind::Signal(s) => match self.p.signals.get(s.ix()) {
                Some(si) if depth < MAX_DEPTH && !self.sig_busy.borrow().get(s.ix()).copied().unwrap_or(true) => {
                    self.sig_busy.borrow_mut()[s.ix()] = true;
                    let r = self.rf(&si.expr, want, env, depth + 1);
                    self.sig_busy.borrow_mut()[s.ix()] = false;
                    r
                }
                _ => self.leaf(e, want, env, depth),
            },
            HKind::If(c, a, b) => {
                let t = self
                    .rf(c, true, env.clone(), depth)
                    .and_then(|x| self.rf(a, want, x, depth));
                let f = self.rf(c, false, env, depth).and_then(|x| self.rf(b, want, x, depth));
                self.join(t, f)
            }
            HKind::Binary(op, a, b) if op.is_comparison() => self.rf_cmp(*op, a, b, want, env, depth),
            HKind::After(m, n) => {
                let n = *n as f64;
                // The timer counts whole steps: `timer < n` is `timer <= n - 1`.
                let iv = if want {
                    Iv::new(n, INF)
                } else {
                    Iv::new(NEG_INF, n - 1.0)
                };
                self.narrow(env, Var::Timer(*m), iv)
            }
            HKind::Held(h) if e.ty == Ty::Bool => {
                let env = self.narrow(env, Var::Atom(e), if want { Iv::TRUE } else { Iv::FALSE })?;
                match self.p.helds.get(h.ix()) {
                    // held ⇒ the condition is true in this step.
                    Some(hi) if want => self.rf(&hi.cond, true, env, depth),
                    _ => Some(env),
                }
            }
            HKind::Latch(l) if e.ty == Ty::Bool => {
                let env = self.narrow(env, Var::Atom(e), if want { Iv::TRUE } else { Iv::FALSE })?;
                match self.p.latches.get(l.ix()) {
                    // reset wins: a set latch was not reset in this step.
                    Some(li) if want => self.rf(&li.reset, false, env, depth),
                    _ => Some(env),
                }
            }
            _ => {
                if e.ty == Ty::Bool {
                    if let Some(v) = self.var_of_d(e, depth) {
                        if matches!(v, Var::Input(_) | Var::Atom(_)) {
                            return self.narrow(env, v, if want { Iv::TRUE } else { Iv::FALSE });
                        }
                    }
                }
                self.leaf(e, want, env, depth)
            }
        }
    }

    fn rf_cmp(&self, op: BinOp, a: &'a HExpr, b: &'a HExpr, want: bool, env: Env<'a>, depth: u32) -> Option<Env<'a>> {
        let ia = self.ev(a, &env, depth);
        let ib = self.ev(b, &env, depth);
        let r = cmp(op, ia, ib);
        if !(if want { r.can_truthy() } else { r.can_falsy() }) {
            return None;
        }
        // The comparison that holds at the wanted points (NaN makes every
        // ordered comparison false, so a negation says nothing then).
        let holds = if want {
            Some(op)
        } else if ia.nan || ib.nan {
            None
        } else {
            Some(negate(op))
        };
        let (na, nb) = match holds {
            Some(BinOp::Lt) | Some(BinOp::Le) => (Iv::new(NEG_INF, ib.hi), Iv::new(ia.lo, INF)),
            Some(BinOp::Gt) | Some(BinOp::Ge) => (Iv::new(ib.lo, INF), Iv::new(NEG_INF, ia.hi)),
            Some(BinOp::Eq) => (Iv { nan: false, ..ib }, Iv { nan: false, ..ia }),
            _ => return Some(env),
        };
        let mut env = env;
        if let Some(v) = self.var_of_d(a, depth) {
            env = self.narrow(env, v, na)?;
        }
        if let Some(v) = self.var_of_d(b, depth) {
            env = self.narrow(env, v, nb)?;
        }
        Some(env)
    }

    /// The domain of a variable for exact reasoning (guard context: the
    /// timer has ticked at least once when transitions are tested).
    fn exact_domain(&self, v: &Var<'a>) -> Bound {
        match v {
            Var::Input(i) => {
                let iv = self.input_range(*i);
                Bound::closed(iv.lo, iv.hi)
            }
            Var::Timer(_) => Bound::closed(1.0, INF),
            Var::Atom(_) => Bound::closed(0.0, 1.0),
        }
    }

    /// A guard that is exactly a conjunction of bounds on independent
    /// variables: comparisons of a numeric input with a constant, `bool`
    /// inputs, `after(t)` and `held(c, t)` of such a `c`, and their
    /// negations (for single atoms). `None` when the guard is anything else.
    pub fn simple_conj(&self, e: &'a HExpr) -> Option<Conj<'a>> {
        let mut c = Conj::default();
        self.sc(e, true, &mut c, 0)?;
        for (v, b) in &mut c.terms {
            *b = b.meet(self.exact_domain(v));
        }
        Some(c)
    }

    fn add_term(&self, c: &mut Conj<'a>, v: Var<'a>, b: Bound) {
        match c.terms.iter_mut().find(|(w, _)| self.same_var(&v, w)) {
            Some(slot) => slot.1 = slot.1.meet(b),
            None => c.terms.push((v, b)),
        }
    }

    fn sc(&self, e: &'a HExpr, want: bool, c: &mut Conj<'a>, depth: u32) -> Option<()> {
        if depth > MAX_DEPTH {
            return None;
        }
        match &e.kind {
            HKind::Const(x) if e.ty == Ty::Bool => ((*x != 0.0) == want).then_some(()),
            HKind::Binary(BinOp::And, a, b) if want => {
                self.sc(a, true, c, depth)?;
                self.sc(b, true, c, depth)
            }
            HKind::Unary(UnOp::Not, a) => self.sc(a, !want, c, depth),
            HKind::Signal(s) => self.sc(&self.p.signals.get(s.ix())?.expr, want, c, depth + 1),
            HKind::Input(i) if e.ty == Ty::Bool => {
                let v = if want { 1.0 } else { 0.0 };
                self.add_term(c, Var::Input(*i), Bound::closed(v, v));
                Some(())
            }
            HKind::After(m, n) => {
                let n = *n as f64;
                let b = if want {
                    Bound { lo: n, ..Bound::ALL }
                } else {
                    Bound {
                        hi: n,
                        hi_open: true,
                        ..Bound::ALL
                    }
                };
                self.add_term(c, Var::Timer(*m), b);
                Some(())
            }
            HKind::Held(h) if want => {
                self.add_term(c, Var::Atom(e), Bound::closed(1.0, 1.0));
                self.sc(&self.p.helds.get(h.ix())?.cond, true, c, depth + 1)
            }
            HKind::Binary(op, a, b)
                if matches!(op, BinOp::Lt | BinOp::Le | BinOp::Gt | BinOp::Ge | BinOp::Eq)
                    || (*op == BinOp::Ne && !want) =>
            {
                let op = if want { *op } else { negate(*op) };
                let (var, op, k) = match (self.numeric_input(a, depth), self.numeric_input(b, depth)) {
                    (Some(v), None) => (v, op, const_value(self.p, b)?),
                    (None, Some(v)) => (v, flip(op), const_value(self.p, a)?),
                    _ => return None,
                };
                let bound = match op {
                    BinOp::Lt => Bound {
                        hi: k,
                        hi_open: true,
                        ..Bound::ALL
                    },
                    BinOp::Le => Bound { hi: k, ..Bound::ALL },
                    BinOp::Gt => Bound {
                        lo: k,
                        lo_open: true,
                        ..Bound::ALL
                    },
                    BinOp::Ge => Bound { lo: k, ..Bound::ALL },
                    BinOp::Eq => Bound::closed(k, k),
                    _ => return None,
                };
                self.add_term(c, var, bound);
                Some(())
            }
            _ => None,
        }
    }

    /// A numeric input, possibly behind alias signals.
    fn numeric_input(&self, e: &'a HExpr, depth: u32) -> Option<Var<'a>> {
        match self.var_of_d(e, depth)? {
            Var::Input(i) if matches!(self.p.inputs.get(i.ix())?.ty, Ty::Num(_)) => Some(Var::Input(i)),
            _ => None,
        }
    }
}

/// Do two exact boxes intersect? Returns a witness per variable.
pub fn intersect<'a>(r: &Ranges<'a>, a: &Conj<'a>, b: &Conj<'a>) -> Option<Vec<(Var<'a>, f64)>> {
    let mut terms = a.terms.clone();
    for (v, bd) in &b.terms {
        match terms.iter_mut().find(|(w, _)| r.same_var(v, w)) {
            Some(slot) => slot.1 = slot.1.meet(*bd),
            None => terms.push((*v, *bd)),
        }
    }
    if terms.iter().any(|(_, b)| b.is_empty()) {
        return None;
    }
    Some(terms.iter().map(|(v, b)| (*v, b.witness())).collect())
}
