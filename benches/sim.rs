//! One WLTC 3b run at dt = 0.1 s per reference vehicle with the test controller.
//!
//! * `wltc3b_dt0.1`: the physics with the test controller: reset and re-run
//!   one [`emsc::sim::Simulation`] (every step writes its trace row; the summary
//!   is built each time), as a sweep over calibrations would. The 6.6 MB trace
//!   is allocated once, so the figure is the step loop, not page faults.
//! * `wltc3b_dt0.1_notrace`: the same without a trace, the cycle's grid
//!   walked in order, as `emsc run` runs without `--trace`.
//! * `wltc3b_dt0.1_alloc`: [`emsc::sim::simulate`] as `emsc run` calls it,
//!   including the fresh trace allocation.
//! * `wltc3b_dt0.1_ems`: the product's path: each vehicle's own compiled
//!   `.ems` strategy (set up by [`emsc::setup::load`] exactly as `emsc run`
//!   does) in the VM, through [`emsc::sim::simulate`].
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use emsc::hcu::Controller;

#[path = "../tests/it/common/test_controller.rs"]
mod test_controller;

const STEMS: [&str; 8] = [
    "v1_p0_mhev",
    "v2_p0p2_phev",
    "v3_p2_phev",
    "bev_compact",
    "conv_gasoline",
    "p2p4_phev",
    "series_rex",
    "prius_c_split",
];

fn plant(stem: &str) -> emsc::sim::Plant {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("vehicles")
        .join(format!("{stem}.ron"));
    let src = std::fs::read_to_string(&p).unwrap();
    let spec = emsc::vehicle::parse(stem, &src).unwrap();
    emsc::sim::Plant::from_spec(&spec, &Default::default()).unwrap()
}

fn bench(c: &mut Criterion) {
    let cyc = emsc::cycle::bundled("wltc3b").unwrap().resample(0.1).unwrap();
    let opts = emsc::sim::SimOptions::default();
    let mut g = c.benchmark_group("wltc3b_dt0.1");
    g.throughput(Throughput::Elements(cyc.n as u64));
    for stem in STEMS {
        let plant = plant(stem);
        let mut ctrl = test_controller::TestController::for_plant(&plant);
        let mut sim = emsc::sim::Simulation::new(&plant, &cyc, &opts);
        g.bench_function(stem, |b| {
            b.iter(|| {
                ctrl.reset();
                sim.reset();
                sim.run(&mut ctrl);
                std::hint::black_box(sim.summary().fuel_g)
            })
        });
    }
    g.finish();
    // As `emsc run` runs without `--trace`: the grid walked in order, no rows.
    let cycle = emsc::cycle::bundled("wltc3b").unwrap();
    let grid = emsc::cycle::Grid::new(&cycle, 0.1).unwrap();
    let quiet = emsc::sim::SimOptions {
        record_trace: false,
        ..Default::default()
    };
    let mut g = c.benchmark_group("wltc3b_dt0.1_notrace");
    g.throughput(Throughput::Elements(grid.n as u64));
    for stem in STEMS {
        let plant = plant(stem);
        let mut ctrl = test_controller::TestController::for_plant(&plant);
        g.bench_function(stem, |b| {
            b.iter(|| {
                ctrl.reset();
                let mut sim = emsc::sim::Simulation::on_grid(&plant, grid.clone(), &quiet);
                sim.run(&mut ctrl);
                std::hint::black_box(sim.summary().fuel_g)
            })
        });
    }
    g.finish();
    let mut g = c.benchmark_group("wltc3b_dt0.1_alloc");
    g.throughput(Throughput::Elements(cyc.n as u64));
    for stem in STEMS {
        let plant = plant(stem);
        let mut ctrl = test_controller::TestController::for_plant(&plant);
        g.bench_function(stem, |b| {
            b.iter(|| {
                let r = emsc::sim::simulate(&plant, &cyc, &mut ctrl, &opts);
                std::hint::black_box(r.summary.fuel_g)
            })
        });
    }
    g.finish();
}

/// The vehicle and its default strategy, set up as `emsc run` sets them up.
fn setup(stem: &str) -> emsc::setup::Setup {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let vpath = root.join("vehicles").join(format!("{stem}.ron"));
    let read =
        |p: &std::path::Path| emsc::diag::SourceFile::new(p.display().to_string(), std::fs::read_to_string(p).unwrap());
    let vehicle = emsc::setup::Vehicle::parse(read(&vpath)).unwrap();
    let strategy = read(&vehicle.default_strategy_path(&vpath));
    let opts = emsc::setup::SetupOptions {
        dt_s: 0.1,
        ..Default::default()
    };
    emsc::setup::load(vehicle, strategy, &opts).unwrap()
}

fn bench_ems(c: &mut Criterion) {
    let cyc = emsc::cycle::bundled("wltc3b").unwrap().resample(0.1).unwrap();
    let opts = emsc::sim::SimOptions::default();
    let mut g = c.benchmark_group("wltc3b_dt0.1_ems");
    g.throughput(Throughput::Elements(cyc.n as u64));
    for stem in STEMS {
        let s = setup(stem);
        g.bench_function(stem, |b| {
            b.iter(|| {
                let mut vm = s.controller();
                let r = emsc::sim::simulate(&s.plant, &cyc, &mut vm, &opts);
                std::hint::black_box(r.summary.fuel_g)
            })
        });
    }
    g.finish();
}

/// As `emsc run` runs now: the cycle's grid walked in order, no trace kept,
/// the interpreter; with `--features jit` also the native code.
fn bench_run(c: &mut Criterion) {
    let cycle = emsc::cycle::bundled("wltc3b").unwrap();
    let grid = emsc::cycle::Grid::new(&cycle, 0.1).unwrap();
    let opts = emsc::sim::SimOptions {
        record_trace: false,
        ..Default::default()
    };
    let mut g = c.benchmark_group("wltc3b_dt0.1_run");
    g.throughput(Throughput::Elements(grid.n as u64));
    for stem in STEMS {
        let s = setup(stem);
        #[allow(unused_mut)] // pushed to with the feature jit
        let mut engines: Vec<(&str, emsc::vm::Vm)> = vec![("interp", s.controller())];
        #[cfg(feature = "jit")]
        engines.push(("native", s.compiled.native_vm().unwrap()));
        for (engine, mut vm) in engines {
            g.bench_function(format!("{stem}/{engine}"), |b| {
                b.iter(|| {
                    vm.reset();
                    let mut sim = emsc::sim::Simulation::on_grid(&s.plant, grid.clone(), &opts);
                    sim.run(&mut vm);
                    std::hint::black_box(sim.summary().fuel_g)
                })
            });
        }
    }
    g.finish();
}

criterion_group!(benches, bench, bench_ems, bench_run);
criterion_main!(benches);
