//! Where the residual lies: each channel's residual integral split by
//! dimension (time window, speed phase, mode, speed × wheel power, ambient
//! band, grade band, warm-up, events), with each bin's share of the final error.

use super::columns::Channel;
use super::import::Run;
use super::replay::Sim;
use crate::hcu::Mode;
use std::collections::BTreeMap;

#[derive(Clone, Debug, serde::Serialize, schemars::JsonSchema)]
pub struct Share {
    pub channel: String,
    pub dimension: String,
    pub bin: String,
    /// Signed share of the channel's total residual integral (the bins of a dimension add to 1).
    pub share_of_error: f64,
    /// Share of the time.
    pub share_of_time: f64,
    /// Residual integral (measured − simulated) in the bin: kWh for battery power, g for fuel/CO2, V·s / SOC·s otherwise.
    pub residual: f64,
}

/// The bin of step `k` in every dimension.
pub(super) fn bins(run: &Run, sim: &Sim, k: usize) -> Vec<(&'static str, String)> {
    let dt = run.dt_s;
    let t = k as f64 * dt;
    let frac = (10.0 * k as f64 / run.n.max(1) as f64).floor().min(9.0) as usize;
    let v = sim.v[k] * 3.6;
    let mut out = vec![
        ("time_window", format!("{:>3}-{:>3} %", frac * 10, frac * 10 + 10)),
        (
            "cycle_phase",
            if v < 0.5 {
                "stop".into()
            } else if v < 60.0 {
                "urban <60 km/h".into()
            } else if v < 90.0 {
                "rural 60-90 km/h".into()
            } else {
                "motorway >90 km/h".into()
            },
        ),
        (
            "mode",
            Mode::from_code(sim.mode[k] as f64)
                .unwrap_or_default()
                .name()
                .to_string(),
        ),
    ];
    let pw = sim.wheel_w[k] / 1000.0;
    // Clamped before the cast: a wild logged value must not overflow the bin.
    let vb = ((v.clamp(0.0, 1000.0) / 20.0).floor() as i64 * 20).clamp(0, 140);
    let pb = if pw < -20.0 {
        "<-20 kW".to_string()
    } else if pw < 0.0 {
        "-20..0 kW".into()
    } else if pw < 10.0 {
        "0..10 kW".into()
    } else if pw < 30.0 {
        "10..30 kW".into()
    } else {
        ">30 kW".into()
    };
    out.push(("speed_x_wheel_power", format!("{vb}-{} km/h × {pb}", vb + 20)));
    if let Some(a) = run.get(Channel::AmbientTemp) {
        let b = (a[k].clamp(-100.0, 100.0) / 5.0).floor() as i64 * 5;
        out.push(("ambient_band", format!("{b}..{} °C", b + 5)));
    }
    if !sim.grade_rad.is_empty() && (run.has(Channel::Elevation) || run.has(Channel::Grade)) {
        let g = run
            .get(Channel::Grade)
            .map(|g| g[k].tan() * 100.0)
            .unwrap_or_else(|| sim.grade_rad[k].tan() * 100.0);
        out.push((
            "grade_band",
            if g < -2.0 {
                "< -2 %".into()
            } else if g < 2.0 {
                "-2..2 %".into()
            } else {
                "> 2 %".into()
            },
        ));
    }
    if sim.ch.contains_key(&Channel::FuelRate) {
        let c = run.get(Channel::CoolantTemp).map(|c| c[k]).unwrap_or(sim.coolant_c[k]);
        out.push((
            "warm_up",
            if c < 70.0 {
                "warm-up (coolant < 70 °C)".into()
            } else {
                "warm".into()
            },
        ));
        let near_start =
            (k.saturating_sub((5.0 / dt) as usize)..(k + 1).min(sim.start.len())).any(|i| sim.start[i] > 0.0);
        out.push((
            "event",
            if near_start {
                "engine start (5 s)".into()
            } else if v < 0.5 {
                "stop".into()
            } else {
                "none".into()
            },
        ));
    } else {
        out.push(("event", if v < 0.5 { "stop".into() } else { "moving".into() }));
    }
    let _ = t;
    out
}

/// A run, its replay and its residuals per channel.
pub type RunResiduals<'a> = (&'a Run, &'a Sim, &'a BTreeMap<Channel, Vec<f64>>);

/// Shares for the given runs (each with its residuals).
pub fn localise(runs: &[RunResiduals<'_>]) -> Vec<Share> {
    // (channel, dim, bin) → (residual integral, time)
    let mut acc: BTreeMap<(Channel, &'static str, String), (f64, f64)> = BTreeMap::new();
    let mut tot: BTreeMap<Channel, (f64, f64)> = BTreeMap::new();
    for (run, sim, res) in runs {
        let dt = run.dt_s;
        for k in 0..run.n.min(sim.v.len()) {
            let b = bins(run, sim, k);
            for (c, e) in res.iter() {
                let x = e[k] * dt * super::residual::energy_unit(*c).1;
                let t = tot.entry(*c).or_default();
                t.0 += x;
                t.1 += dt;
                for (d, bin) in &b {
                    let a = acc.entry((*c, d, bin.clone())).or_default();
                    a.0 += x;
                    a.1 += dt;
                }
            }
        }
    }
    acc.into_iter()
        .map(|((c, d, bin), (x, t))| {
            let (xt, tt) = tot[&c];
            Share {
                channel: c.name().to_string(),
                dimension: d.to_string(),
                bin,
                share_of_error: if xt != 0.0 { x / xt } else { 0.0 },
                share_of_time: if tt > 0.0 { t / tt } else { 0.0 },
                residual: x,
            }
        })
        .collect()
}
