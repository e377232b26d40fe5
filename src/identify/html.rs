//! `emsc identify --report DIR`: one HTML page with SVG plots (plotters):
//! engine on/off in the speed × wheel-torque plane with the fitted
//! threshold curves, each free table before and after, SOC over time with
//! the engine state, and the agreement per speed × wheel-power cell.

use super::pictures::{Pictures, RunSamples, Sample, TableCurves};
use super::{Agreement, Report};
use crate::plot::{err, esc, legend, range, svg, Chart, Res};
use plotters::prelude::*;
use std::fmt::Write;

const W: u32 = 900;

/// A unit as a label suffix (" km/h"; nothing for a plain number).
fn unit_suffix(u: &str) -> String {
    if u.is_empty() || u == "1" {
        String::new()
    } else {
        format!(" {u}")
    }
}

const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(23, 190, 207),
];

/// Engine on/off of the held-out runs (or the fitting runs without any)
/// over (`x`, speed), with the replica's disagreements marked; `overlay`
/// draws the fitted thresholds on the chart (x range and speed top given).
fn plane(
    p: &Pictures,
    out: &mut String,
    x_desc: &str,
    x: impl Fn(&Sample) -> f64,
    x_clamp: (f64, f64),
    overlay: impl FnOnce(&mut Chart<'_, '_>, (f64, f64), f64) -> Res,
) -> Res {
    let held: Vec<&RunSamples> = p.runs.iter().filter(|r| r.set == "holdout").collect();
    let runs: Vec<&RunSamples> = if held.is_empty() { p.runs.iter().collect() } else { held };
    let pts: Vec<_> = runs
        .iter()
        .flat_map(|r| r.samples.iter())
        .filter(|s| s.v_kmh > 0.5)
        .collect();
    let (x0, x1) = range(pts.iter().map(|s| x(s).clamp(x_clamp.0, x_clamp.1)));
    let (_, y1) = range(pts.iter().map(|s| s.v_kmh));
    let root = SVGBackend::with_string(out, (W, 480)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let mut c = ChartBuilder::on(&root)
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(55)
        .build_cartesian_2d(x0..x1, 0.0..y1)
        .map_err(err)?;
    c.configure_mesh()
        .x_desc(x_desc)
        .y_desc("speed (km/h)")
        .draw()
        .map_err(err)?;
    let on = RGBColor(214, 39, 40);
    let off = RGBColor(44, 160, 44);
    c.draw_series(pts.iter().map(|s| {
        let col = if s.log_on { on } else { off };
        Circle::new((x(s).clamp(x0, x1), s.v_kmh), 2, col.mix(0.5).filled())
    }))
    .map_err(err)?
    .label("log: engine on (red) / off (green)")
    .legend(move |(x, y)| Circle::new((x, y), 3, on.filled()));
    c.draw_series(
        pts.iter()
            .filter(|s| s.log_on != s.replica_on)
            .map(|s| Cross::new((x(s).clamp(x0, x1), s.v_kmh), 3, BLACK.stroke_width(1))),
    )
    .map_err(err)?
    .label("identified replica disagrees")
    .legend(|(x, y)| Cross::new((x, y), 3, BLACK));
    overlay(&mut c, (x0, x1), y1)?;
    legend(&mut c)?;
    root.present().map_err(err)?;
    Ok(())
}

/// A fitted line of a plot, in the palette's `k`-th colour.
fn fitted_line(c: &mut Chart<'_, '_>, k: usize, line: Vec<(f64, f64)>, label: String) -> Res {
    let col = PALETTE[k % PALETTE.len()];
    c.draw_series(LineSeries::new(line, col.stroke_width(2)))
        .map_err(err)?
        .label(label)
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 15, y)], col.stroke_width(2)));
    Ok(())
}

/// The plane over wheel torque, with the fitted tables of speed over torque.
fn decision_plane(p: &Pictures, out: &mut String) -> Res {
    plane(
        p,
        out,
        "wheel torque request (N·m)",
        |s| s.trq_nm,
        (-1500.0, 3500.0),
        |c, _, _| {
            let speed_over_torque = p
                .tables
                .iter()
                .filter(|t| t.out_unit == "km/h" && t.axis_units.first().map(|u| u.as_str()) == Some("Nm"));
            let curves =
                speed_over_torque.flat_map(|t| curves_over_first(t).into_iter().map(move |(l, line)| (t, l, line)));
            for (k, (t, label, line)) in curves.enumerate() {
                fitted_line(c, k, line, format!("{} {label} (fitted)", t.name))?;
            }
            Ok(())
        },
    )
}

/// The plane over wheel power, with the fitted power thresholds (kW
/// params, vertical) and speed thresholds (km/h params, horizontal).
fn power_plane(p: &Pictures, out: &mut String) -> Res {
    plane(
        p,
        out,
        "wheel power request (kW)",
        |s| s.p_kw,
        (-80.0, 120.0),
        |c, (x0, x1), y1| {
            let lines = p.params.iter().filter(|q| q.unit == "kW" || q.unit == "km/h");
            for (k, q) in lines.enumerate() {
                let line = if q.unit == "kW" {
                    vec![(q.fitted, 0.0), (q.fitted, y1)]
                } else {
                    vec![(x0, q.fitted), (x1, q.fitted)]
                };
                let label = format!("{} = {} {} (fitted)", q.name, super::emit::short(q.fitted), q.unit);
                fitted_line(c, k, line, label)?;
            }
            Ok(())
        },
    )
}

/// A labelled curve of a plot.
type Curve = (String, Vec<(f64, f64)>);

/// For a table whose first axis is the x of the plane: one fitted curve per
/// value of the second axis (one curve for a 1-D table).
fn curves_over_first(t: &TableCurves) -> Vec<Curve> {
    let a = &t.axes[0];
    match t.axes.len() {
        1 => vec![(String::new(), a.iter().copied().zip(t.fitted.iter().copied()).collect())],
        2 => {
            let b = &t.axes[1];
            (0..b.len())
                .map(|j| {
                    let line = (0..a.len()).map(|i| (a[i], t.fitted[i * b.len() + j])).collect();
                    (
                        format!("{}={}{}", t.axis_names[1], b[j], unit_suffix(&t.axis_units[1])),
                        line,
                    )
                })
                .collect()
        }
        _ => Vec::new(),
    }
}

/// A free table before (dashed grey) and after (colour), over its last
/// axis, one line per value of the first axis of a 2-D table; identified
/// cells are dots.
fn table_plot(t: &TableCurves, out: &mut String) -> Res {
    let last = t.axes.len() - 1;
    let xs = &t.axes[last];
    let rows = if t.axes.len() == 2 { t.axes[0].len() } else { 1 };
    let (x0, x1) = range(xs.iter().copied());
    let (y0, y1) = range(t.prior.iter().chain(&t.fitted).copied());
    let root = SVGBackend::with_string(out, (W, 360)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let mut c = ChartBuilder::on(&root)
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(55)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(err)?;
    c.configure_mesh()
        .x_desc(format!("{} ({})", t.axis_names[last], t.axis_units[last]))
        .y_desc(format!("{} ({})", t.name, t.out_unit))
        .draw()
        .map_err(err)?;
    let n = xs.len();
    for r in 0..rows {
        let col = PALETTE[r % PALETTE.len()];
        let at = |d: &[f64], i: usize| d[r * n + i];
        let prior: Vec<(f64, f64)> = (0..n).map(|i| (xs[i], at(&t.prior, i))).collect();
        c.draw_series(DashedLineSeries::new(prior, 4, 3, RGBColor(150, 150, 150).into()))
            .map_err(err)?;
        let fitted: Vec<(f64, f64)> = (0..n).map(|i| (xs[i], at(&t.fitted, i))).collect();
        let label = if rows > 1 {
            format!("{}={}{}", t.axis_names[0], t.axes[0][r], unit_suffix(&t.axis_units[0]))
        } else {
            "fitted".into()
        };
        c.draw_series(LineSeries::new(fitted, col.stroke_width(2)))
            .map_err(err)?
            .label(label)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 15, y)], col.stroke_width(2)));
        c.draw_series(
            (0..n)
                .filter(|&i| t.identified[r * n + i])
                .map(|i| Circle::new((xs[i], at(&t.fitted, i)), 4, col.filled())),
        )
        .map_err(err)?;
    }
    legend(&mut c)?;
    root.present().map_err(err)?;
    Ok(())
}

/// SOC over time with the log's engine-on steps, and the fitted SOC params.
fn soc_plot(r: &RunSamples, lines: &[(String, f64)], out: &mut String) -> Res {
    let s = &r.samples;
    let (t0, t1) = range(s.iter().map(|x| x.t_s));
    let (y0, y1) = range(s.iter().map(|x| x.soc_pct).chain(lines.iter().map(|l| l.1)));
    let root = SVGBackend::with_string(out, (W, 260)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let mut c = ChartBuilder::on(&root)
        .margin(12)
        .x_label_area_size(35)
        .y_label_area_size(55)
        .build_cartesian_2d(t0..t1, y0..y1)
        .map_err(err)?;
    c.configure_mesh()
        .x_desc("time (s)")
        .y_desc("SOC (%)")
        .draw()
        .map_err(err)?;
    let band = RGBColor(214, 39, 40).mix(0.15);
    c.draw_series(
        s.windows(2)
            .filter(|w| w[0].log_on)
            .map(|w| Rectangle::new([(w[0].t_s, y0), (w[1].t_s, y1)], band.filled())),
    )
    .map_err(err)?
    .label("engine on (log)")
    .legend(move |(x, y)| Rectangle::new([(x, y - 4), (x + 12, y + 4)], band.filled()));
    c.draw_series(LineSeries::new(
        s.iter().map(|x| (x.t_s, x.soc_pct)),
        BLACK.stroke_width(1),
    ))
    .map_err(err)?
    .label("SOC")
    .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 15, y)], BLACK));
    for (k, (name, v)) in lines.iter().enumerate() {
        let col = PALETTE[k % PALETTE.len()];
        c.draw_series(LineSeries::new(vec![(t0, *v), (t1, *v)], col.stroke_width(2)))
            .map_err(err)?
            .label(format!("{name} (fitted)"))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 15, y)], col.stroke_width(2)));
    }
    legend(&mut c)?;
    root.present().map_err(err)?;
    Ok(())
}

/// Agreement per speed × wheel-power cell as a heat map (red 50 % … green 100 %).
fn heat_map(a: &Agreement, out: &mut String) -> Res {
    let vs = super::metrics::SPEED_EDGES_KMH;
    let ps = super::metrics::POWER_EDGES_KW;
    let root = SVGBackend::with_string(out, (W, 340)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let nv = vs.len() + 1;
    let np = ps.len() + 1;
    let mut c = ChartBuilder::on(&root)
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..nv as f64, 0.0..np as f64)
        .map_err(err)?;
    // Ticks sit on the cell edges, labelled with the edge values.
    let edge = |i: usize, e: &[f64]| {
        if i >= 1 && i <= e.len() {
            format!("{}", e[i - 1])
        } else {
            String::new()
        }
    };
    c.configure_mesh()
        .disable_mesh()
        .x_labels(nv + 1)
        .y_labels(np + 1)
        .x_label_formatter(&|x| edge(x.round() as usize, &vs))
        .y_label_formatter(&|y| edge(y.round() as usize, &ps))
        .x_desc("speed (km/h)")
        .y_desc("wheel power request (kW)")
        .draw()
        .map_err(err)?;
    let index = |lo: f64, edges: &[f64]| {
        if lo == f64::NEG_INFINITY {
            0
        } else {
            edges.iter().position(|e| *e == lo).map(|i| i + 1).unwrap_or(0)
        }
    };
    for cell in &a.cells {
        let (i, j) = (index(cell.v_lo_kmh, &vs), index(cell.p_lo_kw, &ps));
        let g = ((cell.agreement - 0.5) / 0.5).clamp(0.0, 1.0);
        let col = RGBColor((255.0 * (1.0 - g)) as u8, (200.0 * g + 40.0) as u8, 60);
        c.draw_series(std::iter::once(Rectangle::new(
            [(i as f64 + 0.03, j as f64 + 0.03), (i as f64 + 0.97, j as f64 + 0.97)],
            col.filled(),
        )))
        .map_err(err)?;
        c.draw_series(std::iter::once(Text::new(
            format!("{:.0} % (n={})", 100.0 * cell.agreement, cell.samples),
            (i as f64 + 0.08, j as f64 + 0.6),
            ("sans-serif", 12).into_font(),
        )))
        .map_err(err)?;
    }
    root.present().map_err(err)?;
    Ok(())
}

fn bias(x: Option<f64>) -> String {
    x.map(|x| format!("{x:+.1} s")).unwrap_or_else(|| "n/a".into())
}

fn agreement_row(out: &mut String, label: &str, a: &Agreement, tree: Option<f64>) {
    let t = tree.map(|x| format!("{:.1} %", 100.0 * x)).unwrap_or_default();
    let _ = write!(
        out,
        "<tr><td>{}</td><td>{:.1} %</td><td>{:.3}</td><td>{}/{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
        esc(label),
        100.0 * a.engine_on_agreement,
        a.engine_on_f1,
        a.starts.matched,
        a.starts.logged,
        a.starts
            .median_abs_s
            .map(|x| format!("{x:.1} s"))
            .unwrap_or_else(|| "n/a".into()),
        bias(a.starts.mean_s),
        bias(a.stops.mean_s),
        t
    );
}

/// The page.
pub fn page(r: &Report, p: &Pictures) -> String {
    let mut s = String::new();
    let _ = write!(
        s,
        "<!doctype html><html><head><meta charset=\"utf-8\"><title>emsc identify: {}</title><style>body{{font-family:sans-serif;max-width:960px;margin:auto}} table{{border-collapse:collapse}} td,th{{border:1px solid #ccc;padding:2px 6px;text-align:right}} td:first-child{{text-align:left}}</style></head><body>",
        esc(&r.strategy)
    );
    let _ = write!(
        s,
        "<h1>emsc identify — {} on {}</h1><p>fitted on {}; held out: {}</p>",
        esc(&r.strategy),
        esc(&r.vehicle),
        esc(&r.fit_runs.join(", ")),
        esc(&if r.holdout_runs.is_empty() && r.held_windows.is_empty() {
            "nothing".to_string()
        } else {
            let mut v = r.holdout_runs.clone();
            v.extend(r.held_windows.iter().map(|(a, b)| {
                if b.is_finite() {
                    format!("{a}–{b} s of the fitting runs")
                } else {
                    format!("{a} s to the end of the fitting runs")
                }
            }));
            v.join(", ")
        })
    );
    s += "<h2>Engine-on agreement (outside ±1 s of the log's starts and stops)</h2><table><tr><th></th><th>agreement</th><th>F1</th><th>starts matched</th><th>median start error</th><th>start bias</th><th>stop bias</th><th>depth-4 tree</th></tr>";
    agreement_row(&mut s, "fit runs, prior", &r.fit_prior, None);
    agreement_row(&mut s, "fit runs, identified", &r.fit_identified, Some(r.baseline.fit));
    if let (Some(a), Some(b)) = (&r.held_windows_prior, &r.held_windows_identified) {
        agreement_row(&mut s, "held-out windows, prior", a, None);
        agreement_row(&mut s, "held-out windows, identified", b, r.baseline.held_windows);
    }
    if let (Some(a), Some(b)) = (&r.holdout_prior, &r.holdout_identified) {
        agreement_row(&mut s, "held-out runs, prior", a, None);
        agreement_row(&mut s, "held-out runs, identified", b, r.baseline.holdout);
    }
    s += "</table><h2>Values</h2><table><tr><th>value</th><th>prior</th><th>identified</th><th>fits as well (decision, split threshold) / ± standard error (split)</th><th>unit</th><th>role</th></tr>";
    for entry in super::listing::listing(&r.values) {
        let v = match entry {
            super::listing::Listed::One(v) => v,
            super::listing::Listed::Kept { table, cells } => {
                let _ = write!(
                    s,
                    "<tr><td colspan=\"5\"><details><summary>{} — {} cells these runs do not identify: prior kept ({})</summary>{}</details></td><td>Unidentified</td></tr>",
                    esc(table),
                    cells.len(),
                    esc(&cells[0].unit),
                    esc(&super::listing::cell_labels(&cells).join("; "))
                );
                continue;
            }
        };
        let _ = write!(
            s,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{:?}{}</td></tr>",
            esc(&v.name),
            super::emit::short(v.prior),
            super::emit::short(v.fitted),
            match (v.std_error(), v.plausible) {
                (Some(se), _) => format!("± {}", super::emit::short(se)),
                (None, Some((a, b))) => format!(
                    "{}…{}{}",
                    super::emit::short(a),
                    super::emit::short(b),
                    esc(&super::trading(&v.trades_with))
                ),
                (None, None) => String::new(),
            } + &v
                .run_spread
                .map(|d| format!(" (cross-fit ±{})", super::emit::short(d)))
                .unwrap_or_default(),
            esc(&v.unit),
            v.role,
            if v.at_bound { " (at a bound)" } else { "" }
        );
    }
    s += "</table>";
    if !r.first_guesses.is_empty() {
        s += "<h2>First guesses the search started from (read off the fitting runs)</h2><table><tr><th>value</th><th>guess</th><th>from</th></tr>";
        for g in &r.first_guesses {
            let _ = write!(
                s,
                "<tr><td>{}</td><td>{}</td><td>{}</td></tr>",
                esc(&g.name),
                esc(&super::listing::guess_values(g)),
                esc(&g.source)
            );
        }
        s += "</table>";
    }
    s += "<p>Plots of engine on/off show the held-out runs (without any: every run); red = engine on in the log, green = off, × = the identified replica decides otherwise.</p><h2>Engine on/off over speed × wheel torque request, with the fitted threshold tables</h2>";
    svg(&mut s, |o| decision_plane(p, o));
    s += "<h2>Engine on/off over speed × wheel power request, with the fitted speed and power thresholds</h2>";
    svg(&mut s, |o| power_plane(p, o));
    for t in &p.tables {
        let _ = write!(s, "<h2>Table {} before (grey, dashed) and after</h2>", esc(&t.name));
        svg(&mut s, |o| table_plot(t, o));
    }
    let soc_lines: Vec<(String, f64)> = p
        .params
        .iter()
        .filter(|q| q.unit == "%")
        .map(|q| (q.name.clone(), q.fitted))
        .collect();
    for run in &p.runs {
        if run.samples.iter().all(|x| x.soc_pct == 0.0) {
            continue;
        }
        let _ = write!(s, "<h2>SOC — {} ({})</h2>", esc(&run.name), run.set);
        svg(&mut s, |o| soc_plot(run, &soc_lines, o));
    }
    let (label, a) = match (&r.holdout_identified, &r.held_windows_identified) {
        (Some(a), _) => ("held-out runs", a),
        (None, Some(a)) => ("held-out windows", a),
        _ => ("fit runs", &r.fit_identified),
    };
    let _ = write!(s, "<h2>Agreement of the identified strategy per cell ({label})</h2>");
    svg(&mut s, |o| heat_map(a, o));
    s += "</body></html>\n";
    s
}
