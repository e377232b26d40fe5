//! The fixed simulation grid over a [`Cycle`], sampled in order on demand.
//!
//! [`resample`](super::Cycle::resample) stores every grid point (28 bytes a
//! step: 50 MB for WLTC 3b at 1 ms); a run that only needs each point once,
//! in order, walks a [`GridCursor`] instead and keeps O(1) state. Both use
//! this one sampler, so a run gives bit-identical results either way.

use super::{Cycle, CycleError, Phase};

/// Largest accepted time step, s.
const DT_MAX_S: f64 = 10.0;
/// Largest grid accepted. A run that keeps its per-step trace in memory
/// (≈ 400 bytes a step) is bounded at about 1.6 GB by it (WLTC 3b at 1 ms
/// is 1.8 M steps).
pub const MAX_SAMPLES: usize = 4_000_000;

/// The cycle's values at one grid point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// Target speed (linear interpolation of the trace), m/s.
    pub v_mps: f64,
    /// Target acceleration: `(v[k+1] - v[k]) / dt`; 0 at the last point. m/s².
    pub a_mps2: f64,
    /// Road angle, rad.
    pub grade_rad: f64,
    /// Prescribed gear; 0 = not prescribed (sample-and-hold).
    pub gear: u8,
    /// Index into the cycle's phases.
    pub phase: u16,
    /// Ignition on (false inside a key-off window).
    pub key_on: bool,
}

/// A cycle on a fixed step: what a run needs besides the samples.
#[derive(Clone, Debug)]
pub struct Grid<'a> {
    cycle: &'a Cycle,
    pub dt_s: f64,
    /// Number of grid points.
    pub n: usize,
    /// A grid time within `eps` of a sample time counts as that sample (gear, phase).
    eps: f64,
}

impl<'a> Grid<'a> {
    /// The grid of `c` at `dt_s`: the cycle is validated and the grid bounded
    /// by [`MAX_SAMPLES`].
    pub fn new(c: &'a Cycle, dt_s: f64) -> Result<Grid<'a>, CycleError> {
        if !dt_s.is_finite() || dt_s <= 0.0 || dt_s > DT_MAX_S {
            return Err(CycleError::DtOutOfRange { dt_s, max_s: DT_MAX_S });
        }
        c.validate()?;
        let dur = c.duration_s();
        // Tolerance so that e.g. 1180 / 0.1 = 11799.999… still yields the end sample.
        let steps = (dur / dt_s + 1e-9).floor();
        if steps.is_nan() || steps >= MAX_SAMPLES as f64 {
            return Err(CycleError::TooManySamples {
                name: c.name.clone(),
                duration_s: dur,
                dt_s,
                limit: MAX_SAMPLES,
            });
        }
        Ok(Grid {
            cycle: c,
            dt_s,
            n: steps as usize + 1,
            eps: 1e-9 * (1.0 + dur),
        })
    }

    pub fn name(&self) -> &str {
        &self.cycle.name
    }

    pub fn phases(&self) -> &[Phase] {
        &self.cycle.phases
    }

    /// The grid's duration, s (as [`super::SampledCycle::duration_s`]).
    pub fn duration_s(&self) -> f64 {
        self.n.saturating_sub(1) as f64 * self.dt_s
    }

    /// The samples from the first grid point on.
    pub fn cursor(&self) -> GridCursor<'a> {
        let mut c = GridCursor {
            grid: self.clone(),
            k: 0,
            j: 0,
            p: 0,
            next: None,
            distance_m: 0.0,
        };
        c.next = Some(c.point(0));
        c
    }

    /// Distance by trapezoidal integration of the grid's speeds, m (the same
    /// sum, in the same order, as [`super::SampledCycle::distance_m`]).
    pub fn distance_m(&self) -> f64 {
        let mut cur = self.cursor();
        while cur.next_sample().is_some() {}
        cur.distance_m
    }

    /// Every prescribed gear on the grid exists on a gearbox of `gears` gears
    /// (as [`super::SampledCycle::check_gears`]).
    pub fn check_gears(&self, gears: usize) -> Result<(), CycleError> {
        let mut cur = self.cursor();
        let mut k = 0;
        while let Some(s) = cur.next_sample() {
            if usize::from(s.gear) > gears {
                return Err(CycleError::GearOutOfRange {
                    name: self.cycle.name.clone(),
                    time_s: k as f64 * self.dt_s,
                    gear: s.gear,
                    gears,
                });
            }
            k += 1;
        }
        Ok(())
    }
}

/// Interpolated values at one grid point, before the acceleration is known.
#[derive(Clone, Copy, Debug)]
struct Point {
    v: f64,
    grade: f64,
    gear: u8,
    phase: u16,
    key_on: bool,
}

/// Walks a [`Grid`] in order: O(1) state, no allocation.
#[derive(Clone, Debug)]
pub struct GridCursor<'a> {
    grid: Grid<'a>,
    /// Index of the next sample.
    k: usize,
    /// Segment index: `times[j] <= t < times[j+1]`.
    j: usize,
    /// Phase index.
    p: usize,
    /// The point at `k` (computed one ahead for the acceleration).
    next: Option<Point>,
    /// Trapezoidal distance over the samples handed out so far, m.
    distance_m: f64,
}

impl GridCursor<'_> {
    /// The sample at the next grid point, `None` after the last.
    #[inline]
    pub fn next_sample(&mut self) -> Option<Sample> {
        let n = self.grid.n;
        let k = self.k;
        let cur = self.next?;
        let a = if k + 1 < n {
            let nx = self.point(k + 1);
            self.next = Some(nx);
            // Summed in sample order, as `SampledCycle::distance_m`.
            self.distance_m += 0.5 * (cur.v + nx.v) * self.grid.dt_s;
            (nx.v - cur.v) / self.grid.dt_s
        } else {
            self.next = None;
            0.0
        };
        self.k = k + 1;
        Some(Sample {
            v_mps: cur.v,
            a_mps2: a,
            grade_rad: cur.grade,
            gear: cur.gear,
            phase: cur.phase,
            key_on: cur.key_on,
        })
    }

    /// The grid's distance once every sample has been handed out (`None` before).
    pub fn walked_distance_m(&self) -> Option<f64> {
        self.next.is_none().then_some(self.distance_m)
    }

    /// Grid point `k` (k ≥ the last point computed: the indices only advance).
    fn point(&mut self, k: usize) -> Point {
        let g = &self.grid;
        let c = g.cycle;
        let dt = g.dt_s;
        let t0 = c.time_s[0];
        let dur = c.duration_s();
        let t = (k as f64 * dt).min(dur);
        let ta = t + t0;
        let times = &c.time_s;
        let last = times.len() - 1;
        while self.j + 1 < last && times[self.j + 1] <= ta {
            self.j += 1;
        }
        let j = self.j;
        let (x0, x1) = (times[j], times[j + 1]);
        let w = ((ta - x0) / (x1 - x0)).clamp(0.0, 1.0);
        let gear = match &c.gear {
            // Sample-and-hold: the last sample at or before t (with tolerance).
            Some(gs) => {
                if x1 - ta <= g.eps {
                    gs[j + 1]
                } else {
                    gs[j]
                }
            }
            None => 0,
        };
        while self.p + 1 < c.phases.len() && c.phases[self.p].end_s - t0 <= t + g.eps {
            self.p += 1;
        }
        // Key-off windows are on the cycle's own clock (not clamped to its end).
        let tk = k as f64 * dt + t0;
        Point {
            v: lerp(c.speed_mps[j], c.speed_mps[j + 1], w),
            grade: lerp(c.grade_rad[j], c.grade_rad[j + 1], w),
            gear,
            phase: u16::try_from(self.p).unwrap_or(u16::MAX),
            key_on: !c.key_off.iter().any(|&(a, b)| tk >= a && tk < b),
        }
    }
}

fn lerp(a: f64, b: f64, w: f64) -> f64 {
    a + (b - a) * w
}

#[cfg(test)]
mod tests {
    use super::super::Cycle;
    use super::*;

    /// Irregular times, a grade, prescribed gears, three phases and a key-off window.
    fn awkward_cycle() -> Cycle {
        let t = vec![0.0, 0.7, 2.0, 2.5, 4.0, 7.3, 9.0, 12.0];
        let v = vec![0.0, 1.0, 3.5, 4.0, 6.0, 2.0, 0.5, 0.0];
        let mut c = Cycle::from_speed_trace("awkward", t, v).with_phases(&[("a", 2.5), ("b", 7.3), ("c", 12.0)]);
        c.grade_rad = vec![0.0, 0.01, 0.02, -0.01, 0.0, 0.03, 0.0, 0.0];
        c.gear = Some(vec![1, 1, 2, 2, 3, 2, 1, 0]);
        c.key_off = vec![(9.5, 11.0)];
        c
    }

    #[test]
    fn the_cursor_walks_exactly_the_stored_resampling() {
        let c = awkward_cycle();
        for dt in [0.001, 0.1, 0.3, 1.0, 2.5] {
            let stored = c.resample(dt).unwrap();
            let grid = Grid::new(&c, dt).unwrap();
            assert_eq!(grid.n, stored.n);
            let mut cur = grid.cursor();
            for k in 0..stored.n {
                let s = cur.next_sample().unwrap();
                assert_eq!(s, stored.sample(k), "dt {dt} k {k}");
            }
            assert!(cur.next_sample().is_none());
            assert_eq!(grid.distance_m().to_bits(), stored.distance_m().to_bits(), "dt {dt}");
            assert_eq!(grid.duration_s(), stored.duration_s());
        }
        // The sampled values mean what they say: the key is off inside its window only.
        let s = c.resample(0.5).unwrap();
        assert!(!s.key_on[20] && s.key_on[18] && s.key_on[22]);
        assert_eq!((s.phase[0], s.phase[10], s.phase[24]), (0, 1, 2));
    }

    #[test]
    fn gear_checks_agree() {
        let c = awkward_cycle();
        let grid = Grid::new(&c, 0.1).unwrap();
        let stored = c.resample(0.1).unwrap();
        assert!(grid.check_gears(3).is_ok() && stored.check_gears(3).is_ok());
        assert_eq!(
            grid.check_gears(2).unwrap_err().to_string(),
            stored.check_gears(2).unwrap_err().to_string()
        );
    }

    #[test]
    fn bad_grids_are_refused_as_resample_refuses_them() {
        let c = awkward_cycle();
        for dt in [0.0, -1.0, f64::NAN, 11.0] {
            assert!(Grid::new(&c, dt).is_err() && c.resample(dt).is_err(), "dt {dt}");
        }
        let long = super::super::constant_speed("long", 10.0, 1e6, 1.0);
        assert!(matches!(
            Grid::new(&long, 0.001),
            Err(CycleError::TooManySamples { .. })
        ));
    }
}
