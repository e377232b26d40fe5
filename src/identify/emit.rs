//! Write the identified strategy: the input text with only the fitted
//! numbers changed (comments and layout kept), headed by a comment block
//! saying what it was fitted on and the agreement reached.

use super::free::{Free, Target};
use crate::syntax::ast::{ExprKind, File, Item, NumItem, NumList};

/// Lines of the identification block start with this (a re-identified
/// file gets its old block replaced).
pub const MARK: &str = "// emsc identify:";

/// A number with 4 significant digits, no trailing zeros (`18.7`, `0.8123`, `-12`).
pub fn short(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return "0".into();
    }
    let digits = (4 - 1 - x.abs().log10().floor() as i32).max(0) as usize;
    let s = format!("{x:.digits$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    if s == "-0" {
        "0".into()
    } else {
        s
    }
}

/// [`short`], with as many more digits as it takes to stay within
/// `[lo, hi]` (values in the same unit): a value fitted at a bound must
/// not be printed just outside it, where the compiler would refuse it.
pub fn short_within(x: f64, lo: f64, hi: f64) -> String {
    let s = short(x);
    let inside = |t: &str| t.parse::<f64>().is_ok_and(|v| v >= lo && v <= hi);
    if !(lo <= x && x <= hi) || inside(&s) {
        return s;
    }
    (5..=17)
        .map(|d| format!("{:.*e}", d, x))
        .find(|t| inside(t))
        .unwrap_or_else(|| format!("{x:e}"))
}

fn nums(l: &NumList, out: &mut Vec<(usize, usize)>) {
    for it in &l.items {
        match it {
            NumItem::Num(_, sp) => out.push((sp.start, sp.end)),
            NumItem::List(inner) => nums(inner, out),
        }
    }
}

/// `text` (parsed as `ast`) with the free values set to `x` (SI) and the
/// header `block` (lines without the marker) in place of any old one.
pub fn rewrite(text: &str, ast: &File, free: &[Free], x: &[f64], block: &[String]) -> String {
    // (start, end, replacement), applied back to front.
    let mut edits: Vec<(usize, usize, String)> = Vec::new();
    let mut param_ix = 0usize;
    let mut table_ix = 0usize;
    for item in &ast.items {
        match item {
            Item::Param(d) => {
                let me = param_ix;
                param_ix += 1;
                let Some(v) = &d.value else { continue };
                let Some(k) = free.iter().position(|f| f.target == Target::Param(me)) else {
                    continue;
                };
                let f = &free[k];
                let unit = match &v.kind {
                    ExprKind::Num(_, Some(u)) => Some(u.text.clone()),
                    _ if f.unit.is_empty() || f.unit == "1" => None,
                    _ => Some(f.unit.clone()),
                };
                // A literal keeps its unit; the number is in that unit.
                let scale = match (&v.kind, &unit) {
                    (ExprKind::Num(_, Some(u)), _) => {
                        crate::units::parse_unit(&u.text).map(|u| u.scale).unwrap_or(f.scale)
                    }
                    _ => f.scale,
                };
                let num = short_within(x[k] / scale, f.lo / scale, f.hi / scale);
                let new = match unit {
                    Some(u) => format!("{num} {u}"),
                    None => num,
                };
                let end = v.span.start + text[v.span.start..v.span.end].trim_end().len();
                edits.push((v.span.start, end, new));
            }
            Item::Table(d) => {
                let me = table_ix;
                table_ix += 1;
                let Some(body) = &d.body else { continue };
                let cells: Vec<(usize, String)> = free
                    .iter()
                    .zip(x)
                    .filter_map(|(f, &v)| match f.target {
                        Target::Cell { table, cell } if table == me => {
                            Some((cell, short_within(v / f.scale, f.lo / f.scale, f.hi / f.scale)))
                        }
                        _ => None,
                    })
                    .collect();
                if cells.is_empty() {
                    continue;
                }
                let Some(row) = body.rows.iter().find(|r| r.key.name == "data") else {
                    continue;
                };
                let mut spans = Vec::new();
                nums(&row.values, &mut spans);
                for (cell, v) in cells {
                    if let Some(&(a, b)) = spans.get(cell) {
                        edits.push((a, b, v));
                    }
                }
            }
            _ => {}
        }
    }
    edits.sort_by_key(|e| std::cmp::Reverse(e.0));
    let mut out = text.to_string();
    for (a, b, s) in edits {
        out.replace_range(a..b, &s);
    }
    let kept: Vec<&str> = out.lines().filter(|l| !l.starts_with(MARK)).collect();
    let mut head: String = block.iter().map(|l| format!("{MARK} {l}\n")).collect();
    head.push_str(&kept.join("\n"));
    if out.ends_with('\n') {
        head.push('\n');
    }
    head
}
