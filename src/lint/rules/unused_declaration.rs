//! EMS201 unused-declaration: an input, param, table, signal, local or mem
//! that nothing reads.

use crate::diag::Code;
use crate::diag::{Diagnostic, Span};
use crate::lint::LintCtx;
use crate::sema::hir::HKind;

pub const DOC: &str = r##"## What it does
Flags an `input`, `param`, `table`, `signal`, machine `local` or state `mem`
that no expression reads. Outputs are never unused: the plant reads them.
Writing a local or a mem is not reading it. With `--vehicle`, calibration
entries the strategy does not declare are reported under this code too.

## Why is this bad?
Dead declarations mislead the reader ("which signal decides the engine
start?"), and an unused input or param often means that the logic that
should use it was forgotten or reads something else by mistake.

## Example
```ems
strategy doc_example;
input v_veh : km/h in [0 km/h, 200 km/h];
input soc : % in [0 %, 100 %];      // never read
output eng_on : bool = v_veh > 80 km/h;
```

## Use instead
```ems
strategy doc_example;
input v_veh : km/h in [0 km/h, 200 km/h];
output eng_on : bool = v_veh > 80 km/h;
```
"##;

fn warn(out: &mut Vec<Diagnostic>, what: &str, name: &str, span: Span) {
    out.push(
        Diagnostic::warning(Code::UnusedDeclaration, format!("{what} `{name}` is never read"))
            .label(span, "declared here")
            .help(format!("remove the {what}, or read it where it was meant to be used")),
    );
}

/// The help of an undeclared calibration entry: the nearest declared name,
/// and the names the strategy does declare (a user cannot see them otherwise
/// without reading the `.ems`).
fn calibration_help(ctx: &LintCtx, what: &str, key: &str, declare: &str) -> String {
    let p = ctx.program;
    let names: Vec<&str> = if what == "table" {
        p.tables.iter().map(|t| t.name.as_str()).collect()
    } else {
        p.params.iter().map(|x| x.name.as_str()).collect()
    };
    let mut h = match crate::sema::resolve::closest(key, &names) {
        Some(n) => format!("did you mean `{n}`? "),
        None => String::new(),
    };
    if names.is_empty() {
        h += &format!("the strategy declares no {what}s; ");
    } else {
        const SHOWN: usize = 30;
        let more = names.len().saturating_sub(SHOWN);
        h += &format!(
            "its {what}s: {}{}; ",
            names[..names.len().min(SHOWN)].join(", "),
            if more > 0 {
                format!(" and {more} more")
            } else {
                String::new()
            }
        );
    }
    h + &format!("else remove it, or declare {declare} with this name in the strategy")
}

pub fn check(ctx: &LintCtx, out: &mut Vec<Diagnostic>) {
    // Calibration entries of the vehicle no declaration takes: probably typos.
    for u in &ctx.analysis.unused_calibration {
        let declare = if u.what == "table" { "a `table`" } else { "`param`" };
        out.push(
            Diagnostic::warning(
                Code::UnusedDeclaration,
                format!(
                    "calibration {} `{}` is not declared by strategy {}",
                    u.what, u.key, ctx.input.name
                ),
            )
            .in_vehicle()
            .label(u.span, "not used by the strategy")
            .help(calibration_help(ctx, u.what, &u.key, declare)),
        );
    }
    let p = ctx.program;
    let used = &ctx.analysis.used;
    for x in &p.inputs {
        if !used.contains(&x.name) {
            warn(out, "input", &x.name, x.span);
        }
    }
    for x in &p.params {
        if !used.contains(&x.name) {
            warn(out, "param", &x.name, x.span);
        }
    }
    for x in &p.tables {
        if !used.contains(&x.name) {
            warn(out, "table", &x.name, x.span);
        }
    }
    for x in &p.signals {
        if !used.contains(&x.name) {
            warn(out, "signal", &x.name, x.span);
        }
    }
    // Locals and mems: walk every expression for reads.
    let mut locals: Vec<Vec<bool>> = p.machines.iter().map(|m| vec![false; m.locals.len()]).collect();
    let mut mems: Vec<Vec<Vec<bool>>> = p
        .machines
        .iter()
        .map(|m| m.states.iter().map(|s| vec![false; s.mems.len()]).collect())
        .collect();
    for e in ctx.expressions() {
        e.walk(&mut |x| match &x.kind {
            HKind::Local(m, k) => {
                if let Some(f) = locals.get_mut(m.ix()).and_then(|v| v.get_mut(*k as usize)) {
                    *f = true;
                }
            }
            HKind::Mem(m, s, k) => {
                if let Some(f) = mems
                    .get_mut(m.ix())
                    .and_then(|v| v.get_mut(s.ix()))
                    .and_then(|v| v.get_mut(*k as usize))
                {
                    *f = true;
                }
            }
            _ => {}
        });
    }
    for (mi, m) in p.machines.iter().enumerate() {
        for (k, l) in m.locals.iter().enumerate() {
            if !locals[mi][k] {
                warn(out, "local", &format!("{}.{}", m.name, l.name), l.span);
            }
        }
        for (si, s) in m.states.iter().enumerate() {
            for (k, x) in s.mems.iter().enumerate() {
                if !mems[mi][si][k] {
                    warn(out, "mem", &format!("{}.{}", s.name, x.name), x.span);
                }
            }
        }
    }
}
