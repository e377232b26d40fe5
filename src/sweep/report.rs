//! `summary.html` of a sweep: the trade-off scatters (CO2 against |ΔSOC| and
//! against engine starts) with the Pareto front marked, each point's case,
//! swept values and figures on hover, and the front's cases as a table.
//! Built from the JSON Lines rows, so a merged sweep gets the same page.

use crate::plot::{err, esc, range, svg, Res};
use plotters::prelude::*;
use serde_json::Value;
use std::fmt::Write;

/// One case that ran, as the charts need it.
struct Point {
    case: u64,
    co2: f64,
    d_soc: f64,
    starts: f64,
    /// Hover text: the case, its swept values and its figures.
    title: String,
}

fn points(rows: &[Value], params: &[String], tables: &[String]) -> Vec<Point> {
    rows.iter()
        .filter_map(|r| {
            let s = r.get("summary").filter(|s| !s.is_null())?;
            let f = |k: &str| s.get(k).and_then(Value::as_f64);
            let (co2, soc0, soc1, starts) = (
                f("co2_g_per_km")?,
                f("soc_start_pct")?,
                f("soc_end_pct")?,
                f("engine_starts")?,
            );
            let mut title = format!(
                "case {} · {} · {}",
                r["case"],
                r["vehicle"].as_str().unwrap_or(""),
                r["cycle"].as_str().unwrap_or("")
            );
            for p in params {
                let _ = write!(title, "\n{p} = {}", r["params"][p]);
            }
            for t in tables {
                let _ = write!(title, "\n{t} × {}", r["table_scales"][t]);
            }
            let _ = write!(
                title,
                "\nCO2 {co2:.1} g/km, ΔSOC {:+.2} points, {starts} engine starts",
                soc1 - soc0
            );
            Some(Point {
                case: r["case"].as_u64().unwrap_or(0),
                co2,
                d_soc: soc1 - soc0,
                starts,
                title,
            })
        })
        .filter(|p| p.co2.is_finite() && p.d_soc.is_finite())
        .collect()
}

/// Indices of the points no other point beats in both `x` and `y` (both
/// minimised), in order of `x`.
fn pareto(pts: &[Point], x: impl Fn(&Point) -> f64, y: impl Fn(&Point) -> f64) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..pts.len()).collect();
    idx.sort_by(|&a, &b| {
        x(&pts[a])
            .total_cmp(&x(&pts[b]))
            .then(y(&pts[a]).total_cmp(&y(&pts[b])))
            .then(pts[a].case.cmp(&pts[b].case))
    });
    let mut best = f64::INFINITY;
    idx.into_iter()
        .filter(|&i| {
            let keep = y(&pts[i]) < best;
            if keep {
                best = y(&pts[i]);
            }
            keep
        })
        .collect()
}

/// A scatter of every point, the front in red, joined; each point a circle
/// with its `<title>` (the browser shows it on hover).
fn scatter(
    pts: &[Point],
    front: &[usize],
    x: &dyn Fn(&Point) -> f64,
    y: &dyn Fn(&Point) -> f64,
    x_desc: &str,
    out: &mut String,
) -> Res {
    let (x0, x1) = range(pts.iter().map(x));
    let (y0, y1) = range(pts.iter().map(y));
    let mut px = Vec::with_capacity(pts.len());
    {
        let root = SVGBackend::with_string(out, (960, 420)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let mut c = ChartBuilder::on(&root)
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(err)?;
        c.configure_mesh()
            .x_desc(x_desc)
            .y_desc("CO2, g/km")
            .draw()
            .map_err(err)?;
        c.draw_series(LineSeries::new(
            front.iter().map(|&i| (x(&pts[i]), y(&pts[i]))),
            RED.stroke_width(1),
        ))
        .map_err(err)?;
        px.extend(pts.iter().map(|p| c.backend_coord(&(x(p), y(p)))));
        root.present().map_err(err)?;
    }
    // The points with their hover text, drawn over the chart.
    let Some(end) = out.rfind("</svg>") else {
        return Err("no SVG end tag".into());
    };
    let mut dots = String::new();
    for (i, (p, (cx, cy))) in pts.iter().zip(&px).enumerate() {
        let on = front.contains(&i);
        let _ = write!(
            dots,
            "<circle cx=\"{cx}\" cy=\"{cy}\" r=\"{}\" fill=\"{}\" fill-opacity=\"0.7\"><title>{}</title></circle>",
            if on { 4.0 } else { 2.5 },
            if on { "#d62728" } else { "#1f77b4" },
            esc(&p.title)
        );
    }
    out.insert_str(end, &dots);
    Ok(())
}

/// The page.
pub fn page(rows: &[Value], params: &[String], tables: &[String]) -> String {
    let pts = points(rows, params, tables);
    let failed = rows.len() - pts.len();
    let mut s = String::new();
    let _ = write!(
        s,
        "<!doctype html><html><head><meta charset=\"utf-8\"><title>emsc sweep</title><style>body{{font-family:sans-serif;max-width:1000px;margin:auto}} table{{border-collapse:collapse}} td,th{{border:1px solid #ccc;padding:2px 6px;text-align:right}}</style></head><body><h1>emsc sweep: {} cases</h1><p>{} ran, {failed} without a result (their rows hold the error). Each point is a case; hover shows its swept values and figures. Red: the Pareto front (no other case has both less CO2 and less of the other figure).</p>",
        rows.len(),
        pts.len()
    );
    let abs_dsoc = |p: &Point| p.d_soc.abs();
    let co2 = |p: &Point| p.co2;
    let starts = |p: &Point| p.starts;
    let front_soc = pareto(&pts, abs_dsoc, co2);
    let front_starts = pareto(&pts, starts, co2);
    s.push_str("<h2>CO2 against |ΔSOC|</h2>");
    svg(&mut s, |o| {
        scatter(&pts, &front_soc, &abs_dsoc, &co2, "|ΔSOC|, percentage points", o)
    });
    s.push_str("<h2>CO2 against engine starts</h2>");
    svg(&mut s, |o| {
        scatter(&pts, &front_starts, &starts, &co2, "engine starts", o)
    });
    s.push_str("<h2>The front of CO2 against |ΔSOC|</h2><table><tr><th>case</th>");
    for p in params {
        let _ = write!(s, "<th>{}</th>", esc(p));
    }
    for t in tables {
        let _ = write!(s, "<th>{} ×</th>", esc(t));
    }
    s.push_str("<th>CO2, g/km</th><th>ΔSOC, points</th><th>engine starts</th></tr>");
    for &i in &front_soc {
        let p = &pts[i];
        let row = rows.iter().find(|r| r["case"].as_u64() == Some(p.case));
        let _ = write!(s, "<tr><td>{}</td>", p.case);
        for k in params {
            let _ = write!(
                s,
                "<td>{}</td>",
                row.map(|r| r["params"][k].to_string()).unwrap_or_default()
            );
        }
        for k in tables {
            let _ = write!(
                s,
                "<td>{}</td>",
                row.map(|r| r["table_scales"][k].to_string()).unwrap_or_default()
            );
        }
        let _ = write!(
            s,
            "<td>{:.1}</td><td>{:+.2}</td><td>{}</td></tr>",
            p.co2, p.d_soc, p.starts
        );
    }
    s.push_str("</table></body></html>\n");
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(case: u64, co2: f64, d_soc: f64) -> Point {
        Point {
            case,
            co2,
            d_soc,
            starts: 0.0,
            title: String::new(),
        }
    }

    #[test]
    fn the_front_holds_the_cases_nothing_beats_in_both() {
        // (|ΔSOC|, CO2): 1 is beaten by 0 in both, 3 by 2.
        let pts = vec![
            p(0, 130.0, 0.5),
            p(1, 140.0, 0.8),
            p(2, 120.0, 2.0),
            p(3, 125.0, 2.5),
            p(4, 150.0, 0.1),
        ];
        let front = pareto(&pts, |p| p.d_soc.abs(), |p| p.co2);
        assert_eq!(front.iter().map(|&i| pts[i].case).collect::<Vec<_>>(), vec![4, 0, 2]);
    }
}
