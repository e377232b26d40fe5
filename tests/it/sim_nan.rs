//! No NaN or infinity in any trace, over randomised vehicles within physical
//! ranges (mass, road load, battery size, motor size, gearing, ...) and over
//! randomised compositions of every bundled topology (the e-axle's ratio and
//! efficiency, the planetary's tooth counts, the genset's speed rate). A
//! failure names the step and the signal.

use crate::common;
use emsc::sim::{simulate, Plant, PlantOptions, SimOptions};
use proptest::prelude::*;

fn scale_curve(c: &mut emsc::vehicle::spec::TorqueCurve, k: f64) {
    for t in &mut c.torque_nm {
        *t *= k;
    }
}

proptest! {
    #![proptest_config(common::proptest_config(32))]
    #[test]
    fn traces_stay_finite(
        which in 0usize..common::ALL.len(),
        mass in 0.6f64..1.8,
        f0 in 0.3f64..3.0,
        f2 in 0.3f64..3.0,
        cap in 0.2f64..4.0,
        motor in 0.2f64..3.0,
        final_drive in 0.7f64..1.4,
        soc in 0.0f64..1.0,
        grade in -0.08f64..0.08,
        aux in 0.0f64..3000.0,
        p4_ratio in 0.5f64..1.6,
        p4_eff in 0.85f64..1.0,
        sun in 20u32..45,
        ring in 55u32..100,
        rate in 0.2f64..5.0,
    ) {
        let stem = common::ALL[which];
        let mut s = common::spec(stem);
        for rl in [&mut s.road_load.nedc, &mut s.road_load.wltp] {
            rl.test_mass_kg *= mass;
            rl.f0_n *= f0;
            rl.f2_n_per_kmh2 *= f2;
        }
        s.body.curb_mass_kg *= mass.min(1.0);
        if let Some(b) = &mut s.battery {
            b.cell_capacity_ah *= cap;
        }
        if let Some(m) = &mut s.p2 {
            for c in [&mut m.peak_torque, &mut m.cont_torque] { scale_curve(c, motor); }
            if let Some(c) = &mut m.peak_gen_torque { scale_curve(c, motor); }
            if let Some(c) = &mut m.cont_gen_torque { scale_curve(c, motor); }
        }
        s.transmission.final_drive_ratio *= final_drive;
        s.electrical.aux_load_w = aux;
        if let Some(p4) = &mut s.p4 {
            p4.ratio *= p4_ratio;
            p4.gear_efficiency = p4_eff;
        }
        if let Some(g) = &mut s.planetary {
            g.sun_teeth = f64::from(sun);
            g.ring_teeth = f64::from(ring);
        }
        if let Some(e) = &mut s.engine {
            e.free_speed_rate_rpm_per_s *= rate;
        }
        let p = Plant::from_spec(&s, &PlantOptions { soc0: Some(soc), ..Default::default() }).unwrap();
        let mut c = emsc::cycle::bundled("wltc3b").unwrap();
        for g in &mut c.grade_rad { *g = grade; }
        let c = c.resample(0.5).unwrap();
        let mut ctrl = common::test_controller::TestController::for_plant(&p);
        let r = simulate(&p, &c, &mut ctrl, &SimOptions::default());
        if let Some((k, name)) = r.trace.first_non_finite() {
            prop_assert!(false, "{stem}: non-finite `{name}` at step {k} (t = {} s)", k as f64 * 0.5);
        }
        let j = serde_json::to_string(&r.summary).unwrap();
        prop_assert!(!j.contains("NaN") && !j.contains("null"), "{stem}: summary {j}");
    }
}
