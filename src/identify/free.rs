//! The calibration values a strategy marks free (`fit`), as one flat vector
//! the search moves, and the vehicle calibration that puts a point of that
//! vector into a compile.

use crate::hcu::{Calibration, TableCal};
use crate::sema::hir::Program;

/// Where a free value lives in the strategy.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Target {
    Param(usize),
    /// Cell `cell` (row-major over the first axis) of table `table`.
    Cell {
        table: usize,
        cell: usize,
    },
}

/// One free value, SI inside.
#[derive(Clone, Debug, PartialEq)]
pub struct Free {
    pub target: Target,
    /// `v_stop`, or `trq_lps[g=3, trq=500]` (axis values in their declared units).
    pub name: String,
    /// Declared search range (SI); ±∞ for a table marked `fit` without one.
    pub lo: f64,
    pub hi: f64,
    /// The value before identification (SI).
    pub prior: f64,
    /// SI per declared unit, and the declared unit's text.
    pub scale: f64,
    pub unit: String,
}

impl Free {
    /// The range the search scans: the declared one, or for an unbounded
    /// cell its prior ± the larger of |prior| and the span of its table.
    pub fn scan_range(&self, table_span: f64) -> (f64, f64) {
        if self.lo.is_finite() && self.hi.is_finite() {
            return (self.lo, self.hi);
        }
        let d = self.prior.abs().max(table_span).max(1e-9);
        (self.lo.max(self.prior - d), self.hi.min(self.prior + d))
    }

    /// The value in its declared unit.
    pub fn shown(&self, si: f64) -> f64 {
        si / self.scale
    }
}

/// Every free value of a program, params first, then tables cell by cell.
pub fn free_values(p: &Program) -> Vec<Free> {
    let mut out = Vec::new();
    for (i, q) in p.params.iter().enumerate() {
        let Some(f) = q.fit else { continue };
        let (scale, unit) = q
            .unit
            .as_ref()
            .map(|u| (u.scale, u.text.clone()))
            .unwrap_or((1.0, String::new()));
        out.push(Free {
            target: Target::Param(i),
            name: q.name.clone(),
            lo: f.lo,
            hi: f.hi,
            prior: q.value,
            scale,
            unit,
        });
    }
    for (t, tab) in p.tables.iter().enumerate() {
        let Some(f) = tab.fit else { continue };
        for (cell, &x) in tab.data.iter().enumerate() {
            let coords: Vec<String> = match tab.axes.as_slice() {
                [a] => vec![format!("{}={}", a.name, a.points[cell] / a.unit.scale)],
                [a, b] => {
                    let nb = b.points.len().max(1);
                    vec![
                        format!("{}={}", a.name, a.points[cell / nb] / a.unit.scale),
                        format!("{}={}", b.name, b.points[cell % nb] / b.unit.scale),
                    ]
                }
                _ => vec![cell.to_string()],
            };
            out.push(Free {
                target: Target::Cell { table: t, cell },
                name: format!("{}[{}]", tab.name, coords.join(", ")),
                lo: f.lo,
                hi: f.hi,
                prior: x,
                scale: tab.out_unit.scale,
                unit: tab.out_unit.text.clone(),
            });
        }
    }
    out
}

/// Span (max − min) of the data of table `t`, SI.
pub fn table_span(p: &Program, t: usize) -> f64 {
    let d = &p.tables[t].data;
    let (lo, hi) = d
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
    if hi > lo {
        hi - lo
    } else {
        0.0
    }
}

/// `base` with the free values set to `x` (SI), in the declared units the
/// calibration section takes. Tables keep their axes.
pub fn calibration(p: &Program, free: &[Free], x: &[f64], base: &Calibration) -> Calibration {
    let mut c = base.clone();
    let mut tables: Vec<Option<Vec<f64>>> = vec![None; p.tables.len()];
    for (f, &v) in free.iter().zip(x) {
        match f.target {
            Target::Param(i) => {
                c.params.insert(p.params[i].name.clone(), v / f.scale);
            }
            Target::Cell { table, cell } => {
                let d = tables[table].get_or_insert_with(|| p.tables[table].data.clone());
                d[cell] = v;
            }
        }
    }
    for (t, d) in tables.into_iter().enumerate() {
        let Some(d) = d else { continue };
        let tab = &p.tables[t];
        c.tables.insert(
            tab.name.clone(),
            TableCal {
                axes: tab
                    .axes
                    .iter()
                    .map(|a| a.points.iter().map(|x| x / a.unit.scale).collect())
                    .collect(),
                data: d.iter().map(|x| x / tab.out_unit.scale).collect(),
                extrapolate: tab.extrapolate,
            },
        );
    }
    c
}
