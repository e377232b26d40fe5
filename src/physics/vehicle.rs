//! Longitudinal vehicle dynamics (docs/physics.md, "Vehicle").
//!
//! F_air = F2·v², F_roll = (F0 + F1·v)·cos θ, F_grade = m·g·sin θ with the
//! coast-down coefficients in their usual units (N, N/(km/h), N/(km/h)²,
//! converted to SI once); a = (F_wheel − F_air − F_roll − F_grade + F_brake)/m_eq
//! with m_eq = rotating-mass factor × test mass (1.03). Explicit Euler on v;
//! the distance of the step is the exact one for constant acceleration, so
//! the work of every force (F·ds) adds up to the kinetic-energy change.
//! The vehicle never moves backwards: a step that would reverse stops at
//! v = 0 part-way through the step.

pub const G_MPS2: f64 = 9.80665;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Body {
    pub mass_kg: f64,
    pub m_eq_kg: f64,
    pub wheel_radius_m: f64,
    /// F0 (N), F1 (N per m/s), F2 (N per (m/s)²).
    pub f0_n: f64,
    pub f1_n_per_mps: f64,
    pub f2_n_per_mps2: f64,
    /// Static share of the weight on the driven axle.
    pub driven_axle_share: f64,
    /// Tyre–road friction coefficient.
    pub mu: f64,
}

/// Resistive forces at a speed and grade (all ≥ 0 when moving forward on the flat).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct RoadForces {
    pub air_n: f64,
    pub roll_n: f64,
    pub grade_n: f64,
}

impl RoadForces {
    pub fn total(&self) -> f64 {
        self.air_n + self.roll_n + self.grade_n
    }
}

/// Result of one dynamics step.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Motion {
    pub v_next_mps: f64,
    /// Distance covered in the step, m.
    pub ds_m: f64,
    /// Acceleration applied (while moving), m/s².
    pub a_mps2: f64,
}

impl Body {
    /// Builds a body from coast-down coefficients in N, N/(km/h), N/(km/h)².
    #[allow(clippy::too_many_arguments)]
    pub fn from_coastdown(
        mass_kg: f64,
        rotating_factor: f64,
        wheel_radius_m: f64,
        f0_n: f64,
        f1_n_per_kmh: f64,
        f2_n_per_kmh2: f64,
        driven_axle_share: f64,
        mu: f64,
    ) -> Body {
        Body {
            mass_kg,
            m_eq_kg: mass_kg * rotating_factor,
            wheel_radius_m,
            f0_n,
            f1_n_per_mps: f1_n_per_kmh * 3.6,
            f2_n_per_mps2: f2_n_per_kmh2 * 3.6 * 3.6,
            driven_axle_share,
            mu,
        }
    }

    #[inline]
    pub fn road_forces(&self, v_mps: f64, grade_rad: f64) -> RoadForces {
        self.road_forces_sc(v_mps, grade_rad.sin_cos())
    }

    /// [`Body::road_forces`] from the grade's (sin, cos), computed once per step.
    #[inline]
    pub fn road_forces_sc(&self, v_mps: f64, (s, c): (f64, f64)) -> RoadForces {
        RoadForces {
            air_n: self.f2_n_per_mps2 * v_mps * v_mps,
            roll_n: (self.f0_n + self.f1_n_per_mps * v_mps) * c,
            grade_n: self.mass_kg * G_MPS2 * s,
        }
    }

    /// Largest force the driven axle can transmit, N.
    #[inline]
    pub fn traction_limit_n(&self, grade_rad: f64) -> f64 {
        self.traction_limit_n_cos(grade_rad.cos())
    }

    /// [`Body::traction_limit_n`] from cos θ.
    #[inline]
    pub fn traction_limit_n_cos(&self, cos_grade: f64) -> f64 {
        self.mu * self.mass_kg * G_MPS2 * cos_grade * self.driven_axle_share
    }

    /// Traction limit of the other axle (a P4 e-axle's), from cos θ.
    #[inline]
    pub fn other_axle_traction_limit_n_cos(&self, cos_grade: f64) -> f64 {
        self.mu * self.mass_kg * G_MPS2 * cos_grade * (1.0 - self.driven_axle_share)
    }

    /// One step: `f_wheel_n` powertrain force at the driven wheels, `f_brake_n`
    /// friction brake force (≤ 0), road forces at the step start.
    #[inline]
    pub fn advance(&self, v_mps: f64, f_wheel_n: f64, f_brake_n: f64, road: &RoadForces, dt_s: f64) -> Motion {
        let f = f_wheel_n + f_brake_n - road.total();
        let a = f / self.m_eq_kg;
        let v1 = v_mps + a * dt_s;
        if v1 >= 0.0 {
            Motion {
                v_next_mps: v1,
                ds_m: 0.5 * (v_mps + v1) * dt_s,
                a_mps2: a,
            }
        } else if v_mps > 0.0 {
            // Stops after t* = v/|a| < dt and stays.
            let t_stop = v_mps / -a;
            Motion {
                v_next_mps: 0.0,
                ds_m: 0.5 * v_mps * t_stop,
                a_mps2: a,
            }
        } else {
            Motion::default()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn body() -> Body {
        Body::from_coastdown(1700.0, 1.03, 0.3, 115.1, 0.5, 0.0402, 0.6, 1.0)
    }

    #[test]
    fn road_load_at_100_kmh() {
        let b = body();
        let v = 100.0 / 3.6;
        let f = b.road_forces(v, 0.0);
        let expect = 115.1 + 0.5 * 100.0 + 0.0402 * 100.0 * 100.0;
        assert!((f.total() - expect).abs() < 1e-9, "{} vs {expect}", f.total());
    }

    #[test]
    fn grade_force_and_m_eq() {
        let b = body();
        assert!((b.m_eq_kg - 1751.0).abs() < 1e-9);
        let th = (0.05f64).atan();
        let f = b.road_forces(0.0, th);
        assert!((f.grade_n - 1700.0 * G_MPS2 * th.sin()).abs() < 1e-9);
        assert!((f.roll_n - 115.1 * th.cos()).abs() < 1e-9);
    }

    #[test]
    fn work_of_forces_equals_kinetic_energy_change() {
        let b = body();
        let road = b.road_forces(10.0, 0.0);
        let m = b.advance(10.0, 2000.0, 0.0, &road, 0.5);
        let work = (2000.0 - road.total()) * m.ds_m;
        let dke = 0.5 * b.m_eq_kg * (m.v_next_mps.powi(2) - 100.0);
        assert!((work - dke).abs() < 1e-9 * dke.abs());
    }

    #[test]
    fn braking_never_reverses() {
        let b = body();
        let road = b.road_forces(0.5, 0.0);
        let m = b.advance(0.5, 0.0, -20_000.0, &road, 1.0);
        assert_eq!(m.v_next_mps, 0.0);
        let work = (-20_000.0 - road.total()) * m.ds_m;
        let dke = -0.5 * b.m_eq_kg * 0.25;
        assert!((work - dke).abs() < 1e-9);
        // At rest with a backward pull: stays.
        let road = b.road_forces(0.0, 0.1);
        assert_eq!(b.advance(0.0, 0.0, 0.0, &road, 0.1), Motion::default());
    }

    #[test]
    fn traction_limit() {
        let b = body();
        assert!((b.traction_limit_n(0.0) - 1700.0 * G_MPS2 * 0.6).abs() < 1e-9);
    }
}
