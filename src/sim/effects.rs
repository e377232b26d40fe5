//! Model extensions used by the sim-to-real gap tool (`emsc gap`, see
//! `docs/gap.md`): each is a small parametric change of the plant with a
//! neutral default. With [`Effects::default`] the plant is bit-identical to
//! the plain model (every hook is skipped when its parameter is neutral).
//!
//! Static parameters (mass, road load, driveline loss, regen share, battery
//! resistance over temperature) are applied once by [`Plant::with_effects`];
//! dynamic ones (extra HV loads, warm-up fuel penalty, fuel per engine start)
//! are read by the step loop (`step.rs`, hooks marked `effects:`).
//! Grade, SOC bias and signal delay act on the replayed cycle, the initial
//! state and the comparison, not on the plant.

use super::plant::{Plant, PlantError, PlantFault};
use crate::physics::map::Table2;

/// Parameters of the model extensions (all neutral by default).
#[derive(Clone, Debug, PartialEq)]
pub struct Effects {
    /// `aux_load`: extra constant electrical load on the traction-battery bus, W.
    pub hv_load_w: f64,
    /// `hvac_load` / measured auxiliary input: extra HV load per simulation
    /// step, W (index = step; missing steps add nothing). Empty = none.
    pub hv_load_series_w: Vec<f64>,
    /// `mass`: extra test mass, kg.
    pub mass_kg: f64,
    /// `road_load`: coast-down corrections ΔF0 (N), ΔF1 (N/(km/h)), ΔF2 (N/(km/h)²).
    pub df0_n: f64,
    pub df1_n_per_kmh: f64,
    pub df2_n_per_kmh2: f64,
    /// `drivetrain_loss`: extra driveline loss, fraction; every gear efficiency × (1 − k).
    pub driveline_loss_frac: f64,
    /// `regen_limit`: the regenerative share of a braking request × (1 − r).
    pub regen_reduction: f64,
    /// `battery_temperature`: pack resistance × (1 + k · max(0, T_ref − T)), k in 1/K.
    pub battery_r_per_k: f64,
    /// Reference temperature of `battery_r_per_k`, °C.
    pub battery_r_ref_c: f64,
    /// `cold_start`: extra fuel c · w (g/s) while the engine runs,
    /// w = clamp((T_hot − T_coolant)/(T_hot − T_cold), 0, 1): the
    /// load-independent excess of a cold engine (friction of cold oil, fast
    /// idle, catalyst heating).
    pub cold_start_gps: f64,
    pub cold_start_hot_c: f64,
    pub cold_start_cold_c: f64,
    /// `engine_start_penalty`: extra fuel per engine start, g.
    pub start_fuel_g: f64,
    /// `engine_efficiency` (base calibration): fuel × (1 + k).
    pub fuel_scale_frac: f64,
    /// `battery_power_limit`: the shares of the bounds of the pack's
    /// discharge and charge power limits
    /// ([`crate::physics::battery::Battery::power_limit_bounds`]) a derating
    /// BMS takes away (a failing block, a cold or hot pack), 0..1.
    pub battery_dis_cut: f64,
    pub battery_chg_cut: f64,
}

impl Default for Effects {
    fn default() -> Self {
        Effects {
            hv_load_w: 0.0,
            hv_load_series_w: Vec::new(),
            mass_kg: 0.0,
            df0_n: 0.0,
            df1_n_per_kmh: 0.0,
            df2_n_per_kmh2: 0.0,
            driveline_loss_frac: 0.0,
            regen_reduction: 0.0,
            battery_r_per_k: 0.0,
            battery_r_ref_c: 25.0,
            cold_start_gps: 0.0,
            cold_start_hot_c: 70.0,
            cold_start_cold_c: 20.0,
            start_fuel_g: 0.0,
            fuel_scale_frac: 0.0,
            battery_dis_cut: 0.0,
            battery_chg_cut: 0.0,
        }
    }
}

impl Effects {
    /// Extra HV bus load at step `k`, W (0 when none).
    #[inline]
    pub fn hv_load_at(&self, k: usize) -> f64 {
        self.hv_load_w + self.hv_load_series_w.get(k).copied().unwrap_or(0.0)
    }

    /// Whether any HV load hook is active.
    #[inline]
    pub fn has_hv_load(&self) -> bool {
        self.hv_load_w != 0.0 || !self.hv_load_series_w.is_empty()
    }

    /// Warm-up weight of the `cold_start` penalty at a coolant temperature, 0..1.
    #[inline]
    pub fn cold_weight(&self, coolant_c: f64) -> f64 {
        let span = (self.cold_start_hot_c - self.cold_start_cold_c).max(1.0);
        ((self.cold_start_hot_c - coolant_c) / span).clamp(0.0, 1.0)
    }

    /// Whether a fuel hook is active.
    #[inline]
    pub fn has_fuel(&self) -> bool {
        self.cold_start_gps != 0.0 || self.start_fuel_g != 0.0 || self.fuel_scale_frac != 0.0
    }
}

impl Plant {
    /// The plant with `e` applied: static parameters change the components
    /// here, dynamic ones are kept for the step loop.
    pub fn with_effects(mut self, e: &Effects) -> Result<Plant, PlantError> {
        let fail = |field: &str, reason: PlantFault| PlantError {
            vehicle: self.name.clone(),
            field: format!("effects.{field}"),
            reason,
        };
        if e.mass_kg != 0.0 {
            let m = self.body.mass_kg + e.mass_kg;
            if !(m.is_finite() && m > 0.0) {
                return Err(fail("mass_kg", PlantFault::MassNotPositive(m)));
            }
            let factor = self.body.m_eq_kg / self.body.mass_kg;
            self.body.mass_kg = m;
            self.body.m_eq_kg = m * factor;
            self.driver.m_eq_kg = self.body.m_eq_kg;
        }
        if e.df0_n != 0.0 || e.df1_n_per_kmh != 0.0 || e.df2_n_per_kmh2 != 0.0 {
            self.body.f0_n += e.df0_n;
            self.body.f1_n_per_mps += e.df1_n_per_kmh * 3.6;
            self.body.f2_n_per_mps2 += e.df2_n_per_kmh2 * 3.6 * 3.6;
        }
        if e.driveline_loss_frac != 0.0 {
            let k = 1.0 - e.driveline_loss_frac;
            if !(k.is_finite() && k > 0.05 && k < 1.5) {
                return Err(fail(
                    "driveline_loss_frac",
                    PlantFault::NoEfficiency(e.driveline_loss_frac),
                ));
            }
            for eta in &mut self.gearbox.efficiency {
                *eta = (*eta * k).min(1.0);
            }
        }
        if e.regen_reduction != 0.0 {
            let k = (1.0 - e.regen_reduction).clamp(0.0, 2.0);
            self.brakes.regen_share = self
                .brakes
                .regen_share
                .scaled(1.0, 1.0, k)
                .map_err(|x| fail("regen_reduction", x.into()))?;
        }
        if e.battery_r_per_k != 0.0 {
            if let Some(b) = &mut self.battery {
                let f = |t: f64| 1.0 + e.battery_r_per_k * (e.battery_r_ref_c - t).max(0.0);
                b.r_discharge = scale_over_temp(&b.r_discharge, e.battery_r_ref_c, &f)
                    .map_err(|x| fail("battery_r_per_k", x.into()))?;
                b.r_charge = scale_over_temp(&b.r_charge, e.battery_r_ref_c, &f)
                    .map_err(|x| fail("battery_r_per_k", x.into()))?;
            }
        }
        if e.battery_dis_cut != 0.0 || e.battery_chg_cut != 0.0 {
            if let Some(b) = &mut self.battery {
                let (dis, chg) = b.power_limit_bounds();
                let cap = |bound: f64, cut: f64, field: &str| {
                    if (0.0..1.0).contains(&cut) {
                        Ok(bound * (1.0 - cut))
                    } else {
                        Err(fail(field, PlantFault::PowerLimitCut(cut)))
                    }
                };
                b.p_dis_cap_w = cap(dis, e.battery_dis_cut, "battery_dis_cut")?;
                b.p_chg_cap_w = cap(chg, e.battery_chg_cut, "battery_chg_cut")?;
            }
        }
        self.effects = e.clone();
        Ok(self)
    }
}

/// A resistance map over (SOC, temperature) with every value scaled by
/// `f(temperature)`; the reference temperature is added to the grid so the
/// kink of `f` is reproduced exactly by the bilinear interpolation.
fn scale_over_temp(t: &Table2, t_ref: f64, f: &dyn Fn(f64) -> f64) -> Result<Table2, crate::physics::map::MapError> {
    let xs = t.x_axis().points().to_vec();
    let mut ys = t.y_axis().points().to_vec();
    if !ys.contains(&t_ref) && t_ref > ys[0] && t_ref < ys[ys.len() - 1] {
        ys.push(t_ref);
        ys.sort_by(f64::total_cmp);
    }
    // Extend the grid 30 K below its first point so the penalty keeps growing there.
    let low = ys[0] - 30.0;
    ys.insert(0, low);
    let rows: Vec<Vec<f64>> = xs
        .iter()
        .map(|&x| {
            ys.iter()
                .map(|&y| t.eval(x, y.max(t.y_axis().first())) * f(y))
                .collect()
        })
        .collect();
    Table2::from_rows(xs, ys, &rows)
}
