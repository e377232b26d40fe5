//! EMS105 chattering-risk: a threshold pair without hysteresis, `held` or `latch`.

use crate::diag::Code;
use crate::diag::Diagnostic;
use crate::lint::interval::{const_value, flip, negate, same, uses_timing};
use crate::lint::LintCtx;
use crate::sema::hir::{HExpr, HKind, Program};
use crate::syntax::ast::{BinOp, UnOp};

pub const DOC: &str = r##"## What it does
Flags a pair of states `A`, `B` where `A -> B` fires on `x > k` (or `>=`)
and `B -> A` on `x <= k'` (or `<`) with `k' >= k`: there is no deadband
between the thresholds (and mirrored, `x < k` / `x >= k'` with `k' <= k`).
Each guard must be that single comparison (through signals and `!`), and
neither may use `held`, `latch` or `after`. Also flags a
`latch(set: …, reset: …)` whose set and reset compare the same quantity in
opposite directions without a deadband, because such a latch simply follows
the comparison; for a latch this also holds when the threshold is not a
constant but the same expression on both sides (a table lookup, a signal or
a param: `set: soc < soc_min(v_veh), reset: soc >= soc_min(v_veh)`).

## Why is this bad?
A measured signal is noisy. Right at the threshold the machine switches
every step (engine start/stop, clutch open/close, derate on/off), which wears
actuators and makes the traces unreadable. A deadband (hysteresis) or a
debounce with `held(c, t)` keeps the state until the signal has clearly moved.

## Example
```ems
strategy doc_example;
input t_batt : degC in [-30 degC, 70 degC];
input trq_whl_req : Nm in [-3000 Nm, 3000 Nm];
output p2_trq : Nm = trq_whl_req / 10;

machine Derate initial Normal {
  state Normal { on t_batt > 50 degC -> Hot; }
  state Hot    { p2_trq = trq_whl_req / 20;  on t_batt <= 50 degC -> Normal; }
}
```

## Use instead
```ems
strategy doc_example;
input t_batt : degC in [-30 degC, 70 degC];
input trq_whl_req : Nm in [-3000 Nm, 3000 Nm];
output p2_trq : Nm = trq_whl_req / 10;

machine Derate initial Normal {
  state Normal { on t_batt > 50 degC -> Hot; }
  state Hot    { p2_trq = trq_whl_req / 20;  on t_batt < 45 degC -> Normal; }   // 5 degC deadband
}
```
"##;

/// A guard that is one comparison `q op k` of a quantity with a constant
/// (through signals and negations): (q, op with q on the left, k, the constant).
pub fn threshold<'a>(
    p: &'a Program,
    e: &'a HExpr,
    neg: bool,
    depth: u32,
) -> Option<(&'a HExpr, BinOp, f64, &'a HExpr)> {
    if depth > 32 {
        return None;
    }
    match &e.kind {
        HKind::Signal(s) => threshold(p, &p.signals.get(s.ix())?.expr, neg, depth + 1),
        HKind::Unary(UnOp::Not, a) => threshold(p, a, !neg, depth),
        HKind::Binary(op @ (BinOp::Lt | BinOp::Le | BinOp::Gt | BinOp::Ge), a, b) => {
            let op = if neg { negate(*op) } else { *op };
            match (const_value(p, a), const_value(p, b)) {
                (None, Some(k)) => Some((a, op, k, b)),
                (Some(k), None) => Some((b, flip(op), k, a)),
                _ => None,
            }
        }
        _ => None,
    }
}

fn rising(op: BinOp) -> bool {
    matches!(op, BinOp::Gt | BinOp::Ge)
}

/// `up` switches on `q op1 k1`, `down` back on `q op2 k2`: no deadband?
fn no_deadband(op1: BinOp, k1: f64, op2: BinOp, k2: f64) -> bool {
    if rising(op1) == rising(op2) {
        return false;
    }
    if rising(op1) {
        k2 >= k1
    } else {
        k2 <= k1
    }
}

/// Two untimed guards that switch one way and back on one threshold of the
/// same quantity with no deadband: (the quantity, the first and the second
/// constant).
fn one_threshold<'a>(p: &'a Program, up: &'a HExpr, down: &'a HExpr) -> Option<(&'a HExpr, &'a HExpr, &'a HExpr)> {
    if uses_timing(p, up) || uses_timing(p, down) {
        return None;
    }
    let (q1, op1, k1, c1) = threshold(p, up, false, 0)?;
    let (q2, op2, k2, c2) = threshold(p, down, false, 0)?;
    (same(p, q1, q2) && no_deadband(op1, k1, op2, k2)).then_some((q1, c1, c2))
}

/// A guard that is one comparison `a op b` (through signals and negations)
/// with neither side constant: (a, op, b).
pub(crate) fn comparison<'a>(
    p: &'a Program,
    e: &'a HExpr,
    neg: bool,
    depth: u32,
) -> Option<(&'a HExpr, BinOp, &'a HExpr)> {
    if depth > 32 {
        return None;
    }
    match &e.kind {
        HKind::Signal(s) => comparison(p, &p.signals.get(s.ix())?.expr, neg, depth + 1),
        HKind::Unary(UnOp::Not, a) => comparison(p, a, !neg, depth),
        HKind::Binary(op @ (BinOp::Lt | BinOp::Le | BinOp::Gt | BinOp::Ge), a, b) => {
            let op = if neg { negate(*op) } else { *op };
            (const_value(p, a).is_none() && const_value(p, b).is_none()).then_some((a, op, b))
        }
        _ => None,
    }
}

/// As [`one_threshold`], with the threshold an expression (a table, a
/// signal, a param) that both guards compare with: the same expression on
/// both sides is one threshold, whatever its value. (the quantity, the threshold.)
fn one_shared_threshold<'a>(p: &'a Program, up: &'a HExpr, down: &'a HExpr) -> Option<(&'a HExpr, &'a HExpr)> {
    if uses_timing(p, up) || uses_timing(p, down) {
        return None;
    }
    let (a1, b1, op1, op2) = one_comparison_pair(p, up, down)?;
    // Which side is the quantity does not matter for the deadband.
    no_deadband(op1, 0.0, op2, 0.0).then_some((a1, b1))
}

/// Two guards that each compare the same two non-constant expressions:
/// (left side, right side, the first's operator, the second's operator
/// oriented with the same expression on the left).
pub(crate) fn one_comparison_pair<'a>(
    p: &'a Program,
    x: &'a HExpr,
    y: &'a HExpr,
) -> Option<(&'a HExpr, &'a HExpr, BinOp, BinOp)> {
    let (a1, op1, b1) = comparison(p, x, false, 0)?;
    let (a2, op2, b2) = comparison(p, y, false, 0)?;
    let op2 = if same(p, a1, a2) && same(p, b1, b2) {
        op2
    } else if same(p, a1, b2) && same(p, b1, a2) {
        flip(op2)
    } else {
        return None;
    };
    Some((a1, b1, op1, op2))
}

pub fn check(ctx: &LintCtx, out: &mut Vec<Diagnostic>) {
    let p = ctx.program;
    for m in &p.machines {
        for (ai, a) in m.states.iter().enumerate() {
            for (bi, b) in m.states.iter().enumerate().skip(ai + 1) {
                'pair: for t1 in a.transitions.iter().filter(|t| t.target.ix() == bi) {
                    for t2 in b.transitions.iter().filter(|t| t.target.ix() == ai) {
                        let Some((q1, c1, c2)) = one_threshold(p, &t1.guard, &t2.guard) else {
                            continue;
                        };
                        let q = ctx.text(q1.span);
                        out.push(
                            Diagnostic::warning(
                                Code::ChatteringRisk,
                                format!(
                                    "`{}` switches between `{}` and `{}` on one threshold of `{q}`",
                                    m.name, a.name, b.name
                                ),
                            )
                            .label(t1.guard.span, format!("enters `{}` at {}", b.name, ctx.text(c1.span)))
                            .label(
                                t2.guard.span,
                                format!("and leaves it at {}: no deadband", ctx.text(c2.span)),
                            )
                            .help(format!(
                                "leave a deadband between the thresholds (hysteresis), or debounce with `held({}, t)`",
                                ctx.text(t1.guard.span)
                            )),
                        );
                        break 'pair;
                    }
                }
            }
        }
    }
    for l in &p.latches {
        if let Some((q, k)) = one_shared_threshold(p, &l.set, &l.reset) {
            let (q, k) = (ctx.text(q.span), ctx.text(k.span));
            out.push(
                Diagnostic::warning(
                    Code::ChatteringRisk,
                    format!("`latch` sets and resets on one threshold: `{q}` against `{k}`"),
                )
                .label(
                    l.span,
                    format!("set and reset compare `{q}` with the same `{k}`: the latch just follows the comparison"),
                )
                .help("compare the reset with a threshold apart from the set's (e.g. `k - 5 %`), so that the latch holds in between"),
            );
            continue;
        }
        let Some((q1, c1, c2)) = one_threshold(p, &l.set, &l.reset) else {
            continue;
        };
        let q = ctx.text(q1.span);
        out.push(
            Diagnostic::warning(
                Code::ChatteringRisk,
                format!("`latch` sets and resets on one threshold of `{q}`"),
            )
            .label(
                l.span,
                format!(
                    "set at {}, reset at {}: the latch just follows `{q}`",
                    ctx.text(c1.span),
                    ctx.text(c2.span)
                ),
            )
            .help("separate the set and reset thresholds so that the latch holds in between (hysteresis)"),
        );
    }
}
