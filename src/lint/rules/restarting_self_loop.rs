//! EMS110 restarting-self-loop: a transition back into its own state on a
//! steady condition, which re-enters the state on every step the condition
//! holds and so restarts its timer (and its mems and `entry`).

use crate::diag::Code;
use crate::diag::Diagnostic;
use crate::lint::interval::uses_timing;
use crate::lint::LintCtx;
use crate::sema::hir::{HExpr, HKind, MachineId, StateInfo};

pub const DOC: &str = r##"## What it does
Flags a transition from a state to itself (`state S { on c -> S; }`) whose
guard is a plain condition (no `after`, `held`, `latch` or `prev`, so not an
event) and can be true, in a state whose time in state matters: it has an
`after(t)` (in a guard or an equation), mems or an `entry` block.

## Why is this bad?
A self-transition re-enters the state (S5): the timer restarts, the mems
take their initial values and `entry` runs again. On a steady condition that
happens on every step the condition holds, so an `after(t)` out of the state
cannot fire while it holds, and the mems never keep a value. What was meant
is usually an equation of the state, or a transition to another state.

## Example
```ems
strategy doc_example;
input v_veh : km/h in [0 km/h, 200 km/h];
output eng_on : bool;

machine Start initial Cranking {
  state Cranking {
    eng_on = true;
    on prio 1 after(2 s) -> Running;      // never reached: the timer restarts
    on prio 2 v_veh > 10 km/h -> Cranking; // on every step the car rolls
  }
  state Running { eng_on = true; on v_veh < 1 km/h -> Cranking; }
}
```

## Use instead
```ems
strategy doc_example;
input v_veh : km/h in [0 km/h, 200 km/h];
output eng_on : bool;

machine Start initial Cranking {
  state Cranking {
    eng_on = true;
    on after(2 s) -> Running;
  }
  state Running { eng_on = true; on v_veh < 1 km/h -> Cranking; }
}
```
"##;

/// Does `e` read this machine's time in state?
fn reads_after(e: &HExpr, m: MachineId) -> bool {
    let mut found = false;
    e.walk(&mut |x| {
        if let HKind::After(n, _) = x.kind {
            found |= n == m;
        }
    });
    found
}

/// Does `e` read last step's value (an edge, not a steady condition)?
fn reads_prev(e: &HExpr) -> bool {
    let mut found = false;
    e.walk(&mut |x| found |= matches!(x.kind, HKind::Prev(_)));
    found
}

/// What re-entering `s` restarts, if anything that matters.
fn restarts(s: &StateInfo, m: MachineId) -> Option<&'static str> {
    if s.transitions.iter().any(|t| reads_after(&t.guard, m)) || s.equations.iter().any(|e| reads_after(&e.expr, m)) {
        Some("its timer, so an `after` of this state cannot fire while it holds")
    } else if !s.entry.is_empty() {
        Some("its `entry` block, which runs again")
    } else if !s.mems.is_empty() {
        Some("its mems, which take their initial values again")
    } else {
        None
    }
}

pub fn check(ctx: &LintCtx, out: &mut Vec<Diagnostic>) {
    let (r, p) = (&ctx.ranges, ctx.program);
    for (mi, m) in p.machines.iter().enumerate() {
        let mid = MachineId(mi as u32);
        for (si, s) in m.states.iter().enumerate() {
            let Some(what) = restarts(s, mid) else { continue };
            for t in s.transitions.iter().filter(|t| t.target.ix() == si) {
                if uses_timing(p, &t.guard) || reads_prev(&t.guard) {
                    continue;
                }
                // A guard that cannot be true is EMS102's.
                if !r.can_be(&t.guard, true, &r.base_env()) {
                    continue;
                }
                out.push(
                    Diagnostic::warning(
                        Code::RestartingSelfLoop,
                        format!(
                            "`{} -> {}` re-enters `{}` on every step `{}` holds",
                            s.name,
                            s.name,
                            s.name,
                            ctx.text(t.guard.span)
                        ),
                    )
                    .label(t.guard.span, format!("each re-entry restarts {what}"))
                    .help(
                        "make it an equation of the state, a transition to another state, or an event (`held`, `prev`)",
                    ),
                );
            }
        }
    }
}
