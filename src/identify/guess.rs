//! Data-driven first guesses for the classic rule forms, before the search:
//! what the logs show at the car's own engine starts and stops and over its
//! charge-sustaining driving, put into the free values that the strategy
//! compares with the same signal. A tester reads these off the plots (the
//! speeds where the engine starts over wheel torque, where it stops, the
//! SOC the car holds, the battery energy used when it first starts); the
//! search then refines them by replay.
//!
//! The form of a free value is read from how the strategy uses it, not from
//! its name: a comparison of an input with
//! - the value itself, or the value plus a constant (`soc < soc_aim - 3 %`):
//!   a *threshold on that input*; its candidates are the input's
//!   percentiles at the logged starts, at the logged stops and over the
//!   charge-sustaining part;
//! - a free table looked up at inputs (`v_veh > v_hyb_cs(trq_whl_req)`): a
//!   *threshold map*; its candidates are, per cell, the median and the 95th
//!   percentile of the input at the starts (or stops) nearest that cell, and
//!   the prior's shape scaled to the starts (or stops) by the same two;
//! - a free factor times such a threshold (`v_veh < k_hys * v_thr`): a
//!   *hysteresis factor*; its candidate is the stops' input over the
//!   threshold's prior value there.
//!
//! Signals are followed to their definitions, `if` to both branches and
//! `clamp`s of an input to the input. Only counted steps are read: a
//! held-out step never shapes a guess.

use super::emit::short;
use super::free::{Free, Target};
use super::log_inputs::LogRun;
use super::metrics::{counted, quantile};
use crate::hcu::INPUTS;
use crate::sema::hir::{HExpr, HKind, Program};
use crate::sema::ops;
use crate::syntax::ast::BinOp;

/// Events a percentile or a median needs before it counts.
const MIN_EVENTS: usize = 3;
/// How deep signal definitions are followed.
const MAX_DEPTH: usize = 12;

/// One way to set a group of free values from the logs.
#[derive(Clone, Debug, PartialEq)]
pub struct Candidate {
    /// Where the numbers come from, for the report.
    pub source: String,
    /// (free value index, SI value).
    pub values: Vec<(usize, f64)>,
}

/// The candidates of one param or table.
#[derive(Clone, Debug, PartialEq)]
pub struct Group {
    /// The param's or table's name.
    pub name: String,
    /// The free values it holds.
    pub members: Vec<usize>,
    pub candidates: Vec<Candidate>,
}

/// What a free value is compared with, as found in the strategy.
#[derive(Clone, Debug, PartialEq)]
enum Threshold {
    /// Free param `free` plus `offset` (SI).
    Param { free: usize, offset: f64 },
    /// Free table `table` looked up at the inputs `args` (program input ids).
    Table { table: usize, args: Vec<usize> },
    /// Free factor `free` times a threshold whose prior value is known.
    Scaled { free: usize, inner: Box<Known> },
}

/// A threshold the strategy compares an input with, evaluated at its prior.
#[derive(Clone, Debug, PartialEq)]
enum Known {
    Param(f64),
    Table { table: usize, args: Vec<usize> },
}

/// A comparison of program input `input` with `threshold`.
#[derive(Clone, Debug, PartialEq)]
struct Use {
    input: usize,
    threshold: Threshold,
}

/// The logged engine starts and stops and the charge-sustaining steps of
/// the counted part of every run.
struct Events<'a> {
    runs: &'a [LogRun],
    /// (run, step) of each logged start / stop.
    starts: Vec<(usize, usize)>,
    stops: Vec<(usize, usize)>,
    /// (run, step) from each run's first logged start on.
    sustaining: Vec<(usize, usize)>,
}

impl<'a> Events<'a> {
    fn of(runs: &'a [LogRun], masks: &[Option<Vec<bool>>]) -> Events<'a> {
        let (mut starts, mut stops, mut sustaining) = (Vec::new(), Vec::new(), Vec::new());
        for (r, log) in runs.iter().enumerate() {
            let mask = masks.get(r).and_then(|m| m.as_deref());
            let on = &log.engine_on;
            let mut started = false;
            for k in 0..on.len().min(log.inputs.len()) {
                if !counted(mask, k) {
                    continue;
                }
                // A start or stop needs the step before it counted too: a
                // held-out step must not mark the first counted one.
                let before = k > 0 && counted(mask, k - 1);
                if before && on[k] && !on[k - 1] {
                    starts.push((r, k));
                }
                if before && !on[k] && on[k - 1] {
                    stops.push((r, k));
                }
                started |= on[k];
                if started {
                    sustaining.push((r, k));
                }
            }
        }
        Events {
            runs,
            starts,
            stops,
            sustaining,
        }
    }

    fn input(&self, signal: usize, (r, k): (usize, usize)) -> f64 {
        (INPUTS[signal].read)(&self.runs[r].inputs[k])
    }

    /// The values of program inputs `args` (a lookup's arguments) at `e`.
    fn args_at(&self, p: &Program, args: &[usize], e: (usize, usize)) -> Vec<f64> {
        args.iter().map(|&a| self.input(p.inputs[a].signal, e)).collect()
    }
}

/// The `q`-quantile of the finite values of `v` (nearest rank), `None`
/// with fewer than [`MIN_EVENTS`].
fn quantile_of(v: &mut Vec<f64>, q: f64) -> Option<f64> {
    v.retain(|x| x.is_finite());
    if v.len() < MIN_EVENTS {
        return None;
    }
    v.sort_by(f64::total_cmp);
    quantile(v, q)
}

/// The input a side of a comparison reads: an input, possibly clamped
/// between constants, possibly through signals.
fn as_input(p: &Program, e: &HExpr, depth: usize) -> Option<usize> {
    if depth > MAX_DEPTH {
        return None;
    }
    match &e.kind {
        HKind::Input(i) => Some(i.ix()),
        HKind::Signal(s) => as_input(p, &p.signals[s.ix()].expr, depth + 1),
        HKind::Min(a, b) | HKind::Max(a, b) => match (&a.kind, &b.kind) {
            (_, HKind::Const(_)) => as_input(p, a, depth + 1),
            (HKind::Const(_), _) => as_input(p, b, depth + 1),
            _ => None,
        },
        _ => None,
    }
}

/// The free-value index of param `id`, if it is free.
fn free_param(free: &[Free], id: usize) -> Option<usize> {
    free.iter().position(|f| f.target == Target::Param(id))
}

/// The free-value indices of table `table`'s cells (none unless it is
/// marked `fit`).
fn table_cells(free: &[Free], table: usize) -> Vec<usize> {
    (0..free.len())
        .filter(|&i| matches!(free[i].target, Target::Cell { table: t, .. } if t == table))
        .collect()
}

/// The thresholds `e` may be (both branches of an `if`), free or known.
fn thresholds(p: &Program, free: &[Free], e: &HExpr, depth: usize, out: &mut Vec<Result<Threshold, Known>>) {
    if depth > MAX_DEPTH {
        return;
    }
    match &e.kind {
        HKind::Param(id) => match free_param(free, id.ix()) {
            Some(f) => out.push(Ok(Threshold::Param { free: f, offset: 0.0 })),
            None => out.push(Err(Known::Param(p.params[id.ix()].value))),
        },
        HKind::Signal(s) => thresholds(p, free, &p.signals[s.ix()].expr, depth + 1, out),
        HKind::If(_, a, b) => {
            thresholds(p, free, a, depth + 1, out);
            thresholds(p, free, b, depth + 1, out);
        }
        HKind::Binary(op @ (BinOp::Add | BinOp::Sub), a, b) => {
            if let HKind::Const(c) = b.kind {
                let c = if *op == BinOp::Sub { -c } else { c };
                let mut inner = Vec::new();
                thresholds(p, free, a, depth + 1, &mut inner);
                for t in inner {
                    match t {
                        Ok(Threshold::Param { free, offset }) => out.push(Ok(Threshold::Param {
                            free,
                            offset: offset + c,
                        })),
                        Err(Known::Param(v)) => out.push(Err(Known::Param(v + c))),
                        _ => {}
                    }
                }
            }
        }
        HKind::Binary(BinOp::Mul, a, b) => {
            for (k, x) in [(a, b), (b, a)] {
                let HKind::Param(id) = k.kind else { continue };
                let Some(f) = free_param(free, id.ix()) else { continue };
                let mut inner = Vec::new();
                thresholds(p, free, x, depth + 1, &mut inner);
                for t in inner {
                    let known = match t {
                        Ok(Threshold::Table { table, args }) => Known::Table { table, args },
                        Ok(Threshold::Param { free: g, offset }) => Known::Param(free[g].prior + offset),
                        Err(k) => k,
                        Ok(Threshold::Scaled { .. }) => continue,
                    };
                    out.push(Ok(Threshold::Scaled {
                        free: f,
                        inner: Box::new(known),
                    }));
                }
            }
        }
        HKind::Lookup(t, args) => {
            let ins: Option<Vec<usize>> = args.iter().map(|a| as_input(p, a, depth + 1)).collect();
            if let Some(args) = ins {
                if !table_cells(free, t.ix()).is_empty() {
                    out.push(Ok(Threshold::Table { table: t.ix(), args }));
                } else {
                    out.push(Err(Known::Table { table: t.ix(), args }));
                }
            }
        }
        _ => {}
    }
}

/// Every expression of the program.
fn expressions(p: &Program) -> Vec<&HExpr> {
    let mut v: Vec<&HExpr> = p.signals.iter().map(|s| &s.expr).collect();
    for m in &p.machines {
        v.extend(m.locals.iter().map(|l| &l.default));
        for s in &m.states {
            v.extend(s.transitions.iter().map(|t| &t.guard));
            v.extend(s.equations.iter().map(|q| &q.expr));
            v.extend(s.entry.iter().map(|e| &e.1));
        }
    }
    v.extend(p.latches.iter().flat_map(|l| [&l.set, &l.reset]));
    v.extend(p.helds.iter().map(|h| &h.cond));
    v.extend(p.prevs.iter().map(|q| &q.source));
    v.extend(p.outputs.iter().filter_map(|o| o.default.as_ref()));
    v
}

/// Every comparison of an input with a free threshold.
fn uses(p: &Program, free: &[Free]) -> Vec<Use> {
    let mut out: Vec<Use> = Vec::new();
    for e in expressions(p) {
        e.walk(&mut |n| {
            let HKind::Binary(BinOp::Lt | BinOp::Le | BinOp::Gt | BinOp::Ge, a, b) = &n.kind else {
                return;
            };
            for (x, t) in [(a, b), (b, a)] {
                let Some(input) = as_input(p, x, 0) else { continue };
                let mut found = Vec::new();
                thresholds(p, free, t, 0, &mut found);
                for threshold in found.into_iter().flatten() {
                    let u = Use { input, threshold };
                    if !out.contains(&u) {
                        out.push(u);
                    }
                }
            }
        });
    }
    out
}

/// Table `t`'s prior at `at` (SI), as the strategy's lookup computes it.
fn table_at(p: &Program, t: usize, at: &[f64]) -> f64 {
    let tab = &p.tables[t];
    match (tab.axes.as_slice(), at) {
        ([x], &[a]) => ops::lookup1(&x.points, &tab.data, a, tab.extrapolate),
        ([x, y], &[a, b]) => ops::lookup2(&x.points, &y.points, &tab.data, a, b, tab.extrapolate),
        _ => f64::NAN,
    }
}

/// The cell of table `t` nearest to `at` on every axis (row-major index).
fn nearest_cell(p: &Program, t: usize, at: &[f64]) -> usize {
    let tab = &p.tables[t];
    let mut cell = 0;
    for (ax, &x) in tab.axes.iter().zip(at) {
        let pts = &ax.points;
        let i = (0..pts.len())
            .min_by(|&a, &b| (pts[a] - x).abs().total_cmp(&(pts[b] - x).abs()))
            .unwrap_or(0);
        cell = cell * pts.len() + i;
    }
    cell
}

/// The free value index of cell `cell` of table `t`.
fn free_cell(free: &[Free], t: usize, cell: usize) -> Option<usize> {
    free.iter().position(|f| f.target == Target::Cell { table: t, cell })
}

/// The low end, the middle and the high end of where an input sits at the
/// car's transitions: a floor, an aim and a ceiling are each near one of
/// them, and the replay tells which.
const QUANTILES: [(f64, &str); 3] = [(0.05, "5th percentile"), (0.5, "median"), (0.95, "95th percentile")];

fn param_candidates(ev: &Events, signal: usize, name: &str, free: &[Free], f: usize, offset: f64) -> Vec<Candidate> {
    let mut out = Vec::new();
    let sets = [
        ("the logged starts", &ev.starts),
        ("the logged stops", &ev.stops),
        ("the charge-sustaining part", &ev.sustaining),
    ];
    for (what, at) in sets {
        let mut v: Vec<f64> = at.iter().map(|&e| ev.input(signal, e)).collect();
        for (q, qname) in QUANTILES {
            let Some(x) = quantile_of(&mut v, q) else { continue };
            let off = if offset == 0.0 {
                String::new()
            } else {
                let v = free[f].shown(-offset);
                let u = &free[f].unit;
                let signed = |x: f64| format!("{}{}", if x < 0.0 { "−" } else { "+" }, short(x.abs()));
                format!(
                    " {} {u} (the strategy compares {name} with it {} {u})",
                    signed(v),
                    signed(-v)
                )
            };
            out.push(Candidate {
                source: format!("{qname} of {name} at {what}{off}"),
                values: vec![(f, x - offset)],
            });
        }
    }
    out
}

fn table_candidates(
    p: &Program,
    free: &[Free],
    ev: &Events,
    signal: usize,
    input: &str,
    table: usize,
    args: &[usize],
) -> Vec<Candidate> {
    let tab = &p.tables[table];
    let mut out = Vec::new();
    for (what, events) in [("starts", &ev.starts), ("stops", &ev.stops)] {
        // Per cell, the input at the events nearest it; and over all
        // events, the input over the prior threshold there.
        let mut per_cell: Vec<Vec<f64>> = vec![Vec::new(); tab.data.len()];
        let mut ratios = Vec::new();
        for &e in events.iter() {
            let a = ev.args_at(p, args, e);
            let x = ev.input(signal, e);
            if !a.iter().chain([&x]).all(|v| v.is_finite()) {
                continue;
            }
            per_cell[nearest_cell(p, table, &a)].push(x);
            let prior = table_at(p, table, &a);
            if prior.abs() > 1e-9 {
                ratios.push(x / prior);
            }
        }
        // The median, and the 95th percentile: a threshold that another
        // condition (power, SOC) often pre-empts sits at the top of the
        // speeds where the car started, not in their middle.
        for (q, qname) in [(0.5, "median"), (0.95, "95th percentile of")] {
            let cells: Vec<(usize, f64)> = per_cell
                .iter_mut()
                .enumerate()
                .filter_map(|(c, v)| Some((free_cell(free, table, c)?, quantile_of(v, q)?)))
                .collect();
            if !cells.is_empty() {
                out.push(Candidate {
                    source: format!("{qname} {input} at the logged {what} nearest each cell"),
                    values: cells,
                });
            }
            if let Some(s) = quantile_of(&mut ratios, q) {
                let values = (0..tab.data.len())
                    .filter_map(|c| Some((free_cell(free, table, c)?, tab.data[c] * s)))
                    .collect();
                out.push(Candidate {
                    source: format!("the prior × {s:.3}, the {qname} {input} over it at the logged {what}"),
                    values,
                });
            }
        }
    }
    out
}

fn factor_candidates(
    p: &Program,
    ev: &Events,
    signal: usize,
    input: &str,
    free: usize,
    inner: &Known,
) -> Vec<Candidate> {
    let mut ratios: Vec<f64> = ev
        .stops
        .iter()
        .filter_map(|&e| {
            let thr = match inner {
                Known::Param(v) => *v,
                Known::Table { table, args } => table_at(p, *table, &ev.args_at(p, args, e)),
            };
            (thr.abs() > 1e-9).then(|| ev.input(signal, e) / thr)
        })
        .collect();
    let Some(k) = quantile_of(&mut ratios, 0.5) else {
        return Vec::new();
    };
    vec![Candidate {
        source: format!("median {input} at the logged stops over the threshold it scales"),
        values: vec![(free, k)],
    }]
}

/// The first-guess candidates of every free value the strategy compares
/// with an input, grouped by param or table; counted steps only.
pub fn candidates(p: &Program, free: &[Free], runs: &[LogRun], masks: &[Option<Vec<bool>>]) -> Vec<Group> {
    let ev = Events::of(runs, masks);
    let mut groups: Vec<Group> = Vec::new();
    for u in uses(p, free) {
        let signal = p.inputs[u.input].signal;
        let input = p.inputs[u.input].name.as_str();
        let (name, members, cands) = match &u.threshold {
            Threshold::Param { free: f, offset } => {
                let Target::Param(id) = free[*f].target else { continue };
                (
                    p.params[id].name.clone(),
                    vec![*f],
                    param_candidates(&ev, signal, input, free, *f, *offset),
                )
            }
            Threshold::Table { table, args } => (
                p.tables[*table].name.clone(),
                table_cells(free, *table),
                table_candidates(p, free, &ev, signal, input, *table, args),
            ),
            Threshold::Scaled { free: f, inner } => {
                let Target::Param(id) = free[*f].target else { continue };
                (
                    p.params[id].name.clone(),
                    vec![*f],
                    factor_candidates(p, &ev, signal, input, *f, inner),
                )
            }
        };
        match groups.iter_mut().find(|g| g.name == name) {
            Some(g) => {
                for c in cands {
                    if !g.candidates.contains(&c) {
                        g.candidates.push(c);
                    }
                }
            }
            None => groups.push(Group {
                name,
                members,
                candidates: cands,
            }),
        }
    }
    groups.retain(|g| !g.candidates.is_empty());
    groups
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::compile::{compile, CompileInput};
    use crate::diag::SourceFile;
    use crate::hcu::HcuInputs;

    const STRATEGY: &str = r#"strategy t for conventional;
input trq_whl_req : Nm   in [-20000 Nm, 20000 Nm];
input v_veh       : km/h in [0 km/h, 300 km/h];
input soc         : %    in [0 %, 100 %];
input e_batt_used : kWh  in [-100 kWh, 100 kWh];
param aim    : %   = 13 % fit in [8 %, 16 %];
param k      : 1   = 0.85 fit in [0.6, 0.98];
param budget : kWh = 9 kWh fit in [4 kWh, 13 kWh];
param v_max  : km/h = 130 km/h;
table v_on(trq: Nm) -> km/h fit in [10 km/h, 120 km/h] {
  trq  = [0, 1000];
  data = [60, 40];
}
signal cs  = e_batt_used >= budget;
signal thr = if cs then v_on(clamp(trq_whl_req, 0 Nm, 1000 Nm)) else v_max;
signal low = latch(set: soc < aim - 3 %, reset: soc > aim);
output eng_on   : bool = v_veh > thr || (low && !(v_veh < k * thr));
output k0_close : bool = true;
output eng_trq  : Nm   = 0 Nm;
output mode     : mode = #engine_only;
"#;

    fn program() -> Program {
        let src = SourceFile::new("t.ems", STRATEGY);
        match compile(&CompileInput::new(&src, None, 0.5)) {
            Ok(c) => c.program,
            Err(e) => panic!("{e:?}"),
        }
    }

    fn free(p: &Program) -> Vec<Free> {
        super::super::free::free_values(p)
    }

    fn index(free: &[Free], name: &str) -> usize {
        free.iter().position(|f| f.name == name).unwrap()
    }

    #[test]
    fn each_form_is_read_off_how_the_strategy_compares_the_value() {
        let p = program();
        let f = free(&p);
        let u = uses(&p, &f);
        let input = |name: &str| p.inputs.iter().position(|i| i.name == name).unwrap();
        let has = |i: &str, t: Threshold| {
            u.contains(&Use {
                input: input(i),
                threshold: t,
            })
        };
        // The CD budget, against the battery energy.
        assert!(has(
            "e_batt_used",
            Threshold::Param {
                free: index(&f, "budget"),
                offset: 0.0
            }
        ));
        // The aim, through the latch, both as it is and less 3 %.
        let aim = index(&f, "aim");
        assert!(has("soc", Threshold::Param { free: aim, offset: 0.0 }));
        assert!(u.iter().any(
            |x| matches!(x.threshold, Threshold::Param { free, offset } if free == aim && (offset + 0.03).abs() < 1e-12)
        ));
        // The table through the signal, the `if` and the clamp.
        let t = p.tables.iter().position(|t| t.name == "v_on").unwrap();
        assert!(has(
            "v_veh",
            Threshold::Table {
                table: t,
                args: vec![input("trq_whl_req")]
            }
        ));
        // The factor, with the threshold it scales known at its prior.
        assert!(u.iter().any(|x| matches!(&x.threshold, Threshold::Scaled { free, inner } if *free == index(&f, "k") && **inner == Known::Table { table: t, args: vec![input("trq_whl_req")] })));
        // A param not marked free is no threshold to guess.
        assert!(u
            .iter()
            .all(|x| !matches!(x.threshold, Threshold::Param { free, .. } if f[free].name == "v_max")));
    }

    /// A run whose engine starts at the given speeds (one start every 10 steps).
    fn run(start_speeds_kmh: &[f64]) -> LogRun {
        let n = 10 * start_speeds_kmh.len();
        let mut inputs = vec![HcuInputs::default(); n];
        let mut on = vec![false; n];
        for (j, &v) in start_speeds_kmh.iter().enumerate() {
            for k in 10 * j..10 * j + 10 {
                inputs[k].v_mps = v / 3.6;
                inputs[k].soc = 0.5;
                inputs[k].wheel_torque_req_nm = 100.0;
                on[k] = k >= 10 * j + 5;
            }
        }
        LogRun {
            name: "r".into(),
            dt_s: 1.0,
            inputs,
            engine_on: on,
            machine_power_w: None,
            baseline_w: 0.0,
            engine_torque_nm: None,
            assumed: Vec::new(),
        }
    }

    #[test]
    fn the_guesses_read_only_the_counted_steps() {
        let p = program();
        let f = free(&p);
        let runs = [run(&[50.0, 52.0, 54.0, 90.0, 92.0, 94.0])];
        let median_start = |masks: &[Option<Vec<bool>>]| {
            let g = candidates(&p, &f, &runs, masks);
            let t = g.iter().find(|g| g.name == "v_on").unwrap();
            let c = t
                .candidates
                .iter()
                .find(|c| c.source.starts_with("median v_veh at the logged starts"))
                .unwrap();
            c.values[0].1 * 3.6
        };
        // All six starts are nearest the 0 N·m cell.
        assert!((median_start(&[None]) - 90.0).abs() < 1e-9);
        // With the last three held out, only the first three count.
        let mask: Vec<bool> = (0..60).map(|k| k < 30).collect();
        assert!((median_start(&[Some(mask)]) - 52.0).abs() < 1e-9);
    }

    #[test]
    fn the_factor_is_the_stops_over_the_threshold_and_the_aim_undoes_the_offset() {
        let p = program();
        let f = free(&p);
        // Engine on from step 5 to 9 of each block, off at the next block's
        // step 0: each stop at the next block's speed.
        let runs = [run(&[30.0, 36.0, 42.0, 48.0])];
        let g = candidates(&p, &f, &runs, &[None]);
        let k = g.iter().find(|g| g.name == "k").unwrap();
        // Stops at 36, 42, 48 km/h against the prior threshold at 100 N·m,
        // 60 − 20 × 0.1 km/h.
        let thr = 60.0 - 20.0 * 0.1;
        assert!(
            (k.candidates[0].values[0].1 - 42.0 / thr).abs() < 1e-9,
            "{:?}",
            k.candidates
        );
        let aim = g.iter().find(|g| g.name == "aim").unwrap();
        let shifted = aim
            .candidates
            .iter()
            .find(|c| c.source.contains("median of soc at the logged starts") && c.source.contains("+3"))
            .unwrap();
        assert!((shifted.values[0].1 - 0.53).abs() < 1e-12, "{shifted:?}");
    }
}
