//! What the HTML reports of `run`, `gap` and `identify` share: escaping,
//! the error type of a plot, the embedding of one SVG plot (a failed plot
//! says so on the page instead of failing the report), padded axis ranges,
//! the legend box and lines over time.

use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use std::fmt::Write;

/// A plot's outcome; the error is plotters' message.
pub type Res = Result<(), String>;

/// A chart with two numeric axes drawn into an SVG string.
pub type Chart<'a, 'b> = ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

pub fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

pub fn err<E: std::fmt::Debug>(e: E) -> String {
    format!("{e:?}")
}

/// Draw one plot with `f` and append its SVG to `out`, or a note that it failed.
pub fn svg(out: &mut String, f: impl FnOnce(&mut String) -> Res) {
    let mut s = String::new();
    match f(&mut s) {
        Ok(()) => out.push_str(&s),
        Err(e) => {
            let _ = write!(out, "<p>(plot failed: {})</p>", esc(&e));
        }
    }
}

/// The finite values' range padded by 4 % (±1 around a single value or none).
pub fn range(xs: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = xs
        .filter(|x| x.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| (a.min(x), b.max(x)));
    if lo >= hi || lo.is_nan() || hi.is_nan() {
        let c = if lo.is_finite() { lo } else { 0.0 };
        return (c - 1.0, c + 1.0);
    }
    let pad = 0.04 * (hi - lo);
    (lo - pad, hi + pad)
}

/// The legend box of the labelled series.
pub fn legend<'b: 'a, 'a>(c: &mut Chart<'a, 'b>) -> Res {
    c.configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(err)
}

/// The label formatter of a horizontal bar chart whose row `j` spans
/// `j..j + 1` on the y axis: `names[j]` at each row's middle, nothing
/// elsewhere (draw the mesh with `y_labels(2 * n + 1)`).
pub fn row_labels(names: &[String]) -> impl Fn(&f64) -> String + '_ {
    move |y: &f64| {
        let j = (y - 0.5).round();
        if j >= 0.0 && (j as usize) < names.len() && (y - 0.5 - j).abs() < 1e-6 {
            names[j as usize].clone()
        } else {
            String::new()
        }
    }
}

/// One line of a chart over time: its values per step, colour and label.
pub struct Line<'a> {
    pub label: &'a str,
    pub colour: RGBColor,
    pub values: Vec<f64>,
}

/// Lines over time (value `i` at x = i·`dx`) on a 960 × 260 chart with
/// labelled axes and a legend, each drawn with at most `max_points` points
/// (a 1 ms run has millions of steps).
pub fn lines(lines: &[Line<'_>], dx: f64, x_desc: &str, y_desc: &str, max_points: usize, out: &mut String) -> Res {
    let n = lines.iter().map(|l| l.values.len()).max().unwrap_or(0).max(2);
    let x1 = (n - 1) as f64 * dx;
    let (y0, y1) = range(lines.iter().flat_map(|l| l.values.iter().copied()));
    let root = SVGBackend::with_string(out, (960, 260)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let mut c = ChartBuilder::on(&root)
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..x1, y0..y1)
        .map_err(err)?;
    c.configure_mesh().x_desc(x_desc).y_desc(y_desc).draw().map_err(err)?;
    let step = (n / max_points.max(1)).max(1);
    for l in lines {
        let colour = l.colour;
        c.draw_series(LineSeries::new(
            (0..l.values.len()).step_by(step).map(|i| (i as f64 * dx, l.values[i])),
            colour.stroke_width(1),
        ))
        .map_err(err)?
        .label(l.label)
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 15, y)], colour.stroke_width(2)));
    }
    legend(&mut c)?;
    root.present().map_err(err)?;
    Ok(())
}
