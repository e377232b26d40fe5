//! Resampling a [`Cycle`] onto the fixed simulation grid, every point stored.

use super::grid::Grid;
use super::{Cycle, CycleError, SampledCycle};

pub(crate) fn resample(c: &Cycle, dt_s: f64) -> Result<SampledCycle, CycleError> {
    let grid = Grid::new(c, dt_s)?;
    let n = grid.n;
    let mut v = Vec::with_capacity(n);
    let mut a = Vec::with_capacity(n);
    let mut grade = Vec::with_capacity(n);
    let mut gear = Vec::with_capacity(n);
    let mut phase = Vec::with_capacity(n);
    let mut key_on = Vec::with_capacity(n);
    let mut cur = grid.cursor();
    while let Some(s) = cur.next_sample() {
        v.push(s.v_mps);
        a.push(s.a_mps2);
        grade.push(s.grade_rad);
        gear.push(s.gear);
        phase.push(s.phase);
        key_on.push(s.key_on);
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
        key_on,
    })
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
