//! Combustion engine: full-load and drag (motoring) curves, idle, start by a
//! designated starter, 2-D fuel map (g/s over speed × brake torque) blended
//! between a cold and a hot map, CO2 factor per fuel (docs/physics.md,
//! "Engine").
//!
//! Fuel cut-off is implicit: the fuel maps are 0 at and below the drag curve
//! (a Willans-line map has zero fuel power exactly where brake torque equals
//! −friction torque), so a running engine asked for drag torque burns nothing.

use super::map::{Table1, Table2};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fuel {
    Diesel,
    Gasoline,
}

impl Fuel {
    /// g CO2 per g fuel (diesel 86 % C: 3.16; gasoline 3.17; docs/physics.md, "Engine").
    pub fn co2_per_fuel(self) -> f64 {
        match self {
            Fuel::Diesel => 3.16,
            Fuel::Gasoline => 3.17,
        }
    }

    /// Lower heating value, J/g.
    pub fn lhv_j_per_g(self) -> f64 {
        match self {
            Fuel::Diesel => 42_800.0,
            Fuel::Gasoline => 42_300.0,
        }
    }

    /// Density, g/l (EN 590 / EN 228 reference fuels).
    pub fn density_g_per_l(self) -> f64 {
        match self {
            Fuel::Diesel => 835.0,
            Fuel::Gasoline => 745.0,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Fuel::Diesel => "diesel",
            Fuel::Gasoline => "gasoline",
        }
    }
}

/// Which machine cranks the engine.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StarterKind {
    /// 12 V pinion starter, powered from the 12 V net.
    Starter12V,
    /// The belt starter-generator (P0).
    P0,
    /// The P2 machine through the slipping separation clutch.
    P2,
}

/// Engine start: crank torque at the crankshaft for `crank_time_s`, at a
/// mean crank speed; the mechanical energy T·ω·t is what cranking costs
/// (friction, compression, flywheel) and ends up as heat.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Start {
    pub starter: StarterKind,
    pub crank_time_s: f64,
    pub crank_torque_nm: f64,
    pub crank_speed_radps: f64,
    /// Electrical → mechanical efficiency of a 12 V starter.
    pub starter_eff: f64,
}

impl Start {
    /// Mechanical cranking power at the crankshaft, W.
    pub fn crank_power_w(&self) -> f64 {
        self.crank_torque_nm * self.crank_speed_radps
    }
}

#[derive(Clone, Debug)]
pub struct Engine {
    pub fuel: Fuel,
    pub idle_radps: f64,
    pub max_radps: f64,
    /// Full-load brake torque over speed (rad/s), N·m.
    pub full_load: Table1,
    /// Drag (motoring) torque over speed, N·m, ≤ 0.
    pub drag: Table1,
    /// Fuel rate g/s over (speed rad/s, brake torque N·m), fully warm.
    pub fuel_hot: Table2,
    /// Cold map (coolant at `cold_temp_c`), if any.
    pub fuel_cold: Option<Table2>,
    /// Coolant temperature of the cold map (weight 1) and of the hot map (weight 0), °C.
    pub cold_temp_c: f64,
    pub hot_temp_c: f64,
    pub start: Start,
    /// Rate at which a decoupled engine follows a speed request, rad/s².
    pub free_speed_rate_radps2: f64,
}

/// Which of the engine's tables share breakpoints, so that one axis lookup
/// serves several of them (same values as separate lookups, fewer searches).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct EngineAxes {
    /// Full-load and drag curves have the same speed axis.
    pub curves: bool,
    /// The drag curve's speed axis is the fuel maps' speed axis, and the cold
    /// map (if any) has the hot map's axes.
    pub fuel: bool,
}

impl Engine {
    pub fn shared_axes(&self) -> EngineAxes {
        EngineAxes {
            curves: self.full_load.same_axis(&self.drag),
            fuel: self.drag.axis() == self.fuel_hot.x_axis()
                && self.fuel_cold.as_ref().is_none_or(|c| c.same_axes(&self.fuel_hot)),
        }
    }

    /// (`torque_max_nm`, `torque_drag_nm`) at `w`, one lookup when `ax.curves`.
    #[inline]
    pub fn torque_limits_nm(&self, w: f64, ax: EngineAxes) -> (f64, f64) {
        if !ax.curves {
            return (self.torque_max_nm(w), self.torque_drag_nm(w));
        }
        let (i, t) = self.full_load.axis().locate(w);
        let max = if w > self.max_radps * 1.02 {
            0.0
        } else {
            self.full_load.at(i, t).max(0.0)
        };
        (max, self.drag.at(i, t).min(0.0))
    }

    /// [`Engine::fuel_rate_gps`] with two axis lookups instead of five when `ax.fuel`.
    #[inline]
    pub fn fuel_rate_gps_with(&self, w: f64, t: f64, cold_w: f64, ax: EngineAxes) -> f64 {
        if !ax.fuel {
            return self.fuel_rate_gps(w, t, cold_w);
        }
        let lw = self.fuel_hot.x_axis().locate(w);
        if t <= self.drag.at(lw.0, lw.1).min(0.0) {
            return 0.0; // fuel cut-off
        }
        let lt = self.fuel_hot.y_axis().locate(t);
        let hot = self.fuel_hot.at(lw, lt);
        let f = match (&self.fuel_cold, cold_w > 0.0) {
            (Some(c), true) => hot + cold_w * (c.at(lw, lt) - hot),
            _ => hot,
        };
        f.max(0.0)
    }

    #[inline]
    pub fn torque_max_nm(&self, w: f64) -> f64 {
        if w > self.max_radps * 1.02 {
            0.0
        } else {
            self.full_load.eval(w).max(0.0)
        }
    }

    #[inline]
    pub fn torque_drag_nm(&self, w: f64) -> f64 {
        self.drag.eval(w).min(0.0)
    }

    /// Weight of the cold map for a coolant temperature (1 cold … 0 hot).
    #[inline]
    pub fn cold_weight(&self, coolant_c: f64) -> f64 {
        if self.fuel_cold.is_none() {
            return 0.0;
        }
        ((self.hot_temp_c - coolant_c) / (self.hot_temp_c - self.cold_temp_c)).clamp(0.0, 1.0)
    }

    /// Fuel rate of a running engine, g/s, at speed `w` and brake torque `t`,
    /// blended by `cold_w` (from [`Engine::cold_weight`]). Never negative.
    #[inline]
    pub fn fuel_rate_gps(&self, w: f64, t: f64, cold_w: f64) -> f64 {
        if t <= self.torque_drag_nm(w) {
            return 0.0; // fuel cut-off
        }
        let hot = self.fuel_hot.eval(w, t);
        let f = match (&self.fuel_cold, cold_w > 0.0) {
            (Some(c), true) => hot + cold_w * (c.eval(w, t) - hot),
            _ => hot,
        };
        f.max(0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn engine() -> Engine {
        let rpm = std::f64::consts::PI / 30.0;
        let w = vec![800.0 * rpm, 2000.0 * rpm, 4000.0 * rpm];
        let t = vec![-30.0, 0.0, 100.0, 200.0];
        // Willans-like: fuel ∝ (T + 30)·ω.
        let z: Vec<f64> = w
            .iter()
            .flat_map(|&wi| t.iter().map(move |&ti| (ti + 30.0) * wi / 0.4 / 42_800.0))
            .collect();
        let cold: Vec<f64> = z.iter().map(|f| f * 1.2).collect();
        Engine {
            fuel: Fuel::Diesel,
            idle_radps: 800.0 * rpm,
            max_radps: 4500.0 * rpm,
            full_load: Table1::new(w.clone(), vec![150.0, 250.0, 200.0]).unwrap(),
            drag: Table1::new(w.clone(), vec![-20.0, -30.0, -45.0]).unwrap(),
            fuel_hot: Table2::new(w.clone(), t.clone(), z).unwrap(),
            fuel_cold: Some(Table2::new(w, t, cold).unwrap()),
            cold_temp_c: 20.0,
            hot_temp_c: 70.0,
            start: Start {
                starter: StarterKind::Starter12V,
                crank_time_s: 0.5,
                crank_torque_nm: 60.0,
                crank_speed_radps: 250.0 * rpm,
                starter_eff: 0.5,
            },
            free_speed_rate_radps2: 200.0,
        }
    }

    #[test]
    fn co2_factors() {
        assert_eq!(Fuel::Diesel.co2_per_fuel(), 3.16);
        assert_eq!(Fuel::Gasoline.co2_per_fuel(), 3.17);
    }

    #[test]
    fn curves_and_fuel_cut() {
        let e = engine();
        let w = 2000.0 * std::f64::consts::PI / 30.0;
        assert_eq!(e.torque_max_nm(w), 250.0);
        assert_eq!(e.torque_drag_nm(w), -30.0);
        assert_eq!(e.torque_max_nm(10_000.0), 0.0);
        assert!(e.fuel_rate_gps(w, -30.0, 0.0).abs() < 1e-12);
        assert!(e.fuel_rate_gps(w, 100.0, 0.0) > e.fuel_rate_gps(w, 0.0, 0.0));
        // Idle fuel of a running engine at zero brake torque is positive.
        assert!(e.fuel_rate_gps(e.idle_radps, 0.0, 0.0) > 0.0);
    }

    #[test]
    fn cold_map_blend_by_coolant_temperature() {
        let e = engine();
        let w = 2000.0 * std::f64::consts::PI / 30.0;
        let hot = e.fuel_rate_gps(w, 100.0, 0.0);
        assert_eq!(e.cold_weight(20.0), 1.0);
        assert_eq!(e.cold_weight(90.0), 0.0);
        assert!((e.cold_weight(45.0) - 0.5).abs() < 1e-12);
        let mid = e.fuel_rate_gps(w, 100.0, e.cold_weight(45.0));
        assert!((mid / hot - 1.1).abs() < 1e-9);
    }

    #[test]
    fn shared_axis_lookups_match_separate_ones() {
        let e = engine();
        let ax = e.shared_axes();
        assert!(ax.curves && ax.fuel);
        let rpm = std::f64::consts::PI / 30.0;
        for n in [0.0, 700.0, 800.0, 1500.0, 3999.0, 4700.0, 9000.0] {
            let w = n * rpm;
            let (m, d) = e.torque_limits_nm(w, ax);
            assert_eq!((m, d), (e.torque_max_nm(w), e.torque_drag_nm(w)));
            for t in [-50.0, -25.0, 0.0, 55.0, 250.0] {
                for c in [0.0, 0.3, 1.0] {
                    let f = e.fuel_rate_gps_with(w, t, c, ax);
                    assert_eq!(f.to_bits(), e.fuel_rate_gps(w, t, c).to_bits());
                }
            }
        }
    }

    #[test]
    fn crank_energy() {
        let e = engine();
        let p = e.start.crank_power_w();
        assert!((p - 60.0 * 250.0 * std::f64::consts::PI / 30.0).abs() < 1e-9);
    }
}
