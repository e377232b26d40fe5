//! Drive cycles: speed-versus-time schedules the simulated driver follows.
//!
//! * [`Cycle`] is a trace as defined (regulatory breakpoints at 1 Hz, or a
//!   measured route with irregular time steps), in SI units.
//! * [`SampledCycle`] is the same trace on the simulation grid
//!   `t_k = k·dt` (see [`Cycle::resample`]).
//! * [`bundled`] returns the cycles shipped with the binary (NEDC built from
//!   its regulation definition in [`nedc`], the others embedded CSVs);
//!   [`parse_csv`] imports a CSV text; [`load`] takes either.
//!
//! See `docs/cycles.md` for the names, phases and the CSV format.

mod bundled;
mod csv;
mod error;
mod grade;
mod grid;
pub mod nedc;
mod repeat;
mod resample;

pub use bundled::{bundled, bundled_names, canonical_name};
pub use csv::parse_csv;
pub use error::CycleError;
pub use grade::{grade_from_elevation, GRADE_CLAMP, GRADE_WINDOW_M};
pub use grid::{Grid, GridCursor, Sample, MAX_SAMPLES};

use serde::{Deserialize, Serialize};

/// km/h per m/s.
pub const KMH_PER_MPS: f64 = 3.6;

/// A named time interval of a cycle, e.g. the "Low" phase of the WLTC.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Phase {
    /// Phase name ("Low", "UDC", "bag 1", ...).
    pub name: String,
    /// Start time, s.
    pub start_s: f64,
    /// End time, s (the next phase starts here).
    pub end_s: f64,
}

impl Phase {
    /// Creates a phase.
    pub fn new(name: impl Into<String>, start_s: f64, end_s: f64) -> Self {
        Phase {
            name: name.into(),
            start_s,
            end_s,
        }
    }

    /// `end_s - start_s`.
    pub fn duration_s(&self) -> f64 {
        self.end_s - self.start_s
    }
}

/// A drive cycle as defined: samples at (possibly irregular) times.
///
/// Invariants (checked by [`Cycle::validate`], guaranteed by every
/// constructor in this module): all vectors have the same length ≥ 2, time
/// starts at 0 and increases strictly, speeds are finite and ≥ 0, grades are
/// finite, and the phases are contiguous and cover `[0, duration]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Cycle {
    /// Cycle name.
    pub name: String,
    /// Sample times, s: strictly increasing, starting at 0.
    pub time_s: Vec<f64>,
    /// Target speed, m/s.
    pub speed_mps: Vec<f64>,
    /// Road angle, rad (positive uphill); zeros when not given.
    pub grade_rad: Vec<f64>,
    /// Prescribed gear (manual gearboxes); `None` when not given. 0 = neutral/free.
    pub gear: Option<Vec<u8>>,
    /// At least one phase; together they cover the whole cycle.
    pub phases: Vec<Phase>,
    /// Key-off windows `(from_s, to_s)` of the test procedure (e.g. the FTP's
    /// 10-minute soak): the vehicle is switched off, whatever the strategy asks.
    pub key_off: Vec<(f64, f64)>,
}

impl Cycle {
    /// Builds a cycle from a speed trace (m/s) with zero grade, no gear and a
    /// single phase named like the cycle. Times are shifted to start at 0.
    ///
    /// The inputs are not validated; call [`Cycle::validate`] if they come
    /// from outside.
    pub fn from_speed_trace(name: impl Into<String>, time_s: Vec<f64>, speed_mps: Vec<f64>) -> Self {
        let name = name.into();
        let t0 = time_s.first().copied().unwrap_or(0.0);
        let time_s: Vec<f64> = time_s.into_iter().map(|t| t - t0).collect();
        let end = time_s.last().copied().unwrap_or(0.0);
        let n = time_s.len();
        Cycle {
            phases: vec![Phase::new(name.clone(), 0.0, end)],
            name,
            time_s,
            speed_mps,
            grade_rad: vec![0.0; n],
            gear: None,
            key_off: Vec::new(),
        }
    }

    /// Replaces the phases by contiguous phases ending at the given times;
    /// the last phase is stretched to the end of the cycle.
    pub fn with_phases(mut self, phases: &[(&str, f64)]) -> Self {
        let end = self.duration_s();
        let mut start = 0.0;
        let mut out = Vec::with_capacity(phases.len());
        for (i, (name, stop)) in phases.iter().enumerate() {
            let stop = if i + 1 == phases.len() { end } else { stop.min(end) };
            out.push(Phase::new(*name, start, stop));
            start = stop;
        }
        if !out.is_empty() {
            self.phases = out;
        }
        self
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.time_s.len()
    }

    /// `true` when there are no samples (never the case for a valid cycle).
    pub fn is_empty(&self) -> bool {
        self.time_s.is_empty()
    }

    /// Duration, s (last time minus first time).
    pub fn duration_s(&self) -> f64 {
        match (self.time_s.first(), self.time_s.last()) {
            (Some(a), Some(b)) => b - a,
            _ => 0.0,
        }
    }

    /// Distance, m, by trapezoidal integration of the samples.
    pub fn distance_m(&self) -> f64 {
        trapezoid(&self.time_s, &self.speed_mps)
    }

    /// Distance driven between `t0_s` and `t1_s`, m (the speed trace is
    /// linear between samples, so this is exact for it).
    pub fn distance_between_m(&self, t0_s: f64, t1_s: f64) -> f64 {
        let (t, v) = (&self.time_s, &self.speed_mps);
        let n = t.len().min(v.len());
        if n < 2 || t0_s.is_nan() || t1_s.is_nan() || t1_s <= t0_s {
            return 0.0;
        }
        let mut d = 0.0;
        for i in 0..n - 1 {
            let (a, b) = (t[i].max(t0_s), t[i + 1].min(t1_s));
            if b > a {
                d += 0.5 * (self.speed_at(a) + self.speed_at(b)) * (b - a);
            }
        }
        d
    }

    /// Distance of each phase, m, in phase order.
    pub fn phase_distances_m(&self) -> Vec<f64> {
        self.phases
            .iter()
            .map(|p| self.distance_between_m(p.start_s, p.end_s))
            .collect()
    }

    /// Highest speed, m/s (0 for an empty cycle).
    pub fn max_speed_mps(&self) -> f64 {
        self.speed_mps.iter().copied().fold(0.0, f64::max)
    }

    /// Mean speed over the whole duration, m/s.
    pub fn mean_speed_mps(&self) -> f64 {
        let d = self.duration_s();
        if d > 0.0 {
            self.distance_m() / d
        } else {
            0.0
        }
    }

    /// Speed at time `t_s` by linear interpolation, m/s (held constant
    /// outside the cycle).
    pub fn speed_at(&self, t_s: f64) -> f64 {
        interp(&self.time_s, &self.speed_mps, t_s)
    }

    /// Checks the invariants listed on [`Cycle`].
    pub fn validate(&self) -> Result<(), CycleError> {
        let bad = |reason: String| {
            Err(CycleError::Invalid {
                name: self.name.clone(),
                reason,
            })
        };
        let n = self.time_s.len();
        if n < 2 {
            return bad(format!("needs at least 2 samples, has {n}"));
        }
        if self.speed_mps.len() != n || self.grade_rad.len() != n {
            return bad(format!(
                "length mismatch: {n} times, {} speeds, {} grades",
                self.speed_mps.len(),
                self.grade_rad.len()
            ));
        }
        if let Some(g) = &self.gear {
            if g.len() != n {
                return bad(format!("length mismatch: {n} times, {} gears", g.len()));
            }
        }
        if !self.time_s[0].is_finite() {
            return bad("first time is not finite".into());
        }
        for i in 1..n {
            let (a, b) = (self.time_s[i - 1], self.time_s[i]);
            // `a` is finite here (checked before or in the previous round).
            if !b.is_finite() || b <= a {
                return bad(format!("time not strictly increasing at sample {i}: {b} s after {a} s"));
            }
        }
        for (i, v) in self.speed_mps.iter().enumerate() {
            if !v.is_finite() || *v < 0.0 {
                return bad(format!("speed at sample {i} is {v} m/s (must be finite and >= 0)"));
            }
        }
        for (i, &(a, b)) in self.key_off.iter().enumerate() {
            if !(a.is_finite() && b.is_finite() && a < b) {
                return bad(format!("key-off window {i} is {a} s .. {b} s (needs finite from < to)"));
            }
        }
        for (i, g) in self.grade_rad.iter().enumerate() {
            if !g.is_finite() {
                return bad(format!("grade at sample {i} is not finite"));
            }
        }
        if self.phases.is_empty() {
            return bad("has no phase".into());
        }
        let (t0, t1) = (self.time_s[0], self.time_s[n - 1]);
        let tol = 1e-9 * (1.0 + t1.abs());
        let mut at = t0;
        for p in &self.phases {
            if !close(p.start_s, at, tol) || p.end_s.is_nan() || p.end_s < p.start_s {
                return bad(format!(
                    "phases must be contiguous from {t0} s: phase `{}` is [{}, {}] s",
                    p.name, p.start_s, p.end_s
                ));
            }
            at = p.end_s;
        }
        if !close(at, t1, tol) {
            return bad(format!("phases end at {at} s, the cycle at {t1} s"));
        }
        Ok(())
    }

    /// Resamples onto the grid `t_k = k·dt`, `k = 0..n`, `n = floor(duration/dt) + 1`.
    ///
    /// Speed and grade are interpolated linearly, the gear is sampled and
    /// held, the phase index is the phase containing `t_k`. `dt` must be
    /// finite with `0 < dt <= 10 s`.
    pub fn resample(&self, dt_s: f64) -> Result<SampledCycle, CycleError> {
        resample::resample(self, dt_s)
    }
}

/// The cycle on the simulation grid `t_k = k·dt`, `k = 0..n`
/// (`n = floor(duration/dt) + 1` samples).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SampledCycle {
    /// Cycle name.
    pub name: String,
    /// Time step, s.
    pub dt_s: f64,
    /// Number of samples.
    pub n: usize,
    /// Target speed (linear interpolation of the trace), m/s.
    pub v_mps: Vec<f64>,
    /// Target acceleration at step k: `(v[k+1] - v[k]) / dt`; the last is 0. m/s².
    pub a_mps2: Vec<f64>,
    /// Road angle, rad.
    pub grade_rad: Vec<f64>,
    /// Prescribed gear; 0 = not prescribed. Sample-and-hold, not interpolated.
    pub gear: Vec<u8>,
    /// Index into `phases` for each sample.
    pub phase: Vec<u16>,
    /// The phases of the cycle.
    pub phases: Vec<Phase>,
    /// Ignition on (false inside a key-off window of the cycle).
    pub key_on: Vec<bool>,
}

impl SampledCycle {
    /// Every prescribed gear exists on a gearbox of `gears` gears.
    pub fn check_gears(&self, gears: usize) -> Result<(), CycleError> {
        match self.gear.iter().position(|&g| usize::from(g) > gears) {
            Some(k) => Err(CycleError::GearOutOfRange {
                name: self.name.clone(),
                time_s: k as f64 * self.dt_s,
                gear: self.gear[k],
                gears,
            }),
            None => Ok(()),
        }
    }

    /// Time of sample `k`, s.
    pub fn time_s(&self, k: usize) -> f64 {
        k as f64 * self.dt_s
    }

    /// Duration covered by the grid, `(n - 1)·dt`, s.
    pub fn duration_s(&self) -> f64 {
        self.n.saturating_sub(1) as f64 * self.dt_s
    }

    /// The values at grid point `k` (< `n`).
    #[inline]
    pub fn sample(&self, k: usize) -> Sample {
        Sample {
            v_mps: self.v_mps[k],
            a_mps2: self.a_mps2[k],
            grade_rad: self.grade_rad[k],
            gear: self.gear[k],
            phase: self.phase[k],
            key_on: self.key_on.get(k).copied().unwrap_or(true),
        }
    }

    /// Distance by trapezoidal integration of `v_mps`, m.
    pub fn distance_m(&self) -> f64 {
        self.v_mps.windows(2).map(|w| 0.5 * (w[0] + w[1]) * self.dt_s).sum()
    }
}

/// Loads a cycle: a bundled name (case-insensitive, aliases accepted) or,
/// failing that, a path to a CSV file.
pub fn load(spec: &str) -> Result<Cycle, CycleError> {
    match bundled(spec) {
        Ok(c) => Ok(c),
        Err(unknown) => {
            let path = std::path::Path::new(spec);
            let looks_like_path = path.is_file() || spec.contains(['/', '\\']) || path.extension().is_some();
            if !looks_like_path {
                return Err(unknown);
            }
            if crate::mdf4::is_mdf4(path) {
                let req = crate::mdf4::Request {
                    names: csv::MDF4_NAMES,
                    ignore_case: true,
                    time_header: "time_s",
                    time_scale: 1.0,
                    delimiter: ',',
                };
                let text = crate::mdf4::as_table(path, &req).map_err(|e| CycleError::Mdf4 {
                    path: spec.to_string(),
                    reason: e.0,
                })?;
                return parse_csv(spec, &text);
            }
            let bytes = std::fs::read(path).map_err(|source| CycleError::Io {
                path: spec.to_string(),
                source,
            })?;
            let text = String::from_utf8_lossy(&bytes);
            parse_csv(spec, &text)
        }
    }
}

/// A constant-speed cycle: accelerates linearly from 0 to `v_mps` over
/// `ramp_s`, then holds `v_mps` until `duration_s`.
///
/// Degenerate inputs are made sane instead of panicking: negative or
/// non-finite speed → 0, `ramp_s` clamped to `[0, duration_s]`, a duration
/// below 1 s (or non-finite) → 1 s.
pub fn constant_speed(name: &str, v_mps: f64, duration_s: f64, ramp_s: f64) -> Cycle {
    let v = if v_mps.is_finite() && v_mps > 0.0 { v_mps } else { 0.0 };
    let dur = if duration_s.is_finite() && duration_s >= 1.0 {
        duration_s.min(1e7)
    } else {
        1.0
    };
    let ramp = if ramp_s.is_finite() && ramp_s > 0.0 {
        ramp_s.min(dur)
    } else {
        0.0
    };
    let (time, speed) = if ramp > 0.0 && ramp < dur {
        (vec![0.0, ramp, dur], vec![0.0, v, v])
    } else if ramp > 0.0 {
        (vec![0.0, dur], vec![0.0, v])
    } else {
        (vec![0.0, dur], vec![v, v])
    };
    let mut c = Cycle::from_speed_trace(name, time, speed);
    if ramp > 0.0 && ramp < dur {
        c = c.with_phases(&[("ramp", ramp), ("hold", dur)]);
    }
    c
}

/// `|a - b| <= tol`, false when either is NaN.
fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

/// Trapezoidal integral of `y` over `x`.
pub(crate) fn trapezoid(x: &[f64], y: &[f64]) -> f64 {
    x.windows(2)
        .zip(y.windows(2))
        .map(|(x, y)| 0.5 * (y[0] + y[1]) * (x[1] - x[0]))
        .sum()
}

/// Linear interpolation of `y(x)` at `xq` (`x` increasing); constant
/// extrapolation; 0 for empty input.
pub(crate) fn interp(x: &[f64], y: &[f64], xq: f64) -> f64 {
    let n = x.len().min(y.len());
    if n == 0 {
        return 0.0;
    }
    if xq.is_nan() || xq <= x[0] {
        return y[0];
    }
    if xq >= x[n - 1] {
        return y[n - 1];
    }
    // First index with x[j] >= xq; 1 <= j <= n-1 here.
    let j = x[..n].partition_point(|&xi| xi < xq);
    let (x0, x1, y0, y1) = (x[j - 1], x[j], y[j - 1], y[j]);
    let h = x1 - x0;
    if h > 0.0 {
        y0 + (y1 - y0) * (xq - x0) / h
    } else {
        y1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constant_speed_shape() {
        let c = constant_speed("cs", 20.0, 100.0, 10.0);
        c.validate().unwrap();
        assert_eq!(c.duration_s(), 100.0);
        assert!((c.distance_m() - (100.0 + 20.0 * 90.0)).abs() < 1e-9);
        assert_eq!(c.max_speed_mps(), 20.0);
        assert_eq!(c.phases.len(), 2);
        for (v, d, r) in [
            (-1.0, 0.0, 0.0),
            (f64::NAN, f64::NAN, f64::NAN),
            (5.0, 3.0, 9.0),
            (5.0, 1e300, -2.0),
        ] {
            constant_speed("x", v, d, r).validate().unwrap();
        }
    }

    #[test]
    fn interp_edges() {
        let x = [0.0, 1.0, 3.0];
        let y = [0.0, 2.0, 6.0];
        assert_eq!(interp(&x, &y, -1.0), 0.0);
        assert_eq!(interp(&x, &y, 0.5), 1.0);
        assert_eq!(interp(&x, &y, 2.0), 4.0);
        assert_eq!(interp(&x, &y, 9.0), 6.0);
        assert_eq!(interp(&x, &y, f64::NAN), 0.0);
        assert_eq!(interp(&[], &[], 1.0), 0.0);
    }

    #[test]
    fn validate_catches_bad_cycles() {
        let mut c = constant_speed("c", 10.0, 10.0, 0.0);
        c.speed_mps[0] = f64::NAN;
        assert!(c.validate().is_err());
        let mut c = constant_speed("c", 10.0, 10.0, 0.0);
        c.time_s[1] = 0.0;
        assert!(c.validate().is_err());
        let mut c = constant_speed("c", 10.0, 10.0, 0.0);
        c.phases.clear();
        assert!(c.validate().is_err());
    }
}
