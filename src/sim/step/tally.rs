//! Per-mode and per-phase accumulators of a run.

use crate::hcu::Mode;

/// Per-mode and per-phase accumulators (fixed size or preallocated).
#[derive(Clone, Debug, Default)]
pub struct Tally {
    pub mode_time_s: [f64; Mode::ALL.len()],
    pub mode_batt_j: [f64; Mode::ALL.len()],
    pub mode_fuel_j: [f64; Mode::ALL.len()],
    pub phase_dist_m: Vec<f64>,
    pub phase_fuel_g: Vec<f64>,
    pub phase_batt_j: Vec<f64>,
    pub max_err_mps: f64,
    pub fuel_g: f64,
    pub limited_steps: u32,
    /// Steps whose driver request changed sign after a step that had
    /// changed it too (+ − + or − + −): the speed loop oscillating.
    pub request_alternations: u32,
    /// Signs of the last two requests (0 before the first).
    req_signs: [i8; 2],
}

impl Tally {
    pub fn new(n_phases: usize) -> Tally {
        Tally {
            phase_dist_m: vec![0.0; n_phases],
            phase_fuel_g: vec![0.0; n_phases],
            phase_batt_j: vec![0.0; n_phases],
            ..Tally::default()
        }
    }

    /// Counts a step's driver request for the alternation check.
    #[inline]
    pub fn note_request(&mut self, req_nm: f64) {
        let s = if req_nm > 0.0 { 1 } else { -1 };
        let [a, b] = self.req_signs;
        if a != 0 && s != b && b != a {
            self.request_alternations += 1;
        }
        self.req_signs = [b, s];
    }

    /// Everything back to zero, keeping the per-phase storage.
    pub fn clear(&mut self) {
        let mut v = std::mem::take(self);
        for x in [&mut v.phase_dist_m, &mut v.phase_fuel_g, &mut v.phase_batt_j] {
            x.fill(0.0);
        }
        *self = Tally {
            phase_dist_m: v.phase_dist_m,
            phase_fuel_g: v.phase_fuel_g,
            phase_batt_j: v.phase_batt_j,
            ..Tally::default()
        };
    }
}
