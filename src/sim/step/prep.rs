//! Per-run constants of the plant.

use crate::physics::engine::EngineAxes;
use crate::sim::plant::Plant;

/// Per-run constants of the plant that the step would otherwise derive again
/// every step (the plant is borrowed for the whole run, so they stay valid).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Prep {
    pub(super) belt: f64,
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
    pub(super) p4_shared: bool,
    pub(super) r_shared: bool,
    pub(super) shift_shared: bool,
}

impl Prep {
    pub(crate) fn new(p: &Plant) -> Prep {
        let eng = p.engine.as_ref().map(|e| &e.engine);
        let idle = eng.map(|e| e.idle_radps).unwrap_or(0.0);
        Prep {
            belt: p.p0.as_ref().map(|p| p.belt_ratio).unwrap_or(0.0),
            idle,
            launch: p.launch_radps.max(idle),
            drag_idle_nm: eng.map(|e| e.torque_drag_nm(idle)).unwrap_or(0.0),
            max_idle_nm: eng.map(|e| e.torque_max_nm(idle)).unwrap_or(0.0),
            lhv_j_per_g: eng.map(|e| e.fuel.lhv_j_per_g()).unwrap_or(0.0),
            co2_per_fuel: p.fuel().map(|f| f.co2_per_fuel()).unwrap_or(0.0),
            eng_axes: eng.map(|e| e.shared_axes()).unwrap_or_default(),
            p0_shared: p.p0.as_ref().is_some_and(|m| m.motor.curves_share_axis()),
            p2_shared: p.p2.as_ref().is_some_and(|m| m.curves_share_axis()),
            p4_shared: p.p4.as_ref().is_some_and(|m| m.motor.curves_share_axis()),
            r_shared: p.battery.as_ref().is_some_and(|b| b.r_maps_share_axes()),
            shift_shared: p.gearbox.rule.as_ref().is_some_and(|r| r.shares_axis()),
        }
    }
}
