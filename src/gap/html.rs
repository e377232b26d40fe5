//! `--report DIR`: one HTML page with SVG plots (plotters): measured and
//! simulated traces of each run over time, the residual share and the
//! engine-decision disagreement as heat maps over speed × wheel power, the
//! energy error per run before and after, and simulated against measured
//! energy of every run.

use super::report::{Report, TracePlot};
use crate::plot::{err, esc, legend, range, row_labels, svg, Line, Res};
use plotters::prelude::*;
use std::fmt::Write;

const W: u32 = 960;

/// The channel's display unit and the factor from SI.
fn display_unit(channel: &str) -> (&'static str, f64) {
    match channel {
        "battery_power" => ("kW", 1e-3),
        "fuel_rate" | "co2_rate" => ("g/s", 1.0),
        _ => ("", 1.0),
    }
}

/// Measured (black), before (red) and after (blue) over time.
fn trace(t: &TracePlot, out: &mut String) -> Res {
    let (unit, k) = display_unit(&t.channel);
    let line = |label, colour, v: &[f64]| Line {
        label,
        colour,
        values: v.iter().map(|x| x * k).collect(),
    };
    let series = [
        line("measured", BLACK, &t.measured),
        line("model before", RGBColor(214, 39, 40), &t.before),
        line("model after", RGBColor(31, 119, 180), &t.after),
    ];
    crate::plot::lines(
        &series,
        t.dt_s,
        "time (s)",
        &format!("{} ({unit})", t.channel),
        1500,
        out,
    )
}

/// Speed bins of `where` (0-20 … 140-160 km/h) and wheel power bins, in order.
const SPEED_BINS: usize = 8;
const POWER_BINS: [&str; 5] = ["<-20 kW", "-20..0 kW", "0..10 kW", "10..30 kW", ">30 kW"];

/// (speed bin, power bin) of a `where` bin label such as `20-40 km/h × 0..10 kW`.
fn cell_of(bin: &str) -> Option<(usize, usize)> {
    let (v, p) = bin.split_once(" × ")?;
    let lo: f64 = v.split('-').next()?.trim().parse().ok()?;
    let i = ((lo / 20.0).round() as usize).min(SPEED_BINS - 1);
    let j = POWER_BINS.iter().position(|b| *b == p.trim())?;
    Some((i, j))
}

/// A heat map over speed × wheel power: `value` in −1..1 coloured red
/// (positive) or blue (negative), or 0..1 in red only, with its label.
fn heat_map(cells: &[(usize, usize, f64, String)], signed: bool, out: &mut String) -> Res {
    let root = SVGBackend::with_string(out, (W, 300)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let mut c = ChartBuilder::on(&root)
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(80)
        .build_cartesian_2d(0.0..SPEED_BINS as f64, 0.0..POWER_BINS.len() as f64)
        .map_err(err)?;
    let xl = |x: &f64| {
        let i = x.round() as usize;
        if i <= SPEED_BINS {
            format!("{}", i * 20)
        } else {
            String::new()
        }
    };
    let yl = |y: &f64| {
        let j = (y - 0.5).round();
        if (0.0..POWER_BINS.len() as f64).contains(&j) && (y - 0.5 - j).abs() < 1e-6 {
            POWER_BINS[j as usize].to_string()
        } else {
            String::new()
        }
    };
    c.configure_mesh()
        .disable_mesh()
        .x_labels(SPEED_BINS + 1)
        .y_labels(2 * POWER_BINS.len() + 1)
        .x_label_formatter(&xl)
        .y_label_formatter(&yl)
        .x_desc("speed (km/h)")
        .y_desc("wheel power")
        .draw()
        .map_err(err)?;
    let mx = cells.iter().map(|c| c.2.abs()).fold(1e-9, f64::max);
    for (i, j, v, label) in cells {
        let a = (v.abs() / mx).clamp(0.0, 1.0);
        let col = if *v >= 0.0 || !signed {
            RGBColor(214, 39, 40).mix(0.15 + 0.85 * a)
        } else {
            RGBColor(31, 119, 180).mix(0.15 + 0.85 * a)
        };
        let (x, y) = (*i as f64, *j as f64);
        c.draw_series(std::iter::once(Rectangle::new(
            [(x + 0.03, y + 0.05), (x + 0.97, y + 0.95)],
            col.filled(),
        )))
        .map_err(err)?;
        c.draw_series(std::iter::once(Text::new(
            label.clone(),
            (x + 0.08, y + 0.6),
            ("sans-serif", 12).into_font(),
        )))
        .map_err(err)?;
    }
    root.present().map_err(err)?;
    Ok(())
}

/// Energy error per run before (red) and after (blue), %.
fn error_bars(rows: &[(String, Option<f64>, Option<f64>)], out: &mut String) -> Res {
    let h = (40 + 26 * rows.len()) as u32;
    let mx = rows
        .iter()
        .flat_map(|(_, b, a)| [b.unwrap_or(0.0), a.unwrap_or(0.0)])
        .fold(1e-3, |m: f64, e| m.max(e.abs() * 100.0))
        * 1.1;
    let root = SVGBackend::with_string(out, (W, h.max(120))).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let names: Vec<String> = rows.iter().map(|r| r.0.clone()).collect();
    let n = rows.len().max(1);
    let mut c = ChartBuilder::on(&root)
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(220)
        .build_cartesian_2d(-mx..mx, 0.0..n as f64)
        .map_err(err)?;
    let yl = row_labels(&names);
    c.configure_mesh()
        .y_labels(2 * n + 1)
        .y_label_formatter(&yl)
        .x_desc("energy error, (model − measured) / measured (%)")
        .draw()
        .map_err(err)?;
    for (j, (_, b, a)) in rows.iter().enumerate() {
        let y = j as f64;
        for (e, dy, col) in [(b, 0.15, RGBColor(214, 39, 40)), (a, 0.5, RGBColor(31, 119, 180))] {
            if let Some(e) = e {
                let x = e * 100.0;
                c.draw_series(std::iter::once(Rectangle::new(
                    [(0.0f64.min(x), y + dy), (0.0f64.max(x), y + dy + 0.33)],
                    col.filled(),
                )))
                .map_err(err)?;
            }
        }
    }
    root.present().map_err(err)?;
    Ok(())
}

/// Simulated against measured energy of every run, one series per set:
/// on the diagonal the model is right, the dashed lines are ±10 %.
/// One set of runs in the scatter: its label, colour and (measured, simulated) points.
type PointSet<'a> = (&'a str, RGBColor, Vec<(f64, f64)>);

fn energy_scatter(sets: &[PointSet<'_>], unit: &str, out: &mut String) -> Res {
    let all = || sets.iter().flat_map(|(_, _, p)| p.iter().flat_map(|(a, b)| [*a, *b]));
    let (lo, hi) = range(all().chain(std::iter::once(0.0)));
    let root = SVGBackend::with_string(out, (W.min(640), 520)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let mut c = ChartBuilder::on(&root)
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(lo..hi, lo..hi)
        .map_err(err)?;
    c.configure_mesh()
        .x_desc(format!("measured energy per run ({unit})"))
        .y_desc(format!("simulated energy per run ({unit})"))
        .draw()
        .map_err(err)?;
    c.draw_series(LineSeries::new([(lo, lo), (hi, hi)], BLACK.stroke_width(1)))
        .map_err(err)?;
    for k in [0.9, 1.1] {
        c.draw_series(DashedLineSeries::new(
            [(lo, lo * k), (hi, hi * k)],
            4,
            4,
            BLACK.mix(0.4).stroke_width(1),
        ))
        .map_err(err)?;
    }
    for (name, col, pts) in sets {
        let col = *col;
        c.draw_series(pts.iter().map(|(m, s)| Circle::new((*m, *s), 4, col.filled())))
            .map_err(err)?
            .label(*name)
            .legend(move |(x, y)| Circle::new((x + 8, y), 4, col.filled()));
    }
    legend(&mut c)?;
    root.present().map_err(err)?;
    Ok(())
}

/// The page.
pub fn page(r: &Report) -> String {
    let mut s = String::new();
    let _ = write!(
        s,
        "<!doctype html><html><head><meta charset=\"utf-8\"><title>emsc gap: {}</title><style>body{{font-family:sans-serif;max-width:1000px;margin:auto}} pre{{background:#f4f4f4;padding:8px;white-space:pre-wrap}} td,th{{padding:2px 10px;text-align:right}} td{{white-space:nowrap}} table{{border-collapse:collapse}} tr:nth-child(even){{background:#f4f4f4}}</style></head><body>",
        esc(&r.vehicle)
    );
    let _ = write!(s, "<h1>emsc gap — {}</h1><p>{}</p>", esc(&r.vehicle), esc(&r.verdict));
    if !r.oscillating_runs.is_empty() {
        let _ = write!(
            s,
            "<p>Runs whose closed loop oscillates at the step of {} s:</p><ul>",
            r.dt_s
        );
        for o in &r.oscillating_runs {
            let _ = write!(s, "<li>{}</li>", esc(&o.why()));
        }
        s += "</ul>";
    }
    s += "<h2>Traces: measured (black), model before (red) and after (blue) the chosen effects</h2>";
    for t in &r.traces {
        let _ = write!(s, "<h3>{} — {}</h3>", esc(&t.run), esc(&t.channel));
        svg(&mut s, |o| trace(t, o));
    }
    let _ = write!(
        s,
        "<h2>Where: share of the {} residual by speed × wheel power (target runs; red = the model reads low, blue = high)</h2>",
        esc(&r.primary_channel)
    );
    let cells: Vec<_> = r
        .r#where
        .iter()
        .filter(|w| w.channel == r.primary_channel && w.dimension == "speed_x_wheel_power")
        .filter_map(|w| {
            let (i, j) = cell_of(&w.bin)?;
            Some((
                i,
                j,
                w.share_of_error,
                format!(
                    "{:+.0} % (t {:.0} %)",
                    w.share_of_error * 100.0,
                    w.share_of_time * 100.0
                ),
            ))
        })
        .collect();
    svg(&mut s, |o| heat_map(&cells, true, o));
    if let Some(d) = &r.decisions {
        let _ = write!(
            s,
            "<h2>Where the engine decisions differ: disagreement rate per cell (car on {:.0} %, model on {:.0} % of the time)</h2>",
            d.car_on_share * 100.0,
            d.model_on_share * 100.0
        );
        let cells: Vec<_> = d
            .shares
            .iter()
            .filter(|w| w.dimension == "speed_x_wheel_power")
            .filter_map(|w| {
                let (i, j) = cell_of(&w.bin)?;
                Some((
                    i,
                    j,
                    w.disagreement_rate,
                    format!("{:.0} % of the bin", w.disagreement_rate * 100.0),
                ))
            })
            .collect();
        svg(&mut s, |o| heat_map(&cells, false, o));
    }
    if let Some(b) = &r.battery_balance {
        s += "<h2>Battery balance: the gap at the car's battery balance</h2><table>\
              <tr><th>run</th><th>drawn, car</th><th>drawn, model</th><th>worth in fuel</th>\
              <th>marginal engine</th><th>machines</th><th>gap</th><th>at the car's balance</th></tr>";
        for x in &b.runs {
            let _ = write!(
                s,
                "<tr><td>{}</td><td>{:+.0} Wh</td><td>{:+.0} Wh</td><td>{:+.0} Wh</td><td>{:.0} %</td><td>{:.0} %</td><td>{:+.1} %</td><td>{:+.1} %</td></tr>",
                esc(&x.run),
                x.car_drawn_kwh * 1e3,
                x.model_drawn_kwh * 1e3,
                x.fuel_worth_kwh * 1e3,
                x.engine_marginal_eff * 100.0,
                x.machine_eff * 100.0,
                x.gap * 100.0,
                x.gap_at_car_balance * 100.0
            );
        }
        s += "</table>";
    }
    s += "<h2>Energy error per run, before (red) and after (blue)</h2>";
    let rows: Vec<_> = r
        .gap
        .target
        .before
        .per_run
        .iter()
        .zip(&r.gap.target.after.per_run)
        .chain(r.gap.holdout.before.per_run.iter().zip(&r.gap.holdout.after.per_run))
        .map(|(b, a)| (b.run.clone(), b.rel_error, a.rel_error))
        .collect();
    svg(&mut s, |o| error_bars(&rows, o));
    s += "<h2>Simulated against measured energy per run</h2>";
    let pts = |set: &super::report::GapSet| -> Vec<(f64, f64)> {
        set.per_run
            .iter()
            .filter(|x| x.measured_kwh.is_finite() && x.simulated_kwh.is_finite())
            .map(|x| (x.measured_kwh, x.simulated_kwh))
            .collect()
    };
    let mut sets = vec![
        (
            "base runs, after the base fit",
            RGBColor(127, 127, 127),
            pts(&r.base_fit.after),
        ),
        (
            "target, before the effects",
            RGBColor(214, 39, 40),
            pts(&r.gap.target.before),
        ),
        (
            "target, after (cross-fitted)",
            RGBColor(31, 119, 180),
            pts(&r.gap.target.after),
        ),
    ];
    if let Some(f) = &r.gap.holdout.forecast {
        sets.push(("holdout, forecast", RGBColor(44, 160, 44), pts(f)));
    }
    let unit = if r.primary_channel == "battery_power" {
        "kWh at the battery"
    } else {
        "kWh of fuel"
    };
    svg(&mut s, |o| energy_scatter(&sets, unit, o));
    let _ = writeln!(s, "<h2>Summary</h2><pre>{}</pre></body></html>", esc(&r.to_text()));
    s
}

#[cfg(test)]
mod tests {
    #[test]
    fn where_bins_map_to_cells_in_order() {
        assert_eq!(super::cell_of("0-20 km/h × <-20 kW"), Some((0, 0)));
        assert_eq!(super::cell_of("100-120 km/h × 10..30 kW"), Some((5, 3)));
        assert_eq!(super::cell_of("140-160 km/h × >30 kW"), Some((7, 4)));
        assert_eq!(super::cell_of("nonsense"), None);
    }
}
