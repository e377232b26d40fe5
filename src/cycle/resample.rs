//! Resampling a [`Cycle`] onto the fixed simulation grid.

use super::{Cycle, CycleError, SampledCycle};

/// Largest accepted time step, s.
pub(crate) const DT_MAX_S: f64 = 10.0;
/// Largest grid accepted: a run keeps its per-step trace (≈ 400 bytes a
/// step), so this bounds a run's memory at about 1.6 GB (WLTC 3b at
/// 1 ms is 1.8 M steps).
pub const MAX_SAMPLES: usize = 4_000_000;

pub(crate) fn resample(c: &Cycle, dt_s: f64) -> Result<SampledCycle, CycleError> {
    if !dt_s.is_finite() || dt_s <= 0.0 || dt_s > DT_MAX_S {
        return Err(CycleError::DtOutOfRange { dt_s, max_s: DT_MAX_S });
    }
    c.validate()?;
    let t0 = c.time_s[0];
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
    let n = steps as usize + 1;
    // A grid time within `eps` of a sample time counts as that sample (gear, phase).
    let eps = 1e-9 * (1.0 + dur);

    let mut v = Vec::with_capacity(n);
    let mut grade = Vec::with_capacity(n);
    let mut gear = Vec::with_capacity(n);
    let mut phase = Vec::with_capacity(n);

    let times = &c.time_s;
    let last = times.len() - 1;
    let mut j = 0usize; // segment index: times[j] <= t < times[j+1]
    let mut p = 0usize; // phase index
    for k in 0..n {
        let t = (k as f64 * dt_s).min(dur);
        let ta = t + t0;
        while j + 1 < last && times[j + 1] <= ta {
            j += 1;
        }
        let (x0, x1) = (times[j], times[j + 1]);
        let w = ((ta - x0) / (x1 - x0)).clamp(0.0, 1.0);
        v.push(lerp(c.speed_mps[j], c.speed_mps[j + 1], w));
        grade.push(lerp(c.grade_rad[j], c.grade_rad[j + 1], w));
        gear.push(match &c.gear {
            Some(g) => {
                // Sample-and-hold: the last sample at or before t (with tolerance).
                if x1 - ta <= eps {
                    g[j + 1]
                } else {
                    g[j]
                }
            }
            None => 0,
        });
        while p + 1 < c.phases.len() && c.phases[p].end_s - t0 <= t + eps {
            p += 1;
        }
        phase.push(u16::try_from(p).unwrap_or(u16::MAX));
    }
    let mut a = Vec::with_capacity(n);
    for k in 0..n {
        a.push(if k + 1 < n { (v[k + 1] - v[k]) / dt_s } else { 0.0 });
    }
    Ok(SampledCycle {
        name: c.name.clone(),
        dt_s,
        n,
        v_mps: v,
        a_mps2: a,
        grade_rad: grade,
        gear,
        phase,
        phases: c.phases.clone(),
        key_on: (0..n)
            .map(|k| {
                let t = k as f64 * dt_s + t0;
                !c.key_off.iter().any(|&(a, b)| t >= a && t < b)
            })
            .collect(),
    })
}

fn lerp(a: f64, b: f64, w: f64) -> f64 {
    a + (b - a) * w
}

#[cfg(test)]
mod tests {
    use super::super::{constant_speed, Cycle, Phase};

    #[test]
    fn grid_size_and_values() {
        let c = Cycle::from_speed_trace("t", vec![0.0, 1.0, 2.0], vec![0.0, 1.0, 3.0]);
        let s = c.resample(0.5).unwrap();
        assert_eq!(s.n, 5);
        assert_eq!(s.v_mps, vec![0.0, 0.5, 1.0, 2.0, 3.0]);
        assert_eq!(s.a_mps2, vec![1.0, 1.0, 2.0, 2.0, 0.0]);
        let s = c.resample(0.3).unwrap();
        assert_eq!(s.n, 7); // 0, 0.3, …, 1.8
        let c = constant_speed("c", 10.0, 1180.0, 0.0);
        assert_eq!(c.resample(0.1).unwrap().n, 11801);
        assert_eq!(c.resample(10.0).unwrap().n, 119);
    }

    #[test]
    fn bad_dt() {
        let c = constant_speed("c", 10.0, 100.0, 0.0);
        for dt in [0.0, -1.0, f64::NAN, f64::INFINITY, 10.5] {
            assert!(c.resample(dt).is_err(), "dt {dt}");
        }
        for dt in [0.001, 0.01, 1.0, 10.0] {
            assert!(c.resample(dt).is_ok(), "dt {dt}");
        }
    }

    #[test]
    fn gear_hold_and_phase_index() {
        let mut c = Cycle::from_speed_trace("g", vec![0.0, 1.0, 2.0, 3.0], vec![0.0; 4]);
        c.gear = Some(vec![1, 2, 3, 4]);
        c.phases = vec![Phase::new("a", 0.0, 1.5), Phase::new("b", 1.5, 3.0)];
        let s = c.resample(0.1).unwrap();
        assert_eq!(s.n, 31);
        for k in 0..s.n {
            let t = k as f64 * 0.1;
            let want = 1 + (t + 1e-9).floor() as u8;
            assert_eq!(s.gear[k], want.min(4), "k {k}");
            assert_eq!(s.phase[k], u16::from(t >= 1.5 - 1e-9), "k {k}");
        }
    }

    #[test]
    fn huge_grid_is_an_error() {
        let c = constant_speed("c", 10.0, 1e7, 0.0);
        assert!(c.resample(0.001).is_err());
    }
}
