//! `emsc run --report FILE.html`: one HTML page with what an engineer looks
//! at first in a run: speed against the cycle, SOC, engine and machine
//! torque, the modes, cumulative fuel and battery energy, and the summary.

use crate::plot::{err, esc, range, row_labels, svg, Line, Res};
use crate::sim::summary::Summary;
use crate::sim::trace::{col, MachinePair, Trace};
use plotters::prelude::*;
use std::fmt::Write;

const W: u32 = 960;
/// Most points a line is drawn with (a 1 ms run has millions of steps).
const MAX_POINTS: usize = 3000;

const BLUE: RGBColor = RGBColor(31, 119, 180);
const RED: RGBColor = RGBColor(214, 39, 40);
const GREEN: RGBColor = RGBColor(44, 160, 44);
const GREY: RGBColor = RGBColor(127, 127, 127);
const PURPLE: RGBColor = RGBColor(148, 103, 189);

/// Lines over time (min) with a labelled value axis.
fn chart(lines: &[Line<'_>], dt_s: f64, y_desc: &str, out: &mut String) -> Res {
    crate::plot::lines(lines, dt_s / 60.0, "time (min)", y_desc, MAX_POINTS, out)
}

/// Time share of each mode as horizontal bars, %.
fn modes(s: &Summary, out: &mut String) -> Res {
    let rows: Vec<(&String, f64)> = s
        .time_share
        .iter()
        .filter(|(_, x)| **x > 0.0)
        .map(|(m, x)| (m, *x))
        .collect();
    let n = rows.len().max(1);
    let root = SVGBackend::with_string(out, (W, (40 + 24 * n) as u32)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let mut c = ChartBuilder::on(&root)
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(120)
        .build_cartesian_2d(0.0..100.0, 0.0..n as f64)
        .map_err(err)?;
    let names: Vec<String> = rows.iter().map(|(m, _)| m.to_string()).collect();
    let yl = row_labels(&names);
    c.configure_mesh()
        .y_labels(2 * n + 1)
        .y_label_formatter(&yl)
        .x_desc("share of the time (%)")
        .draw()
        .map_err(err)?;
    for (j, (_, x)) in rows.iter().enumerate() {
        let y = j as f64;
        c.draw_series(std::iter::once(Rectangle::new(
            [(0.0, y + 0.2), (x * 100.0, y + 0.8)],
            BLUE.filled(),
        )))
        .map_err(err)?;
    }
    root.present().map_err(err)?;
    Ok(())
}

/// Running sum of `rate` × dt.
fn cumulative(rate: &[f64], dt_s: f64, scale: f64) -> Vec<f64> {
    let mut acc = 0.0;
    rate.iter()
        .map(|r| {
            acc += r * dt_s * scale;
            acc
        })
        .collect()
}

/// The start of a report page with its title (escaped here).
fn head(title: &str) -> String {
    format!(
        "<!doctype html><html><head><meta charset=\"utf-8\"><title>{}</title><style>body{{font-family:sans-serif;max-width:1000px;margin:auto}} pre{{background:#f4f4f4;padding:8px;white-space:pre-wrap}}</style></head><body>",
        esc(title)
    )
}

/// The page for one run. `trace` must hold the run's steps.
pub fn page(s: &Summary, trace: &Trace) -> String {
    let dt = s.dt_s;
    let mut out = head(&format!("emsc run: {} on {}", s.vehicle, s.cycle));
    let _ = write!(
        out,
        "<h1>emsc run — {} on {}</h1><p>{:.3} km in {:.0} s at dt {} s: fuel {:.1} g ({:.2} l/100 km, CO2 {:.1} g/km), SOC {:.1} → {:.1} %, {} engine starts.</p>",
        esc(&s.vehicle),
        esc(&s.cycle),
        s.distance_km,
        s.duration_s,
        s.dt_s,
        s.fuel_g,
        s.fuel_l_per_100km,
        s.co2_g_per_km,
        s.soc_start_pct,
        s.soc_end_pct,
        s.engine_starts
    );
    trace_charts(&mut out, trace, dt, Some(s), usize::MAX);
    let _ = writeln!(out, "<h2>Summary</h2><pre>{}</pre></body></html>", esc(&s.to_text()));
    out
}

/// The charts of a trace: speed, SOC, torque split, the modes (with a
/// summary), cumulative fuel and battery energy.
fn trace_charts(out: &mut String, trace: &Trace, dt: f64, summary: Option<&Summary>, rows: usize) {
    let c = |k: usize| trace.column(k)[..rows.min(trace.n)].to_vec();
    *out += "<h2>Speed: the cycle and the car</h2>";
    svg(out, |o| {
        chart(
            &[
                Line {
                    label: "target",
                    colour: GREY,
                    values: c(col::TARGET_SPEED_KMH),
                },
                Line {
                    label: "vehicle",
                    colour: BLUE,
                    values: c(col::SPEED_KMH),
                },
            ],
            dt,
            "speed (km/h)",
            o,
        )
    });
    *out += "<h2>State of charge</h2>";
    svg(out, |o| {
        chart(
            &[
                Line {
                    label: "displayed SOC",
                    colour: GREEN,
                    values: c(col::SOC_PCT),
                },
                Line {
                    label: "true SOC",
                    colour: GREY,
                    values: c(col::SOC_TRUE_PCT),
                },
            ],
            dt,
            "SOC (%)",
            o,
        )
    });
    *out += "<h2>Torque split</h2>";
    let mut torques = vec![Line {
        label: "engine",
        colour: RED,
        values: c(col::ENGINE_TORQUE_NM),
    }];
    match trace.machines.pair {
        MachinePair::Both => {
            torques.push(Line {
                label: "P0 machine",
                colour: GREEN,
                values: c(col::P0_TORQUE_NM),
            });
            torques.push(Line {
                label: "P2 machine",
                colour: BLUE,
                values: c(col::P2_TORQUE_NM),
            });
        }
        MachinePair::Single { p2 } => torques.push(Line {
            label: if p2 { "P2 machine" } else { "P0 machine" },
            colour: BLUE,
            values: c(if p2 { col::P2_TORQUE_NM } else { col::P0_TORQUE_NM }),
        }),
    }
    if trace.machines.p3 {
        torques.push(Line {
            label: "P3 machine",
            colour: PURPLE,
            values: c(col::P3_TORQUE_NM),
        });
    }
    if trace.machines.p4 {
        torques.push(Line {
            label: "P4 e-axle",
            colour: GREY,
            values: c(col::P4_TORQUE_NM),
        });
    }
    svg(out, |o| chart(&torques, dt, "shaft torque (N·m)", o));
    if let Some(s) = summary {
        *out += "<h2>Modes</h2>";
        svg(out, |o| modes(s, o));
    }
    *out += "<h2>Cumulative fuel and battery energy</h2>";
    svg(out, |o| {
        chart(
            &[Line {
                label: "fuel (g)",
                colour: RED,
                values: cumulative(&c(col::FUEL_RATE_GPS), dt, 1.0),
            }],
            dt,
            "fuel since the start (g)",
            o,
        )
    });
    svg(out, |o| {
        chart(
            &[Line {
                label: "battery energy used (kWh, discharge +)",
                colour: BLUE,
                values: c(col::BATTERY_ENERGY_USED_KWH),
            }],
            dt,
            "battery energy used (kWh)",
            o,
        )
    });
}

/// One value per cycle of the CD test as vertical bars (cycle 1, 2, …);
/// the cycles after the break-off drawn grey.
fn cycle_bars(values: &[f64], n_cd: usize, y_desc: &str, out: &mut String) -> Res {
    let n = values.len().max(1);
    let (y0, y1) = range(values.iter().copied().chain([0.0]));
    let root = SVGBackend::with_string(out, (W, 240)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let mut c = ChartBuilder::on(&root)
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(60)
        .build_cartesian_2d(0.5..n as f64 + 0.5, y0..y1)
        .map_err(err)?;
    c.configure_mesh()
        .x_labels(n + 1)
        .x_label_formatter(&|x| format!("{x:.0}"))
        .x_desc("CD cycle")
        .y_desc(y_desc)
        .draw()
        .map_err(err)?;
    for (j, v) in values.iter().enumerate() {
        let x = (j + 1) as f64;
        let colour = if j < n_cd { BLUE } else { GREY };
        c.draw_series(std::iter::once(Rectangle::new(
            [(x - 0.3, 0.0), (x + 0.3, *v)],
            colour.filled(),
        )))
        .map_err(err)?;
    }
    root.present().map_err(err)?;
    Ok(())
}

/// The page of a WLTP OVC procedure: the UF-weighted result, one bar per
/// CD cycle (CO2, electric energy, end SOC, utility factor), the CD test's
/// and the CS test's traces, and the report's text.
pub fn ovc_page(o: &crate::sim::wltp::OvcRun) -> String {
    let r = &o.report;
    let mut out = head(&format!("emsc WLTP OVC: {} on {}", r.vehicle, r.cycle));
    let _ = write!(
        out,
        "<h1>emsc WLTP OVC-HEV procedure — {} on {}</h1><p>UF-weighted CO2 <b>{:.1} g/km</b>, electric {:.1} Wh/km; {} CD cycles ({}), CD range {:.1} km, electric range {:.1} km; CS test {:.1} g/km.</p>",
        esc(&r.vehicle),
        esc(&r.cycle),
        r.weighted_co2_g_per_km,
        r.weighted_electric_wh_per_km,
        r.n_cd_cycles,
        if r.break_off_reached { "break-off reached" } else { "break-off not reached" },
        r.cd_range_km,
        r.electric_range_km,
        r.cs_co2_g_per_km
    );
    let per = |f: fn(&crate::sim::wltp::OvcCycle) -> f64| r.cd_test.iter().map(f).collect::<Vec<f64>>();
    let n_cd = r.n_cd_cycles;
    out += "<h2>Charge-depleting test, per cycle (grey: after the break-off, not weighted)</h2>";
    svg(&mut out, |s| {
        cycle_bars(&per(|c| c.co2_g_per_km), n_cd, "CO2 (g/km)", s)
    });
    svg(&mut out, |s| {
        cycle_bars(&per(|c| c.electric_wh_per_km), n_cd, "battery (Wh/km)", s)
    });
    svg(&mut out, |s| {
        cycle_bars(&per(|c| c.soc_end_pct), n_cd, "SOC at the end (%)", s)
    });
    svg(&mut out, |s| {
        cycle_bars(&per(|c| c.utility_factor), n_cd, "utility factor UF_j", s)
    });
    out += "<h1>The charge-depleting test (its cycles above)</h1>";
    trace_charts(&mut out, &o.cd_trace, r.dt_s, None, o.cd_rows);
    out += "<h1>The charge-sustaining test</h1>";
    trace_charts(&mut out, &o.cs_trace, r.dt_s, None, usize::MAX);
    let _ = writeln!(out, "<h2>Report</h2><pre>{}</pre></body></html>", esc(&r.to_text()));
    out
}
