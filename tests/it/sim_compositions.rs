//! Every composition the topology admits runs through the one plant: for each
//! of the twenty-two architectures a vehicle is composed from bundled parts
//! (an e-axle added to a series, a power split or a BEV, a P0 added to a
//! P2+P4, the gearbox machine taken out of one, the e-axle's machine put on
//! the gearbox output as a P3), checked clean, randomised
//! within physical ranges and run over WLTC or NEDC with the test controller. The
//! traces stay finite, the energy audit closes within 0.5 %, the SOC stays
//! within [0, 100] % and the car drives the cycle's distance within 2 %.

use crate::common;
use emsc::hcu::Architecture;
use emsc::sim::{simulate, Plant, PlantOptions, SimOptions};
use emsc::vehicle::spec::{StarterSpec, VehicleSpec};
use emsc::vehicle::topology::{Topology, TopologySpec};
use proptest::prelude::*;

/// A vehicle of architecture `a` from bundled parts.
fn compose(a: Architecture) -> VehicleSpec {
    let t = Topology::of_architecture(a);
    let mut s = match (t.coupling, t.engine) {
        (emsc::vehicle::spec::CouplingSpec::Planetary, _) => common::spec("prius_c_split"),
        (emsc::vehicle::spec::CouplingSpec::None, true) => common::spec("series_rex"),
        (emsc::vehicle::spec::CouplingSpec::None, false) => common::spec("bev_compact"),
        _ => common::spec("p2p4_phev"),
    };
    let donor_p4 = common::spec("p2p4_phev").p4;
    if t.p4 {
        s.p4 = donor_p4;
        if s.body.drive == emsc::vehicle::spec::Drive::Awd {
            s.body.drive = emsc::vehicle::spec::Drive::Fwd;
        }
    } else {
        s.p4 = None;
    }
    // A P3: the e-axle's machine on the gearbox output, at the same speed
    // over the wheels' (its reduction over the final drive's).
    s.p3 = if t.p3 {
        let mut p = common::spec("p2p4_phev").p4.expect("p2p4_phev has an e-axle");
        p.ratio /= s.transmission.final_drive_ratio;
        Some(p)
    } else {
        None
    };
    if t.engine_clutch() {
        s.p0 = if t.p0.is_some() {
            common::spec("v2_p0p2_phev").p0
        } else {
            None
        };
        if !t.p2 {
            s.p2 = None;
        }
        if let Some(e) = &mut s.engine {
            e.start.starter = if t.p2 {
                StarterSpec::P2
            } else if t.p0.is_some() {
                StarterSpec::P0
            } else {
                StarterSpec::Starter12v
            };
        }
        if !t.has_machine() {
            return common::spec("conv_gasoline");
        }
    }
    // The rated figures of the donors' generated maps do not fit the new mix.
    s.generate = None;
    s.topology = Some(TopologySpec::of(&t));
    s.architecture = None;
    s
}

fn scale_curve(c: &mut emsc::vehicle::spec::TorqueCurve, k: f64) {
    for t in &mut c.torque_nm {
        *t *= k;
    }
}

#[test]
fn every_architecture_composes_into_a_valid_vehicle() {
    for a in Architecture::ALL {
        let s = compose(a);
        let issues = emsc::vehicle::validate::validate(&s);
        assert!(issues.is_empty(), "{a}: {issues:?}");
        assert_eq!(s.architecture(), a);
    }
}

proptest! {
    #![proptest_config(common::proptest_config(42))]
    #[test]
    fn every_composition_runs_finite_and_closes_its_audit(
        which in 0usize..Architecture::ALL.len(),
        mass in 0.8f64..1.4,
        cap in 0.5f64..3.0,
        motor in 0.5f64..2.0,
        p4_ratio in 0.7f64..1.4,
        soc in 0.1f64..0.95,
        grade in -0.04f64..0.04,
        cycle in prop::sample::select(vec!["wltc3b", "nedc"]),
    ) {
        check_composition(which, mass, cap, motor, p4_ratio, soc, grade, cycle)?;
    }
}

/// The power split the randomised search once found too weak for the WLTC
/// on a grade (1.28 × mass, half the battery and MG2, 10 % SOC, +3.7 %):
/// it drives 22.5 of 23.3 km, falling behind only with the pedal floored.
#[test]
fn a_composition_too_weak_for_the_cycle_falls_behind_at_full_pedal() {
    let split = Architecture::ALL
        .iter()
        .position(|a| a.to_string() == "power_split")
        .unwrap();
    check_composition(
        split,
        1.2775853503570438,
        0.5,
        0.5,
        0.7,
        0.1,
        0.03737466307386672,
        "wltc3b",
    )
    .unwrap();
}

/// One composition with its scalings, run on `cycle` under a constant
/// `grade` with the test controller: finite, audit closed, the cycle
/// followed (or missed only at full pedal), SOC within 0–100 %.
#[allow(clippy::too_many_arguments)]
fn check_composition(
    which: usize,
    mass: f64,
    cap: f64,
    motor: f64,
    p4_ratio: f64,
    soc: f64,
    grade: f64,
    cycle: &str,
) -> Result<(), TestCaseError> {
    let a = Architecture::ALL[which];
    let mut s = compose(a);
    for rl in [&mut s.road_load.nedc, &mut s.road_load.wltp] {
        rl.test_mass_kg *= mass;
    }
    s.body.curb_mass_kg *= mass.min(1.0);
    if let Some(b) = &mut s.battery {
        b.cell_capacity_ah *= cap;
    }
    for m in [
        s.p2.as_mut(),
        s.p3.as_mut().map(|p| &mut p.machine),
        s.p4.as_mut().map(|p| &mut p.machine),
    ]
    .into_iter()
    .flatten()
    {
        for c in [&mut m.peak_torque, &mut m.cont_torque] {
            scale_curve(c, motor);
        }
        if let Some(c) = &mut m.peak_gen_torque {
            scale_curve(c, motor);
        }
        if let Some(c) = &mut m.cont_gen_torque {
            scale_curve(c, motor);
        }
    }
    for p in [s.p3.as_mut(), s.p4.as_mut()].into_iter().flatten() {
        p.ratio *= p4_ratio;
    }
    let issues = emsc::vehicle::validate::validate(&s);
    prop_assert!(issues.is_empty(), "{a}: {issues:?}");
    let p = Plant::from_spec(
        &s,
        &PlantOptions {
            soc0: Some(soc),
            ..Default::default()
        },
    )
    .unwrap();
    let mut c = emsc::cycle::bundled(cycle).unwrap();
    for g in &mut c.grade_rad {
        *g = grade;
    }
    let c = c.resample(0.5).unwrap();
    let mut ctrl = common::test_controller::TestController::for_plant(&p);
    let r = simulate(&p, &c, &mut ctrl, &SimOptions::default());
    if let Some((k, name)) = r.trace.first_non_finite() {
        prop_assert!(false, "{a} on {cycle}: non-finite `{name}` at step {k}");
    }
    let audit = r.summary.energy_audit.residual_rel;
    prop_assert!(audit < 0.005, "{a} on {cycle}: audit residual {audit:e}");
    let (d, d0) = (r.summary.distance_km, r.summary.target_distance_km);
    if (d / d0 - 1.0).abs() >= 0.02 {
        // A car too weak for the cycle (a heavy power split with half
        // its MG2 on a 3.7 % grade) falls behind; it must do so with
        // the pedal floored wherever the target holds or rises: the
        // powertrain's limit, not a control fault.
        let v = r.trace.by_name("speed_kmh").unwrap();
        let vt = r.trace.by_name("target_speed_kmh").unwrap();
        let pedal = r.trace.by_name("pedal").unwrap();
        let eased = (1..v.len())
            .filter(|&k| vt[k] - v[k] > 2.0 && vt[k] >= vt[k - 1] && pedal[k] < 0.99)
            .count();
        prop_assert!(
            d < d0 && eased == 0,
            "{a} on {cycle}: drove {d:.2} of {d0:.2} km, {eased} lagging steps below full pedal"
        );
    }
    if s.battery.is_some() {
        let soc = r.trace.by_name("soc_true_pct").unwrap();
        let lo = soc.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = soc.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        prop_assert!(
            (0.0..=100.0).contains(&lo) && (0.0..=100.0).contains(&hi),
            "{a}: SOC {lo}..{hi} %"
        );
    }
    Ok(())
}

/// A seat list of up to three parts, some of them no part at all.
fn seat() -> impl Strategy<Value = Vec<&'static str>> {
    prop::collection::vec(prop::sample::select(vec!["engine", "p0", "p2", "p4", "p3"]), 0..3)
}

proptest! {
    #![proptest_config(common::proptest_config(200))]
    /// Any topology written into a vehicle file is either a valid composition
    /// (named, and it builds a plant) or rejected with the file, a line and
    /// column, and the field; never a panic.
    #[test]
    fn any_topology_is_named_or_rejected_at_its_field(
        crank in seat(),
        sun in seat(),
        input in seat(),
        output in seat(),
        axle in seat(),
        coupling in prop::sample::select(vec!["clutch", "planetary", "none", "k1"]),
        donor in prop::sample::select(vec!["p2p4_phev", "v2_p0p2_phev", "prius_c_split", "bev_compact", "series_rex"]),
    ) {
        let src = std::fs::read_to_string(
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("vehicles/{donor}.ron")),
        ).unwrap();
        let line = src.lines().find(|l| l.trim_start().starts_with("topology:")).unwrap();
        let t = format!(
            "    topology: (crank: [{}], engine_to_gearbox: {coupling}, sun: [{}], gearbox_input: [{}], gearbox_output: [{}], other_axle: [{}]),",
            crank.join(", "), sun.join(", "), input.join(", "), output.join(", "), axle.join(", ")
        );
        match emsc::vehicle::parse("vehicles/x.ron", &src.replace(line, &t)) {
            Ok(spec) => {
                prop_assert!(spec.topology().architecture().is_some(), "{t}: accepted without a name");
                prop_assert!(Plant::from_spec(&spec, &PlantOptions::default()).is_ok(), "{t}");
            }
            Err(e) => {
                let m = e.to_string();
                let loc: Vec<&str> = m.splitn(4, ':').collect();
                prop_assert!(loc.len() == 4 && loc[0] == "vehicles/x.ron", "{t}: {m}");
                prop_assert!(loc[1].parse::<usize>().is_ok() && loc[2].parse::<usize>().is_ok(), "{t}: {m}");
                prop_assert!(!e.fields().is_empty(), "{t}: {m}");
            }
        }
    }
}

/// A P3 drives through the final drive alone: at every step its speed is the
/// wheels' mean speed times its reduction and the final drive; with the
/// engine decoupled the wheels get exactly its torque through those
/// reductions; and a shift, which cuts the torque through the gearbox, leaves
/// the P3's request whole.
#[test]
fn a_p3_turns_with_the_wheels_and_a_shift_does_not_cut_it() {
    use emsc::sim::trace::col;
    let s = compose(Architecture::P3);
    let p3 = s.p3.clone().expect("a P3 composition has a P3");
    let p = Plant::from_spec(
        &s,
        &PlantOptions {
            soc0: Some(0.14),
            ..Default::default()
        },
    )
    .unwrap();
    let c = emsc::cycle::bundled("wltc3b").unwrap().resample(0.1).unwrap();
    let mut ctrl = common::test_controller::TestController::for_plant(&p);
    let r = simulate(&p, &c, &mut ctrl, &SimOptions::default());
    let tr = &r.trace;
    assert!(
        r.summary.energy_audit.residual_rel < 0.005,
        "audit {:e}",
        r.summary.energy_audit.residual_rel
    );
    let (d, d0) = (r.summary.distance_km, r.summary.target_distance_km);
    assert!((d / d0 - 1.0).abs() < 0.02, "drove {d:.2} of {d0:.2} km");
    let ratio = p3.ratio * s.transmission.final_drive_ratio;
    let eff = p3.gear_efficiency * s.transmission.final_drive_efficiency;
    let rpm = std::f64::consts::PI / 30.0;
    let dt = 0.1;
    let col = |c: usize| tr.column(c);
    let (dist, w3, t3, t3_req) = (
        col(col::DISTANCE_M),
        col(col::P3_SPEED_RPM),
        col(col::P3_TORQUE_NM),
        col(col::P3_REQ_TORQUE_NM),
    );
    let (eng_on, clutch, t_w, shift) = (
        col(col::ENGINE_ON),
        col(col::CLUTCH_CLOSED),
        col(col::WHEEL_TORQUE_NM),
        col(col::SHIFT_FACTOR),
    );
    let (t_e, t_e_req) = (col(col::ENGINE_TORQUE_NM), col(col::ENGINE_REQ_TORQUE_NM));
    let r_w = s.body.wheel_radius_m;
    let (mut ev_steps, mut shift_steps, mut shift_whole) = (0, 0, 0);
    for k in 1..tr.n {
        // Speed: the wheels' mean speed over the step (distance / dt).
        let w_expect = (dist[k] - dist[k - 1]) / dt / r_w * ratio;
        assert!(
            (w3[k] * rpm - w_expect).abs() <= 1e-9 * w_expect.abs().max(1.0),
            "step {k}: {} vs {w_expect} rad/s",
            w3[k] * rpm
        );
        // Engine decoupled: the wheels get the P3's torque and nothing else.
        if eng_on[k] < 0.5 && clutch[k] < 0.5 && t3[k] != 0.0 {
            let expect = if t3[k] >= 0.0 {
                t3[k] * ratio * eff
            } else {
                t3[k] * ratio / eff
            };
            assert!(
                (t_w[k] - expect).abs() <= 1e-9 * expect.abs().max(1.0),
                "step {k}: wheel {} vs P3 {expect} N·m",
                t_w[k]
            );
            ev_steps += 1;
        }
        // A shift with the engine coupled and both requesting torque.
        if shift[k] < 1.0 && clutch[k] > 0.5 && t_e_req[k] > 5.0 && t3_req[k].abs() > 1.0 {
            shift_steps += 1;
            assert!(
                t_e[k] <= shift[k] * t_e_req[k] + 1e-9,
                "step {k}: engine {} over its shift share",
                t_e[k]
            );
            if t3[k] == t3_req[k] {
                shift_whole += 1;
            }
        }
    }
    eprintln!("P3: {ev_steps} electric steps, {shift_whole} of {shift_steps} shift steps whole");
    assert!(ev_steps > 1000, "only {ev_steps} electric steps on the P3");
    assert!(shift_steps > 10, "only {shift_steps} shift steps with both torques");
    assert!(
        shift_whole * 10 >= shift_steps * 9,
        "{shift_whole} of {shift_steps} shift steps kept the P3's torque"
    );
}
