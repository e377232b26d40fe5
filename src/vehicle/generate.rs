//! Plausible component maps from rated figures, for the vehicles whose maps
//! the published facts do not give (docs/vehicles.md §1 and §4). The
//! vehicle files hold the generated tables between
//! `// BEGIN GENERATED <name>` and `// END GENERATED <name>` markers, made
//! from the rated figures of their `generate` section by `maps.rs`
//! (`emsc vehicle maps V.ron`; `tests/it/vehicles.rs` checks the bundled ones).
//!
//! * Engine full load: a ramp from idle (turbo lag) to the rated torque
//!   plateau, then the torque that gives rated power at rated speed, falling
//!   to 85 % of it at the speed limit.
//! * Engine drag: friction mean effective pressure (Chen–Flynn form)
//!   FMEP = a + b·n + c·n² (bar, n in krpm), plus pumping at closed throttle.
//! * Fuel map (Willans line): fuel power = (P_brake + P_friction) / e(n, load),
//!   e = e_max·(1 − k_n·((n − n_opt)/Δn)²)·(1 − k_l·max(0, x − 0.8)²) − low-load
//!   penalty; e_max is scaled so the best BSFC equals the stated figure
//!   (≈ 200–210 g/kWh diesel, 220–240 g/kWh Atkinson gasoline). Zero at and
//!   below the drag curve (fuel cut-off). The cold map multiplies friction by
//!   `COLD_FRICTION` (viscous oil at 20 °C).
//! * Motor efficiency (loss model): P_loss = k_cu·T² + k_fe·ω^1.5 + k_w·ω³ + P_0,
//!   scaled so the best efficiency is 0.95; motoring η = P/(P + L), generating
//!   η = (P − L)/P, floored at 0.5 in the table (the low-speed/low-torque rows).
//! * Battery resistance: R(SOC, T) = R_25·(1 + 0.6·max(0, 0.2 − SOC)/0.2)·e^{0.025·(25 − T)};
//!   charging × `R_CHARGE_FACTOR`.

use super::spec::{EfficiencyMap, FuelKind, FuelMap, ResistanceMap, TorqueCurve};
use crate::physics::engine::Fuel;
use std::fmt::Write as _;

const RPM: f64 = std::f64::consts::PI / 30.0;
/// Friction multiplier of the cold fuel map.
pub const COLD_FRICTION: f64 = 1.6;
/// Charge resistance / discharge resistance.
pub const R_CHARGE_FACTOR: f64 = 1.1;

/// Rated figures of an engine.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EngineRating {
    pub fuel: FuelKind,
    pub displacement_l: f64,
    pub idle_rpm: f64,
    pub max_rpm: f64,
    pub rated_power_kw: f64,
    pub rated_speed_rpm: f64,
    pub max_torque_nm: f64,
    pub max_torque_from_rpm: f64,
    pub max_torque_to_rpm: f64,
    pub best_bsfc_g_per_kwh: f64,
    /// Turbocharged: lower torque at idle (turbo lag).
    pub turbo: bool,
}

fn fuel_of(k: FuelKind) -> Fuel {
    match k {
        FuelKind::Diesel => Fuel::Diesel,
        FuelKind::Gasoline => Fuel::Gasoline,
    }
}

fn round(x: f64, digits: i32) -> f64 {
    let k = 10f64.powi(digits);
    (x * k).round() / k
}

impl EngineRating {
    /// Full-load torque at `n` rpm (unrounded).
    pub fn full_load_at(&self, n: f64) -> f64 {
        let t_max = self.max_torque_nm;
        let t_idle = if self.turbo { 0.55 } else { 0.8 } * t_max;
        let t_rated = self.rated_power_kw * 1e3 / (self.rated_speed_rpm * RPM);
        if n <= self.idle_rpm {
            t_idle
        } else if n < self.max_torque_from_rpm {
            let x = (n - self.idle_rpm) / (self.max_torque_from_rpm - self.idle_rpm);
            t_idle + (t_max - t_idle) * x.sqrt()
        } else if n <= self.max_torque_to_rpm {
            t_max
        } else if n <= self.rated_speed_rpm {
            let x = (n - self.max_torque_to_rpm) / (self.rated_speed_rpm - self.max_torque_to_rpm).max(1.0);
            t_max + (t_rated - t_max) * x
        } else {
            let x = (n - self.rated_speed_rpm) / (self.max_rpm - self.rated_speed_rpm).max(1.0);
            t_rated * (1.0 - 0.15 * x)
        }
    }

    /// Friction torque (≥ 0) at `n` rpm from FMEP.
    pub fn friction_at(&self, n: f64) -> f64 {
        let k = n / 1000.0;
        let fmep_bar = match self.fuel {
            FuelKind::Diesel => 1.0 + 0.15 * k + 0.05 * k * k,
            FuelKind::Gasoline => 0.85 + 0.12 * k + 0.04 * k * k,
        };
        // Pumping with the throttle closed (gasoline) or the exhaust flap (diesel): +30 %.
        1.3 * fmep_bar * 1e5 * self.displacement_l * 1e-3 / (4.0 * std::f64::consts::PI)
    }

    fn speed_points(&self) -> Vec<f64> {
        let mut v = vec![600.0_f64.min(self.idle_rpm * 0.8), self.idle_rpm];
        let mut n = (self.idle_rpm / 250.0).floor() * 250.0 + 250.0;
        while n < self.max_rpm {
            if n - v[v.len() - 1] >= 240.0 {
                v.push(n);
            }
            n += if n < 3000.0 { 250.0 } else { 500.0 };
        }
        for x in [self.max_torque_from_rpm, self.max_torque_to_rpm, self.rated_speed_rpm] {
            if !v.iter().any(|y| (y - x).abs() < 1.0) {
                v.push(x);
            }
        }
        v.push(self.max_rpm);
        v.sort_by(|a, b| a.partial_cmp(b).unwrap());
        v.dedup_by(|a, b| (*a - *b).abs() < 1.0);
        v
    }

    pub fn full_load(&self) -> TorqueCurve {
        let s = self.speed_points();
        TorqueCurve {
            torque_nm: s.iter().map(|&n| round(self.full_load_at(n), 1)).collect(),
            speed_rpm: s,
        }
    }

    pub fn drag(&self) -> TorqueCurve {
        let s = self.speed_points();
        TorqueCurve {
            torque_nm: s.iter().map(|&n| round(-self.friction_at(n), 2)).collect(),
            speed_rpm: s,
        }
    }

    fn efficiency_shape(&self, n: f64, t: f64) -> f64 {
        let n_opt = match self.fuel {
            FuelKind::Diesel => 0.5 * (self.max_torque_from_rpm + self.max_torque_to_rpm).min(2200.0),
            FuelKind::Gasoline => 0.5 * (self.max_torque_from_rpm + self.max_torque_to_rpm).min(3000.0),
        };
        let dn = self.max_rpm - self.idle_rpm;
        let fl = self.full_load_at(n).max(1.0);
        // Above the full-load curve the map is never used; keep it monotonic and positive.
        let x = (t / fl).clamp(0.0, 1.05);
        let k_l = match self.fuel {
            FuelKind::Diesel => 0.6,
            // Full-load enrichment of a gasoline engine.
            FuelKind::Gasoline => 1.2,
        };
        ((1.0 - 0.35 * ((n - n_opt) / dn).powi(2)) * (1.0 - k_l * (x - 0.8).max(0.0).powi(2))).max(0.3)
    }

    fn fuel_at(&self, n: f64, t: f64, e_max: f64, friction_mult: f64) -> f64 {
        let w = n * RPM;
        let tf = self.friction_at(n);
        let p = (t + tf * friction_mult).max(0.0) * w;
        let e = e_max * self.efficiency_shape(n, t);
        p / e / fuel_of(self.fuel).lhv_j_per_g()
    }

    fn torque_points(&self) -> Vec<f64> {
        let t_max = self.max_torque_nm;
        let f_max = self.friction_at(self.max_rpm) * COLD_FRICTION;
        let f_min = self.friction_at(self.idle_rpm);
        // Dense below zero so the fuel cut-off kink at the drag curve is resolved.
        let mut v = vec![-(f_max * 1.05).ceil()];
        for i in 0..6 {
            v.push(-(f_min * (1.2 - 0.2 * i as f64)).round());
        }
        v.push(0.0);
        v.dedup();
        let k = 12;
        for i in 1..=k {
            v.push(round(t_max * 1.02 * i as f64 / k as f64, 1));
        }
        v
    }

    /// e_max that makes the best BSFC equal the target.
    fn e_max(&self) -> f64 {
        let (b, _, _) = self.best_bsfc_with(1.0);
        b / self.best_bsfc_g_per_kwh
    }

    /// Best BSFC (g/kWh) over a fine grid inside the full-load curve, with its speed and torque.
    fn best_bsfc_with(&self, e_max: f64) -> (f64, f64, f64) {
        let mut best = (f64::INFINITY, 0.0, 0.0);
        let mut n = self.idle_rpm;
        while n <= self.max_rpm {
            let fl = self.full_load_at(n);
            for i in 1..=40 {
                let t = fl * i as f64 / 40.0;
                let f = self.fuel_at(n, t, e_max, 1.0);
                let b = f * 3600.0 / (t * n * RPM / 1000.0);
                if b < best.0 {
                    best = (b, n, t);
                }
            }
            n += 50.0;
        }
        best
    }

    pub fn fuel_map(&self, cold: bool) -> FuelMap {
        let e_max = self.e_max();
        let s = self.speed_points();
        let t = self.torque_points();
        let mult = if cold { COLD_FRICTION } else { 1.0 };
        FuelMap {
            fuel_gps: s
                .iter()
                .map(|&n| t.iter().map(|&tq| round(self.fuel_at(n, tq, e_max, mult), 4)).collect())
                .collect(),
            speed_rpm: s,
            torque_nm: t,
        }
    }

    /// Best BSFC of a fuel map inside a full-load curve, (g/kWh, rpm, N·m).
    pub fn map_best_bsfc(map: &FuelMap, full_load: &TorqueCurve) -> (f64, f64, f64) {
        use crate::physics::map::{Table1, Table2};
        let fm = Table2::from_rows(map.speed_rpm.clone(), map.torque_nm.clone(), &map.fuel_gps).expect("map");
        let fl = Table1::new(full_load.speed_rpm.clone(), full_load.torque_nm.clone()).expect("curve");
        let mut best = (f64::INFINITY, 0.0, 0.0);
        let (n0, n1) = (map.speed_rpm[1], *map.speed_rpm.last().unwrap());
        let mut n = n0;
        while n <= n1 {
            for i in 2..=40 {
                let t = fl.eval(n) * i as f64 / 40.0;
                let b = fm.eval(n, t) * 3600.0 / (t * n * RPM / 1000.0);
                if b < best.0 {
                    best = (b, n, t);
                }
            }
            n += 50.0;
        }
        best
    }
}

/// Rated figures of an electric machine (at its shaft).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MotorRating {
    pub peak_power_kw: f64,
    pub peak_torque_nm: f64,
    pub gen_peak_power_kw: f64,
    pub gen_peak_torque_nm: f64,
    pub max_rpm: f64,
    /// Continuous / peak.
    pub cont_share: f64,
    pub peak_eff: f64,
}

impl MotorRating {
    fn speed_points(&self) -> Vec<f64> {
        let base = self.peak_power_kw * 1e3 / self.peak_torque_nm / RPM;
        let mut v: Vec<f64> = [0.0, 0.05, 0.15, 0.3, 0.45, 0.6, 0.75, 0.9, 1.0]
            .iter()
            .map(|k| (k * self.max_rpm).round())
            .collect();
        v.push(base.round());
        let gb = self.gen_peak_power_kw * 1e3 / self.gen_peak_torque_nm / RPM;
        v.push(gb.round());
        v.sort_by(|a, b| a.partial_cmp(b).unwrap());
        v.dedup_by(|a, b| (*a - *b).abs() < 0.02 * self.max_rpm);
        if *v.last().unwrap() != self.max_rpm {
            let l = v.len() - 1;
            v[l] = self.max_rpm;
        }
        v
    }

    fn curve(&self, p_kw: f64, t_nm: f64, share: f64) -> TorqueCurve {
        let s = self.speed_points();
        TorqueCurve {
            torque_nm: s
                .iter()
                .map(|&n| {
                    let w = (n * RPM).max(1e-9);
                    round((t_nm * share).min(p_kw * share * 1e3 / w), 2)
                })
                .collect(),
            speed_rpm: s,
        }
    }

    pub fn peak(&self) -> TorqueCurve {
        self.curve(self.peak_power_kw, self.peak_torque_nm, 1.0)
    }
    pub fn cont(&self) -> TorqueCurve {
        self.curve(self.peak_power_kw, self.peak_torque_nm, self.cont_share)
    }
    pub fn peak_gen(&self) -> TorqueCurve {
        self.curve(self.gen_peak_power_kw, self.gen_peak_torque_nm, 1.0)
    }
    pub fn cont_gen(&self) -> TorqueCurve {
        self.curve(self.gen_peak_power_kw, self.gen_peak_torque_nm, self.cont_share)
    }

    /// Unscaled losses at (ω, T).
    fn loss(&self, w: f64, t: f64) -> f64 {
        let p = self.peak_power_kw * 1e3;
        let w_b = p / self.peak_torque_nm;
        let w_max = self.max_rpm * RPM;
        let cu = 0.06 * p * (t / self.peak_torque_nm).powi(2);
        let fe = 0.015 * p * (w / w_b).powf(1.5);
        let wi = 0.01 * p * (w / w_max).powi(3);
        cu + fe + wi + 0.003 * p
    }

    fn eta(&self, w: f64, t: f64, scale: f64) -> f64 {
        let pm = (w * t).abs();
        let l = scale * self.loss(w, t);
        let e = if t >= 0.0 {
            pm / (pm + l)
        } else {
            (pm - l) / pm.max(1e-9)
        };
        e.clamp(0.5, 0.99)
    }

    fn scale(&self) -> f64 {
        // Bisection on the loss scale so that the best efficiency equals peak_eff.
        let best = |s: f64| {
            let mut b: f64 = 0.0;
            for i in 1..=60 {
                let w = self.max_rpm * RPM * i as f64 / 60.0;
                for j in 1..=30 {
                    let t = self.peak_torque_nm * j as f64 / 30.0;
                    if w * t <= self.peak_power_kw * 1e3 {
                        b = b.max(self.eta(w, t, s));
                    }
                }
            }
            b
        };
        let (mut lo, mut hi): (f64, f64) = (1e-3, 1e3);
        for _ in 0..80 {
            let mid = (lo * hi).sqrt();
            if best(mid) > self.peak_eff {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        (lo * hi).sqrt()
    }

    pub fn efficiency(&self) -> EfficiencyMap {
        let s = self.speed_points();
        let k = self.scale();
        let tmax = self.peak_torque_nm.max(self.gen_peak_torque_nm);
        let ts: Vec<f64> = (-6..=6).map(|i| round(tmax * i as f64 / 6.0, 2)).collect();
        EfficiencyMap {
            efficiency: s
                .iter()
                .map(|&n| {
                    // The 0-rpm row and 0-torque column hold the values a little off zero.
                    let w = (n * RPM).max(0.02 * self.max_rpm * RPM);
                    ts.iter()
                        .map(|&t| {
                            let t = if t == 0.0 { 0.02 * tmax } else { t };
                            round(self.eta(w, t, k), 4)
                        })
                        .collect()
                })
                .collect(),
            speed_rpm: s,
            torque_nm: ts,
        }
    }

    /// Zero-current drag: bearing + windage + iron losses with the field weakened, ≈ 0.4 % of rated power at max speed.
    pub fn drag(&self) -> TorqueCurve {
        let s = self.speed_points();
        let w_max = self.max_rpm * RPM;
        let t_max_drag = 0.004 * self.peak_power_kw * 1e3 / w_max;
        TorqueCurve {
            torque_nm: s
                .iter()
                .map(|&n| round(t_max_drag * (0.3 + 0.7 * n * RPM / w_max), 3))
                .collect(),
            speed_rpm: s,
        }
    }
}

/// Battery cell resistance map.
pub fn resistance_map(r25_cell_ohm: f64, charge: bool) -> ResistanceMap {
    let soc = vec![0.0, 0.1, 0.2, 0.5, 0.8, 1.0];
    let temp = vec![-10.0, 0.0, 10.0, 25.0, 40.0];
    let k = if charge { R_CHARGE_FACTOR } else { 1.0 };
    ResistanceMap {
        r_cell_ohm: soc
            .iter()
            .map(|&s: &f64| {
                temp.iter()
                    .map(|&t: &f64| {
                        let r = r25_cell_ohm * k * (1.0 + 0.6 * (0.2 - s).max(0.0) / 0.2) * (0.025 * (25.0 - t)).exp();
                        round(r, 7)
                    })
                    .collect()
            })
            .collect(),
        soc,
        temp_c: temp,
    }
}

// ---- RON rendering ----

fn list(v: &[f64]) -> String {
    let items: Vec<String> = v.iter().map(|x| fmt_num(*x)).collect();
    format!("[{}]", items.join(", "))
}

fn fmt_num(x: f64) -> String {
    if x == x.trunc() && x.abs() < 1e15 {
        format!("{x:.1}")
    } else {
        format!("{x}")
    }
}

/// `name: (x: [...], y: [...]),`
pub fn render_curve(name: &str, xname: &str, x: &[f64], yname: &str, y: &[f64]) -> String {
    format!("{name}: (\n    {xname}: {},\n    {yname}: {},\n),", list(x), list(y))
}

/// `name: (x: [...], y: [...], z: [[...], ...]),`
pub fn render_map(name: &str, xname: &str, x: &[f64], yname: &str, y: &[f64], zname: &str, z: &[Vec<f64>]) -> String {
    let mut s = format!(
        "{name}: (\n    {xname}: {},\n    {yname}: {},\n    {zname}: [\n",
        list(x),
        list(y)
    );
    for (xi, row) in x.iter().zip(z) {
        let _ = writeln!(s, "        {}, // {xname} = {}", list(row), fmt_num(*xi));
    }
    s.push_str("    ],\n),");
    s
}

pub fn render_torque_curve(name: &str, c: &TorqueCurve) -> String {
    render_curve(name, "speed_rpm", &c.speed_rpm, "torque_nm", &c.torque_nm)
}

/// Generated blocks of a vehicle file: (block name, RON text).
pub type Blocks = Vec<(String, String)>;

pub fn engine_blocks(r: &EngineRating) -> Blocks {
    let fl = r.full_load();
    let hot = r.fuel_map(false);
    let cold = r.fuel_map(true);
    let fm = |n: &str, m: &FuelMap| {
        render_map(
            n,
            "speed_rpm",
            &m.speed_rpm,
            "torque_nm",
            &m.torque_nm,
            "fuel_gps",
            &m.fuel_gps,
        )
    };
    vec![
        ("engine_full_load".into(), render_torque_curve("full_load", &fl)),
        ("engine_drag".into(), render_torque_curve("drag", &r.drag())),
        ("engine_fuel_map_hot".into(), fm("fuel_map_hot", &hot)),
        ("engine_fuel_map_cold".into(), fm("fuel_map_cold", &cold)),
    ]
}

pub fn motor_blocks(prefix: &str, r: &MotorRating) -> Blocks {
    let e = r.efficiency();
    vec![
        (
            format!("{prefix}_curves"),
            [
                render_torque_curve("peak_torque", &r.peak()),
                render_torque_curve("cont_torque", &r.cont()),
                render_torque_curve("peak_gen_torque", &r.peak_gen()),
                render_torque_curve("cont_gen_torque", &r.cont_gen()),
            ]
            .join("\n"),
        ),
        (
            format!("{prefix}_efficiency"),
            render_map(
                "efficiency",
                "speed_rpm",
                &e.speed_rpm,
                "torque_nm",
                &e.torque_nm,
                "efficiency",
                &e.efficiency,
            ),
        ),
        (format!("{prefix}_drag"), render_torque_curve("drag_torque", &r.drag())),
    ]
}

pub fn battery_blocks(r25_cell_ohm: f64) -> Blocks {
    let m = |n: &str, c: bool| {
        let r = resistance_map(r25_cell_ohm, c);
        render_map(n, "soc", &r.soc, "temp_c", &r.temp_c, "r_cell_ohm", &r.r_cell_ohm)
    };
    vec![
        ("battery_r_discharge".into(), m("r_discharge", false)),
        ("battery_r_charge".into(), m("r_charge", true)),
    ]
}

/// A generated block whose marker line is missing.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("missing `{marker}`")]
pub struct MissingMarker {
    pub marker: String,
}

/// Replace every `// BEGIN GENERATED name` … `// END GENERATED name` block of
/// `src` with the given text (indented like the BEGIN line). Errors name a
/// block whose markers are missing.
pub fn splice(src: &str, blocks: &[(String, String)]) -> Result<String, MissingMarker> {
    let mut out = src.to_string();
    for (name, text) in blocks {
        let begin = format!("// BEGIN GENERATED {name}\n");
        let end = format!("// END GENERATED {name}");
        let b = out.find(&begin).ok_or_else(|| MissingMarker {
            marker: begin.trim_end().to_string(),
        })?;
        let line_start = out[..b].rfind('\n').map(|i| i + 1).unwrap_or(0);
        let indent = out[line_start..b].to_string();
        let body_start = b + begin.len();
        let e_rel = out[body_start..]
            .find(&end)
            .ok_or_else(|| MissingMarker { marker: end.clone() })?;
        let e = body_start + e_rel;
        let e_line_start = out[..e].rfind('\n').map(|i| i + 1).unwrap_or(0);
        let mut body = String::new();
        for l in text.lines() {
            body.push_str(&indent);
            body.push_str(l);
            body.push('\n');
        }
        out.replace_range(body_start..e_line_start, &body);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    // The ratings of four bundled vehicles (their files' `generate` sections).
    const V1_ENGINE: EngineRating = EngineRating {
        fuel: FuelKind::Diesel,
        displacement_l: 1.461,
        idle_rpm: 800.0,
        max_rpm: 4500.0,
        rated_power_kw: 81.0,
        rated_speed_rpm: 4000.0,
        max_torque_nm: 260.0,
        max_torque_from_rpm: 1750.0,
        max_torque_to_rpm: 2500.0,
        best_bsfc_g_per_kwh: 205.0,
        turbo: true,
    };
    const V2_ENGINE: EngineRating = EngineRating {
        fuel: FuelKind::Gasoline,
        displacement_l: 1.580,
        idle_rpm: 900.0,
        max_rpm: 6000.0,
        rated_power_kw: 77.0,
        rated_speed_rpm: 5600.0,
        max_torque_nm: 147.0,
        max_torque_from_rpm: 4000.0,
        max_torque_to_rpm: 4000.0,
        best_bsfc_g_per_kwh: 228.0,
        turbo: false,
    };
    const V3_ENGINE: EngineRating = EngineRating {
        fuel: FuelKind::Diesel,
        displacement_l: 1.950,
        idle_rpm: 750.0,
        max_rpm: 4600.0,
        rated_power_kw: 143.0,
        rated_speed_rpm: 3800.0,
        max_torque_nm: 400.0,
        max_torque_from_rpm: 1600.0,
        max_torque_to_rpm: 2800.0,
        best_bsfc_g_per_kwh: 202.0,
        turbo: true,
    };
    const CONV_ENGINE: EngineRating = EngineRating {
        fuel: FuelKind::Gasoline,
        displacement_l: 1.498,
        idle_rpm: 750.0,
        max_rpm: 6200.0,
        rated_power_kw: 96.0,
        rated_speed_rpm: 5500.0,
        max_torque_nm: 200.0,
        max_torque_from_rpm: 1500.0,
        max_torque_to_rpm: 3500.0,
        best_bsfc_g_per_kwh: 238.0,
        turbo: true,
    };
    const V3_P2: MotorRating = MotorRating {
        peak_power_kw: 90.0,
        peak_torque_nm: 440.0,
        gen_peak_power_kw: 90.0,
        gen_peak_torque_nm: 440.0,
        max_rpm: 6000.0,
        cont_share: 0.5,
        peak_eff: 0.95,
    };

    #[test]
    fn willans_maps_hit_the_bsfc_targets() {
        for r in [V1_ENGINE, V2_ENGINE, V3_ENGINE, CONV_ENGINE] {
            let (b, n, t) = EngineRating::map_best_bsfc(&r.fuel_map(false), &r.full_load());
            assert!((b / r.best_bsfc_g_per_kwh - 1.0).abs() < 0.03, "{b} at {n} rpm {t} Nm");
            let range = match r.fuel {
                FuelKind::Diesel => 195.0..215.0,
                FuelKind::Gasoline => 218.0..245.0,
            };
            assert!(range.contains(&b), "{b}");
        }
    }

    #[test]
    fn full_load_meets_rated_figures() {
        let r = V3_ENGINE;
        let c = r.full_load();
        let t_rated = r.full_load_at(3800.0);
        assert!((t_rated * 3800.0 * RPM / 1e3 - 143.0).abs() < 0.5);
        assert_eq!(c.torque_nm.iter().copied().fold(0.0, f64::max), 400.0);
    }

    #[test]
    fn motor_map_peaks_at_095() {
        let m = V3_P2.efficiency();
        let best = m.efficiency.iter().flatten().copied().fold(0.0, f64::max);
        assert!((best - 0.95).abs() < 0.01, "{best}");
        let p = V3_P2.peak();
        assert_eq!(p.torque_nm[0], 440.0);
        let last = *p.torque_nm.last().unwrap();
        assert!((last * 6000.0 * RPM / 1e3 - 90.0).abs() < 0.5);
    }

    #[test]
    fn splice_replaces_blocks() {
        let src = "(\n    // BEGIN GENERATED a\n    old: 1,\n    // END GENERATED a\n)";
        let out = splice(src, &[("a".into(), "new: (\n    x: 2,\n),".into())]).unwrap();
        assert_eq!(
            out,
            "(\n    // BEGIN GENERATED a\n    new: (\n        x: 2,\n    ),\n    // END GENERATED a\n)"
        );
        assert!(splice(src, &[("b".into(), String::new())]).is_err());
    }
}
