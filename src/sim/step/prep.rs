//! Per-run constants of the plant.

use crate::physics::engine::EngineAxes;
use crate::sim::plant::Plant;

/// Per-run constants of the plant that the step would otherwise derive again
/// every step (the plant is borrowed for the whole run, so they stay valid).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Prep {
    /// Crank torque per P0 torque: the belt ratio, or for a power split the
    /// carrier-to-sun torque ratio (Zs + Zr)/Zs.
    pub(super) belt: f64,
    /// A power split: the P0 (MG1) turns at belt·ω_engine − `ring_k`·ω_ring,
    /// and `ring_share` of the engine's torque reaches the ring.
    pub(super) split: bool,
    pub(super) ring_k: f64,
    pub(super) ring_share: f64,
    pub(super) idle: f64,
    pub(super) launch: f64,
    /// The idle governor's clamp: drag and full-load torque at idle.
    pub(super) drag_idle_nm: f64,
    pub(super) max_idle_nm: f64,
    pub(super) lhv_j_per_g: f64,
    pub(super) co2_per_fuel: f64,
    /// Which tables share axes (one lookup serves several).
    pub(super) eng_axes: EngineAxes,
    pub(super) p0_shared: bool,
    pub(super) p2_shared: bool,
    pub(super) p3_shared: bool,
    pub(super) p4_shared: bool,
    pub(super) r_shared: bool,
    pub(super) shift_shared: bool,
}

impl Prep {
    pub(crate) fn new(p: &Plant) -> Prep {
        let eng = p.engine.as_ref().map(|e| &e.engine);
        let idle = eng.map(|e| e.idle_radps).unwrap_or(0.0);
        Prep {
            belt: match (&p.planetary, &p.p0) {
                (Some(g), Some(_)) => g.carrier_per_sun(),
                (None, Some(p0)) => p0.belt_ratio,
                _ => 0.0,
            },
            split: p.planetary.is_some() && p.p0.is_some(),
            ring_k: p.planetary.map(|g| g.ring_per_sun()).unwrap_or(0.0),
            ring_share: p.planetary.map(|g| g.ring_share()).unwrap_or(0.0),
            idle,
            launch: p.launch_radps.max(idle),
            drag_idle_nm: eng.map(|e| e.torque_drag_nm(idle)).unwrap_or(0.0),
            max_idle_nm: eng.map(|e| e.torque_max_nm(idle)).unwrap_or(0.0),
            lhv_j_per_g: eng.map(|e| e.fuel.lhv_j_per_g()).unwrap_or(0.0),
            co2_per_fuel: p.fuel().map(|f| f.co2_per_fuel()).unwrap_or(0.0),
            eng_axes: eng.map(|e| e.shared_axes()).unwrap_or_default(),
            p0_shared: p.p0.as_ref().is_some_and(|m| m.motor.curves_share_axis()),
            p2_shared: p.p2.as_ref().is_some_and(|m| m.curves_share_axis()),
            p3_shared: p.p3.as_ref().is_some_and(|m| m.motor.curves_share_axis()),
            p4_shared: p.p4.as_ref().is_some_and(|m| m.motor.curves_share_axis()),
            r_shared: p.battery.as_ref().is_some_and(|b| b.r_maps_share_axes()),
            shift_shared: p.gearbox.rule.as_ref().is_some_and(|r| r.shares_axis()),
        }
    }
}

impl Prep {
    /// P0 (MG1) shaft speed for engine speed `w_e` and ring (output shaft)
    /// speed `w_ring`: the belt's, or the sun's by Willis' equation
    /// (`Planetary::sun_speed`, here over the ratios precomputed once).
    #[inline(always)]
    pub(super) fn p0_speed(&self, w_e: f64, w_ring: f64) -> f64 {
        if self.split {
            w_e * self.belt - self.ring_k * w_ring
        } else {
            w_e * self.belt
        }
    }
}
