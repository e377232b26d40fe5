//! Shared helpers for the simulation tests.
#![allow(dead_code)]

pub mod random_inputs;
pub mod test_controller;
pub mod vehicles;

use emsc::cycle::SampledCycle;
use emsc::sim::{simulate, Plant, PlantOptions, RoadLoadSet, SimOptions, SimResult};
use emsc::vehicle::spec::VehicleSpec;
use test_controller::TestController;

pub const REFERENCE: [&str; 3] = ["v1_p0_mhev", "v2_p0p2_phev", "v3_p2_phev"];
pub const ALL: [&str; 10] = [
    "v1_p0_mhev",
    "v2_p0p2_phev",
    "v3_p2_phev",
    "bev_compact",
    "conv_gasoline",
    "p2p4_phev",
    "series_rex",
    "prius_c_split",
    "bev_awd",
    "p0p3_phev",
];

pub fn spec(stem: &str) -> VehicleSpec {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("vehicles")
        .join(format!("{stem}.ron"));
    let src = std::fs::read_to_string(&p).unwrap();
    emsc::vehicle::parse(&format!("vehicles/{stem}.ron"), &src).unwrap_or_else(|e| panic!("{e}"))
}

pub fn plant(stem: &str, rl: RoadLoadSet) -> Plant {
    Plant::from_spec(
        &spec(stem),
        &PlantOptions {
            road_load: rl,
            ..Default::default()
        },
    )
    .unwrap()
}

pub fn cycle(name: &str, dt: f64) -> SampledCycle {
    emsc::cycle::bundled(name).unwrap().resample(dt).unwrap()
}

/// Road-load set matching the cycle.
pub fn rl_for(cycle: &str) -> RoadLoadSet {
    if cycle == "nedc" {
        RoadLoadSet::Nedc
    } else {
        RoadLoadSet::Wltp
    }
}

pub fn run(stem: &str, cyc: &str, dt: f64) -> SimResult {
    let p = plant(stem, rl_for(cyc));
    let c = cycle(cyc, dt);
    let mut ctrl = TestController::for_plant(&p);
    simulate(&p, &c, &mut ctrl, &SimOptions::default())
}

/// Slots native code keeps in the slot file like the interpreter (besides
/// the outputs): the machines' states and timers. The rest of the state it
/// carries between steps only as far as the next step reads it, which the
/// outputs of every step check.
#[allow(dead_code)]
pub fn carried(k: emsc::lower::ir::SlotKind) -> bool {
    use emsc::lower::ir::SlotKind::*;
    matches!(k, StateReg | Timer | Output)
}

/// The property tests' configuration: `cases` inputs from a fixed seed, so
/// that every run (CI's and a user's) draws the same inputs and a failure
/// is reproducible; nothing is written back to the source tree.
pub fn proptest_config(cases: u32) -> proptest::test_runner::Config {
    proptest::test_runner::Config {
        cases,
        rng_seed: proptest::test_runner::RngSeed::Fixed(0x656d_7363),
        failure_persistence: None,
        ..proptest::test_runner::Config::default()
    }
}

/// The VM against the IR reference interpreter after one step of both:
/// the outputs (`want`, the interpreter's) and every named slot to the
/// bit (the VM's slots above the IR's are its temporaries). `Err` names
/// the first difference.
pub fn vm_equals_ir(ir: &emsc::lower::ir::Ir, want: &[f64], ir_slots: &[f64], vm: &emsc::vm::Vm) -> Result<(), String> {
    let got: Vec<f64> = vm.output_values().collect();
    if want.len() != got.len() || want.iter().zip(&got).any(|(a, b)| a.to_bits() != b.to_bits()) {
        return Err(format!("outputs: IR {want:?} VM {got:?}"));
    }
    for (i, s) in ir.slots.iter().enumerate() {
        if ir_slots[i].to_bits() != vm.slots()[i].to_bits() {
            return Err(format!("slot {}: IR {} VM {}", s.name, ir_slots[i], vm.slots()[i]));
        }
    }
    Ok(())
}
