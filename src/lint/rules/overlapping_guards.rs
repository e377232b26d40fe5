//! EMS104 overlapping-guards: two transitions of one state, to different
//! targets, without explicit `prio` or with the same one, whose guards are
//! both true somewhere; and a `latch` whose set and reset can both be true
//! (reset wins there, so the set is partly or wholly dead).

use crate::diag::Code;
use crate::diag::Diagnostic;
use crate::lint::interval::{intersect, Var};
use crate::lint::{fmt_in, LintCtx};
use crate::sema::hir::{MachineId, Program, StateId};

pub const DOC: &str = r##"## What it does
Flags two transitions of the same state that lead to different states, have
no explicit `prio` (or the same explicit `prio`), and whose guards can be
true at the same time. Then only their order in the text decides which one
fires (S5), which readers and reviewers easily miss; with the same `prio`
the text even suggests that neither wins.

The rule warns only when it *knows* the guards overlap: both must be
conjunctions of comparisons of an input with a constant, `bool` inputs,
`after(t)` and `held(c, t)` of such conditions, or negations of these, so
that each guard is exactly a box in the input space and the boxes intersect.
The message names a point where both are true.

The same applies to a `latch(set: a, reset: b)` whose `a` and `b` are
thresholds on one quantity and can both be true: there the reset wins (S6),
so the latch stays false where the set asks for true, and if `a` implies `b`
it never becomes true at all. This is found for a set and a reset that are
each one comparison of the same input with a constant, and for ones that compare
one quantity with the same threshold expression (a table lookup, a signal)
in the same direction (`soc < lo(v) … soc < lo(v) + 5 %` is not the same
expression and is not judged).

## Why is this bad?
Priority by text order is invisible: moving a line changes the behaviour.
An explicit `prio` documents which condition wins (docs/semantics.md §5,
"Priorities and overlap").

## Example
```ems
strategy doc_example;
input v_veh : km/h in [0 km/h, 200 km/h];
input soc : % in [0 %, 100 %];
output eng_on : bool = false;
output mode : mode = #ev;

machine Mode initial EDrive {
  state EDrive {
    on v_veh > 80 km/h -> Hybrid;   // at 100 km/h and 10 % SOC both are true:
    on soc < 20 %      -> Charge;   // only the text order decides
  }
  state Hybrid { eng_on = true; mode = #boost;  on v_veh < 60 km/h -> EDrive; }
  state Charge { eng_on = true; mode = #charge; on soc > 30 % -> EDrive; }
}
```

## Use instead
```ems
strategy doc_example;
input v_veh : km/h in [0 km/h, 200 km/h];
input soc : % in [0 %, 100 %];
output eng_on : bool = false;
output mode : mode = #ev;

machine Mode initial EDrive {
  state EDrive {
    on prio 1 soc < 20 %      -> Charge;   // a low battery wins
    on prio 2 v_veh > 80 km/h -> Hybrid;
  }
  state Hybrid { eng_on = true; mode = #boost;  on v_veh < 60 km/h -> EDrive; }
  state Charge { eng_on = true; mode = #charge; on soc > 30 % -> EDrive; }
}
```
"##;

/// ` (e.g. `soc` = 10 %, …)` for a point where two guards are both true.
fn point(p: &Program, witness: &[(Var<'_>, f64)], state: &str) -> String {
    let at: Vec<String> = witness
        .iter()
        .filter_map(|(v, x)| match v {
            Var::Input(i) => {
                let inp = &p.inputs[i.ix()];
                Some(if inp.ty == crate::sema::hir::Ty::Bool {
                    format!("`{}` = {}", inp.name, *x != 0.0)
                } else {
                    format!("`{}` = {}", inp.name, fmt_in(*x, inp.unit.as_ref()))
                })
            }
            Var::Timer(_) => Some(format!("{} in `{state}`", fmt_in(*x * p.dt_s, None) + " s")),
            Var::Atom(_) => None,
        })
        .collect();
    if at.is_empty() {
        String::new()
    } else {
        format!(" (e.g. {})", at.join(", "))
    }
}

/// Latches whose set and reset can both be true.
fn latches(ctx: &LintCtx, out: &mut Vec<Diagnostic>) {
    use crate::syntax::ast::BinOp;
    let (r, p) = (&ctx.ranges, ctx.program);
    for l in &p.latches {
        // Only thresholds on one and the same quantity: a reset on another
        // condition (a fault, a mode) winning over the set is the point of it.
        let both = match (r.simple_conj(&l.set), r.simple_conj(&l.reset)) {
            (Some(a), Some(b))
                if a.terms.len() == 1 && b.terms.len() == 1 && r.same_var(&a.terms[0].0, &b.terms[0].0) =>
            {
                intersect(r, &a, &b).map(|w| point(p, &w, ""))
            }
            _ => None,
        };
        let both = both.or_else(|| {
            let (_, _, op1, op2) = super::chattering_risk::one_comparison_pair(p, &l.set, &l.reset)?;
            let rising = |o: BinOp| matches!(o, BinOp::Gt | BinOp::Ge);
            (rising(op1) == rising(op2)).then(|| format!(" (wherever `{}`)", ctx.text(l.set.span)))
        });
        let Some(point) = both else { continue };
        out.push(
            Diagnostic::warning(
                Code::OverlappingGuards,
                format!("the `latch`'s set and reset can both be true{point}"),
            )
            .label(l.set.span, "sets the latch")
            .label(l.reset.span, "but the reset wins where both hold")
            .help("make set and reset exclusive (e.g. `set: soc < 20 %, reset: soc > 30 %`)"),
        );
    }
}

pub fn check(ctx: &LintCtx, out: &mut Vec<Diagnostic>) {
    latches(ctx, out);
    let r = &ctx.ranges;
    let p = ctx.program;
    for (mi, m) in p.machines.iter().enumerate() {
        for (si, s) in m.states.iter().enumerate() {
            let ts = &s.transitions;
            let conj: Vec<_> = ts.iter().map(|t| r.simple_conj(&t.guard)).collect();
            for j in 1..ts.len() {
                for i in 0..j {
                    let (a, b) = (&ts[i], &ts[j]);
                    // Different explicit priorities say which one wins.
                    if a.target == b.target || a.prio != b.prio {
                        continue;
                    }
                    let (Some(ca), Some(cb)) = (&conj[i], &conj[j]) else {
                        continue;
                    };
                    let Some(witness) = intersect(r, ca, cb) else {
                        continue;
                    };
                    // A later guard the earlier one always pre-empts is EMS103's.
                    if let Some(env) = r.refine(&b.guard, true, r.base_env()) {
                        if !r.can_be(&a.guard, false, &env) {
                            continue;
                        }
                    }
                    let (mid, sid) = (MachineId(mi as u32), StateId(si as u32));
                    let point = point(p, &witness, &s.name);
                    let ta = &m.states[a.target.ix()].name;
                    let tb = &m.states[b.target.ix()].name;
                    out.push(
                        Diagnostic::warning(
                            Code::OverlappingGuards,
                            format!("`{}` and `{}` can both be true{point}", ctx.transition_name(mid, sid, a), ctx.transition_name(mid, sid, b)),
                        )
                        .label(a.guard.span, match a.prio {
                            Some(n) => format!("`prio {n}` like the other, wins by text order: goes to `{ta}`"),
                            None => format!("wins by text order: goes to `{ta}`"),
                        })
                        .label(b.guard.span, format!("also true there: would go to `{tb}`"))
                        .help(if a.prio.is_some() {
                            "give the two transitions different `prio` values to say which one wins, or make the guards exclusive"
                        } else {
                            "give both transitions an explicit `prio` to say which one wins, or make the guards exclusive"
                        }),
                    );
                }
            }
        }
    }
}
