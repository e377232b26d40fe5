//! What the HTML reports of `gap` and `identify` share: escaping, the
//! error type of a plot, the embedding of one SVG plot (a failed plot says
//! so on the page instead of failing the report), padded axis ranges and
//! the legend box.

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
