//! Back-to-back repetitions of a cycle (consecutive charge-depleting WLTCs,
//! soak-free): phases are kept and prefixed with the repetition number.

use super::{Cycle, Phase};

impl Cycle {
    /// `n` copies of this cycle one after another (n ≥ 1). The last sample of
    /// one copy and the first of the next share a time stamp in the source,
    /// so each later copy drops its first sample (both are at standstill for
    /// every standard cycle).
    pub fn repeat(&self, n: usize) -> Cycle {
        let n = n.max(1);
        let dur = self.duration_s();
        let mut out = Cycle {
            name: format!("{}x{n}", self.name),
            time_s: Vec::with_capacity(self.time_s.len() * n),
            speed_mps: Vec::with_capacity(self.time_s.len() * n),
            grade_rad: Vec::with_capacity(self.time_s.len() * n),
            gear: self.gear.as_ref().map(|_| Vec::new()),
            phases: Vec::new(),
            key_off: Vec::new(),
        };
        for r in 0..n {
            let skip = usize::from(r > 0 && !self.time_s.is_empty());
            let offset = dur * r as f64;
            for i in skip..self.time_s.len() {
                out.time_s.push(self.time_s[i] + offset);
                out.speed_mps.push(self.speed_mps[i]);
                out.grade_rad.push(self.grade_rad[i]);
                if let (Some(g), Some(src)) = (out.gear.as_mut(), self.gear.as_ref()) {
                    g.push(src[i]);
                }
            }
            for &(a, b) in &self.key_off {
                out.key_off.push((a + offset, b + offset));
            }
            for p in &self.phases {
                out.phases.push(Phase::new(
                    format!("{}:{}", r + 1, p.name),
                    p.start_s + offset,
                    p.end_s + offset,
                ));
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn repeat_keeps_distance_and_phases() {
        let c = crate::cycle::bundled("wltc3b").unwrap();
        let r = c.repeat(3);
        assert!((r.duration_s() - 3.0 * c.duration_s()).abs() < 1e-9);
        assert!((r.distance_m() - 3.0 * c.distance_m()).abs() < 1e-6);
        assert_eq!(r.phases.len(), 3 * c.phases.len());
        assert!(r.validate().is_ok());
    }
}
