//! Bind values to params and tables: inline in the `.ems`, or from the
//! vehicle's calibration section (which overrides inline values). Values are
//! written in the declared unit and stored in SI.

use super::hir::*;
use super::types::const_eval;
use super::{Checker, Ctx, Sym};
use crate::diag::Code;
use crate::diag::{Diagnostic, Span};
use crate::syntax::ast::{self, NumItem, NumList};

impl<'a> Checker<'a> {
    /// Span of a calibration key in the vehicle file (or an empty span).
    fn vehicle_span(&self, key: &str) -> Span {
        let Some(text) = self.opts.vehicle_text else {
            return Span::default();
        };
        let quoted = format!("\"{key}\"");
        match text.find(&quoted) {
            Some(i) => Span::new(i, i + quoted.len()),
            None => Span::default(),
        }
    }

    fn vehicle_name(&self) -> &str {
        self.opts.vehicle_name.unwrap_or("the vehicle file")
    }

    pub(crate) fn bind_params(&mut self) {
        let n = self.prog.params.len();
        let mut done = vec![false; n];
        // Params may use other params: evaluate in dependency order.
        loop {
            let mut progress = false;
            for i in 0..n {
                if done[i] {
                    continue;
                }
                let d = self.param_ast[i];
                let ready = d.value.as_ref().is_none_or(|v| {
                    let mut ok = true;
                    v.walk(&mut |e| {
                        if let ast::ExprKind::Name(id) = &e.kind {
                            if let Some(Sym::Param(p)) = self.globals.get(&id.name) {
                                if p.ix() != i && !done[p.ix()] {
                                    ok = false;
                                }
                            }
                        }
                    });
                    ok
                });
                if ready {
                    self.bind_param(i, d);
                    done[i] = true;
                    progress = true;
                }
            }
            if !progress {
                break;
            }
        }
        for (i, ok) in done.iter().enumerate() {
            if !ok {
                let d = self.param_ast[i];
                self.err(
                    Diagnostic::error(
                        Code::CausalityCycle,
                        format!("param `{}` depends on itself", d.name.name),
                    )
                    .label(d.name.span, "part of a loop of param definitions")
                    .help("give one of the params a literal value"),
                );
            }
        }
        // Calibration keys the strategy does not declare are probably typos
        // (EMS201, raised by the lint `unused_declaration`).
        if let Some(cal) = self.opts.calibration {
            for k in cal.params.keys() {
                if !matches!(self.globals.get(k), Some(Sym::Param(_))) {
                    let span = self.vehicle_span(k);
                    self.unused_calibration.push(super::UnusedCalibration {
                        what: "param",
                        key: k.clone(),
                        span,
                    });
                }
            }
            for k in cal.tables.keys() {
                if !matches!(self.globals.get(k), Some(Sym::Table(_))) {
                    let span = self.vehicle_span(k);
                    self.unused_calibration.push(super::UnusedCalibration {
                        what: "table",
                        key: k.clone(),
                        span,
                    });
                }
            }
        }
    }

    fn bind_param(&mut self, i: usize, d: &ast::ParamDecl) {
        let scale = self.prog.params[i].unit.as_ref().map(|u| u.scale).unwrap_or(1.0);
        let inline = d.value.as_ref().map(|v| {
            let h = self.expr(
                v,
                &Ctx {
                    constant: true,
                    ..Ctx::default()
                },
            );
            let probe = HExpr {
                kind: HKind::Const(0.0),
                ty: self.prog.params[i].ty,
                span: d.ty.span(),
            };
            self.same_ty(&probe, &h, "the param and its value");
            const_eval(&h, &self.prog.params).unwrap_or(f64::NAN)
        });
        let cal = self.opts.calibration.and_then(|c| c.params.get(&d.name.name)).copied();
        let value = match (cal, inline) {
            (Some(v), _) => {
                if !v.is_finite() {
                    let sp = self.vehicle_span(&d.name.name);
                    self.err(
                        Diagnostic::error(
                            Code::InvalidValue,
                            format!("calibration value of `{}` is not finite", d.name.name),
                        )
                        .in_vehicle()
                        .label(sp, "here")
                        .help("give a finite number in the param's unit"),
                    );
                }
                self.prog.params[i].from_calibration = true;
                v * scale
            }
            (None, Some(v)) => v,
            (None, None) => {
                if self.opts.calibration.is_some() {
                    let unit = self.prog.params[i]
                        .unit
                        .as_ref()
                        .map(|u| u.text.clone())
                        .unwrap_or_default();
                    self.err(
                        Diagnostic::error(
                            Code::MissingCalibration,
                            format!(
                                "param `{}` of {} has no value: {} does not calibrate it",
                                d.name.name,
                                self.opts.strategy_name,
                                self.vehicle_name()
                            ),
                        )
                        .label(d.name.span, "declared without a value")
                        .help(format!(
                            "add `\"{}\": <value in {unit}>,` to `calibration.params` in {}, or give a value here",
                            d.name.name,
                            self.vehicle_name()
                        )),
                    );
                }
                f64::NAN
            }
        };
        self.prog.params[i].value = value;
        if let Some(f) = &d.fit {
            let ty = self.prog.params[i].ty;
            let Some((lo, hi)) = self.fit_range(f, ty, &d.name.name, "param") else {
                return;
            };
            if !value.is_nan() && !(lo..=hi).contains(&value) {
                let shown = |x: f64| format!("{}", x / scale);
                let unit = self.prog.params[i]
                    .unit
                    .as_ref()
                    .map(|u| u.text.clone())
                    .filter(|t| t != "1")
                    .unwrap_or_default();
                let at = d.value.as_ref().map(|v| v.span).unwrap_or(d.name.span);
                self.err(
                    Diagnostic::error(
                        Code::InvalidValue,
                        format!("the value of `{}` lies outside its fit range", d.name.name),
                    )
                    .label(at, format!("{} {unit}", shown(value)))
                    .label(f.span, format!("searched within [{}, {}] {unit}", shown(lo), shown(hi)))
                    .help("widen the range so that it holds the prior value, or change the value"),
                );
            }
            self.prog.params[i].fit = Some(Fit { lo, hi, span: f.span });
        }
    }

    /// The SI range of a `fit` clause; a param must give one (the search
    /// needs bounds), a table may leave its cells unbounded.
    fn fit_range(&mut self, f: &ast::FitDecl, ty: Ty, name: &str, what: &str) -> Option<(f64, f64)> {
        let Some((lo, hi)) = &f.range else {
            if what == "param" {
                self.err(
                    Diagnostic::error(Code::InvalidValue, format!("free param `{name}` has no search range"))
                        .label(f.span, "`fit` without a range")
                        .help("write the range the identification may search, e.g. `fit in [10 km/h, 40 km/h]`"),
                );
                return None;
            }
            return Some((f64::NEG_INFINITY, f64::INFINITY));
        };
        let ctx = Ctx {
            constant: true,
            ..Ctx::default()
        };
        let (hl, hh) = (self.expr(lo, &ctx), self.expr(hi, &ctx));
        let probe = HExpr {
            kind: HKind::Const(0.0),
            ty,
            span: f.span,
        };
        self.same_ty(&probe, &hl, "the value and its fit range");
        self.same_ty(&probe, &hh, "the value and its fit range");
        let (a, b) = (const_eval(&hl, &self.prog.params)?, const_eval(&hh, &self.prog.params)?);
        if a >= b || a.is_nan() || b.is_nan() {
            self.err(
                Diagnostic::error(Code::InvalidValue, format!("empty fit range of `{name}`"))
                    .label(lo.span.join(hi.span), "the lower bound must be below the upper bound")
                    .help("write the range as `fit in [low, high]`"),
            );
            return None;
        }
        Some((a, b))
    }

    pub(crate) fn bind_tables(&mut self) {
        let ast = self.ast;
        let mut t = 0;
        for item in &ast.items {
            let ast::Item::Table(d) = item else { continue };
            self.bind_table(t, d);
            t += 1;
        }
    }

    fn bind_table(&mut self, t: usize, d: &ast::TableDecl) {
        self.bind_table_data(t, d);
        let Some(f) = &d.fit else { return };
        let ty = Ty::Num(self.prog.tables[t].out_unit.dim);
        let Some((lo, hi)) = self.fit_range(f, ty, &d.name.name, "table") else {
            return;
        };
        let tab = &self.prog.tables[t];
        if let Some(x) = tab.data.iter().find(|x| !(lo..=hi).contains(*x)) {
            let scale = tab.out_unit.scale;
            let unit = tab.out_unit.text.clone();
            let (x, name_span) = (*x / scale, d.name.span);
            self.err(
                Diagnostic::error(
                    Code::InvalidValue,
                    format!("table `{}` has a cell outside its fit range", d.name.name),
                )
                .label(name_span, format!("a cell holds {x} {unit}"))
                .label(
                    f.span,
                    format!("searched within [{}, {}] {unit}", lo / scale, hi / scale),
                )
                .help("widen the range so that it holds every prior cell, or change the data"),
            );
        }
        self.prog.tables[t].fit = Some(Fit { lo, hi, span: f.span });
    }

    fn bind_table_data(&mut self, t: usize, d: &ast::TableDecl) {
        let cal = self.opts.calibration.and_then(|c| c.tables.get(&d.name.name));
        let scales: Vec<f64> = self.prog.tables[t].axes.iter().map(|a| a.unit.scale).collect();
        let out_scale = self.prog.tables[t].out_unit.scale;
        if let Some(cal) = cal {
            self.bind_calibrated_table(t, d, cal, &scales, out_scale);
            return;
        }
        let Some(body) = &d.body else {
            if self.opts.calibration.is_some() {
                self.err(
                    Diagnostic::error(Code::MissingCalibration, format!("table `{}` of {} has no data: {} does not calibrate it", d.name.name, self.opts.strategy_name, self.vehicle_name()))
                        .label(d.name.span, "declared without data")
                        .help(format!("add `\"{}\": (axes: [[…]], data: […]),` to `calibration.tables` in {}, or give the data inline", d.name.name, self.vehicle_name())),
                );
            }
            return;
        };
        self.bind_inline_table(t, d, body, &scales, out_scale);
    }

    /// A table whose axes and data the vehicle's calibration gives.
    fn bind_calibrated_table(
        &mut self,
        t: usize,
        d: &ast::TableDecl,
        cal: &crate::hcu::TableCal,
        scales: &[f64],
        out_scale: f64,
    ) {
        let n_axes = d.axes.len();
        let vsp = self.vehicle_span(&d.name.name);
        self.prog.tables[t].from_calibration = true;
        self.prog.tables[t].extrapolate = cal.extrapolate;
        if cal.axes.len() != n_axes {
            self.err(
                Diagnostic::error(
                    Code::TableShapeMismatch,
                    format!(
                        "calibration of table `{}` has {} axes, the strategy declares {n_axes}",
                        d.name.name,
                        cal.axes.len()
                    ),
                )
                .in_vehicle()
                .label(vsp, "calibrated here")
                .help(format!(
                    "give `axes: [{}]` with one list per declared axis",
                    d.axes
                        .iter()
                        .map(|a| a.name.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                )),
            );
            return;
        }
        for (k, ax) in cal.axes.iter().enumerate() {
            let pts: Vec<f64> = ax.iter().map(|x| x * scales[k]).collect();
            if let Some(bad) = first_non_increasing(&pts) {
                self.err(
                    Diagnostic::error(
                        Code::NonMonotonicAxis,
                        format!(
                            "axis `{}` of table `{}` is not strictly increasing at index {bad}",
                            d.axes[k].name.name, d.name.name
                        ),
                    )
                    .in_vehicle()
                    .label(
                        vsp,
                        format!("{} then {} in {}", ax[bad - 1], ax[bad], self.vehicle_name()),
                    )
                    .help("sort the breakpoints and remove duplicates"),
                );
            }
            self.prog.tables[t].axes[k].points = pts;
        }
        let want: usize = cal.axes.iter().map(|a| a.len()).product();
        if cal.data.len() != want || want == 0 {
            self.err(
                Diagnostic::error(
                    Code::TableShapeMismatch,
                    format!(
                        "table `{}` has {} data values, its axes need {want}",
                        d.name.name,
                        cal.data.len()
                    ),
                )
                .in_vehicle()
                .label(vsp, "calibrated here")
                .help("2-D data is row-major over the first axis: len(axis 1) × len(axis 2) values"),
            );
        }
        if cal.data.iter().chain(cal.axes.iter().flatten()).any(|x| !x.is_finite()) {
            self.err(
                Diagnostic::error(
                    Code::InvalidValue,
                    format!("table `{}` has a non-finite value", d.name.name),
                )
                .in_vehicle()
                .label(vsp, "calibrated here")
                .help("all breakpoints and values must be finite numbers"),
            );
        }
        self.prog.tables[t].data = cal.data.iter().map(|x| x * out_scale).collect();
    }

    /// A table with its axes and data written in the strategy.
    fn bind_inline_table(
        &mut self,
        t: usize,
        d: &ast::TableDecl,
        body: &ast::TableBody,
        scales: &[f64],
        out_scale: f64,
    ) {
        let n_axes = d.axes.len();
        self.prog.tables[t].extrapolate = body.extrapolate.is_some();
        let mut shape_rows = 0;
        for (k, a) in d.axes.iter().enumerate() {
            match body.rows.iter().find(|r| r.key.name == a.name.name) {
                Some(r) => {
                    let vals = self.flat(&r.values, false);
                    let pts: Vec<f64> = vals.iter().map(|(x, _)| x * scales[k]).collect();
                    if let Some(bad) = first_non_increasing(&pts) {
                        self.err(
                            Diagnostic::error(
                                Code::NonMonotonicAxis,
                                format!(
                                    "axis `{}` of table `{}` is not strictly increasing",
                                    a.name.name, d.name.name
                                ),
                            )
                            .label(
                                vals[bad].1,
                                format!("{} does not exceed {}", vals[bad].0, vals[bad - 1].0),
                            )
                            .label(vals[bad - 1].1, "previous breakpoint")
                            .help("breakpoints must be sorted, without duplicates"),
                        );
                    }
                    if pts.is_empty() {
                        self.err(
                            Diagnostic::error(
                                Code::TableShapeMismatch,
                                format!("axis `{}` of table `{}` is empty", a.name.name, d.name.name),
                            )
                            .label(r.values.span, "no breakpoints")
                            .help("give at least one breakpoint"),
                        );
                    }
                    self.prog.tables[t].axes[k].points = pts;
                }
                None => self.err(
                    Diagnostic::error(
                        Code::TableShapeMismatch,
                        format!(
                            "table `{}` gives no breakpoints for axis `{}`",
                            d.name.name, a.name.name
                        ),
                    )
                    .label(body.span, "missing row")
                    .help(format!("add `{} = [ … ];`", a.name.name)),
                ),
            }
        }
        for r in &body.rows {
            if r.key.name != "data" && !d.axes.iter().any(|a| a.name.name == r.key.name) {
                self.err(
                    Diagnostic::error(
                        Code::UnknownName,
                        format!("table `{}` has no axis `{}`", d.name.name, r.key.name),
                    )
                    .label(r.key.span, "not an axis of this table")
                    .help("rows name the axes and `data`"),
                );
            }
        }
        let Some(data) = body.rows.iter().find(|r| r.key.name == "data") else {
            self.err(
                Diagnostic::error(
                    Code::TableShapeMismatch,
                    format!("table `{}` has no `data`", d.name.name),
                )
                .label(body.span, "missing data")
                .help("add `data = [ … ];` (2-D: one inner list per breakpoint of the first axis)"),
            );
            return;
        };
        let vals = self.flat(&data.values, true);
        if n_axes == 2 {
            shape_rows = data
                .values
                .items
                .iter()
                .filter(|x| matches!(x, NumItem::List(_)))
                .count();
        }
        let lens: Vec<usize> = self.prog.tables[t].axes.iter().map(|a| a.points.len()).collect();
        let want: usize = lens.iter().product();
        let nested_ok = n_axes != 2
            || shape_rows == 0
            || (shape_rows == lens[0]
                && data
                    .values
                    .items
                    .iter()
                    .all(|x| matches!(x, NumItem::List(l) if l.items.len() == lens[1])));
        if vals.len() != want || !nested_ok {
            self.err(
                Diagnostic::error(
                    Code::TableShapeMismatch,
                    format!(
                        "table `{}` has {} data values, its axes ({}) need {want}",
                        d.name.name,
                        vals.len(),
                        lens.iter().map(|l| l.to_string()).collect::<Vec<_>>().join(" × ")
                    ),
                )
                .label(data.values.span, format!("{} values", vals.len()))
                .help("2-D data: one inner list per breakpoint of the first axis, each as long as the second axis"),
            );
        }
        self.prog.tables[t].data = vals.iter().map(|(x, _)| x * out_scale).collect();
    }

    fn flat(&mut self, l: &NumList, nested: bool) -> Vec<(f64, Span)> {
        let mut out = Vec::new();
        for it in &l.items {
            match it {
                NumItem::Num(x, sp) => {
                    if !x.is_finite() {
                        self.err(
                            Diagnostic::error(Code::InvalidValue, "number out of range")
                                .label(*sp, "not a finite number")
                                .help("use a smaller number"),
                        );
                    }
                    out.push((*x, *sp));
                }
                NumItem::List(inner) => {
                    if !nested {
                        self.err(
                            Diagnostic::error(Code::TableShapeMismatch, "nested list in an axis")
                                .label(inner.span, "an axis is a flat list")
                                .help("write the breakpoints as `[a, b, c]`"),
                        );
                    }
                    out.extend(self.flat(inner, false));
                }
            }
        }
        out
    }
}

/// Index of the first breakpoint that does not exceed its predecessor.
pub fn first_non_increasing(pts: &[f64]) -> Option<usize> {
    (1..pts.len()).find(|&i| pts[i].partial_cmp(&pts[i - 1]) != Some(std::cmp::Ordering::Greater))
}
