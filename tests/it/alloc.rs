//! Nothing allocates in the per-step hot loop: a counting global allocator
//! (this test binary's) sees no allocation inside `Simulation::run` or
//! `Vm::step`, and the whole `simulate` allocates the same for 100 and
//! 10 000 steps. A run on the cycle's grid, summary only or its trace
//! streamed, peaks at the same heap size whatever its length. The counters
//! are per thread, so the other tests of the binary, running in parallel, do
//! not disturb them.

use crate::common;
use emsc::diag::SourceFile;
use emsc::hcu::{Controller, HcuOutputs};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    // Const-initialised and without destructor: usable inside the allocator.
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
    /// Bytes this thread holds (allocated minus freed), and their peak.
    static LIVE: Cell<isize> = const { Cell::new(0) };
    static PEAK: Cell<isize> = const { Cell::new(0) };
}

fn count() {
    // `try_with`: a thread being torn down has no counter any more.
    let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
}

fn held(delta: isize) {
    let _ = LIVE.try_with(|l| {
        let x = l.get() + delta;
        l.set(x);
        let _ = PEAK.try_with(|p| p.set(p.get().max(x)));
    });
}

/// The largest heap this thread holds while `f` runs, in bytes above what it held before.
fn peak_bytes<T>(f: impl FnOnce() -> T) -> isize {
    let start = LIVE.with(|l| l.get());
    PEAK.with(|p| p.set(start));
    let r = f();
    let peak = PEAK.with(|p| p.get());
    drop(r);
    peak - start
}

/// Allocations made so far by the calling thread.
fn allocs() -> usize {
    ALLOCS.with(|c| c.get())
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        count();
        held(l.size() as isize);
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        held(-(l.size() as isize));
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        count();
        held(n as isize - l.size() as isize);
        unsafe { System.realloc(p, l, n) }
    }
}

#[global_allocator]
static A: Counting = Counting;

#[test]
fn no_allocation_per_step() {
    step_loop_does_not_allocate();
    allocations_do_not_grow_with_steps();
}

fn step_loop_does_not_allocate() {
    for stem in common::ALL {
        let p = common::plant(stem, emsc::sim::RoadLoadSet::Wltp);
        let c = common::cycle("wltc3b", 0.1);
        let mut ctrl = common::test_controller::TestController::for_plant(&p);
        let mut sim = emsc::sim::Simulation::new(&p, &c, &emsc::sim::SimOptions::default());
        let before = allocs();
        sim.run(&mut ctrl);
        let after = allocs();
        assert_eq!(
            after - before,
            0,
            "{stem}: {} allocations in the step loop",
            after - before
        );
        let _ = sim.finish();
    }
}

fn allocations_do_not_grow_with_steps() {
    let p = common::plant("v3_p2_phev", emsc::sim::RoadLoadSet::Wltp);
    let count = |dur: f64| {
        let c = emsc::cycle::constant_speed("c", 20.0, dur, 5.0).resample(0.1).unwrap();
        let mut ctrl = common::test_controller::TestController::for_plant(&p);
        let _ = std::hint::black_box(&c);
        let before = allocs();
        let r = emsc::sim::simulate(&p, &c, &mut ctrl, &emsc::sim::SimOptions::default());
        let n = allocs() - before;
        drop(r);
        n
    };
    let (a, b) = (count(10.0), count(1000.0));
    assert_eq!(a, b, "simulate allocated {a} times for 100 steps, {b} for 10 000");
}

/// `emsc run`'s path: the cycle's grid walked in order, no trace kept, or
/// the trace streamed as CSV. 100 and 100 000 steps peak at the same heap.
#[test]
fn a_run_on_the_grid_holds_the_same_memory_whatever_its_length() {
    let p = common::plant("v3_p2_phev", emsc::sim::RoadLoadSet::Wltp);
    let opts = emsc::sim::SimOptions {
        record_trace: false,
        ..Default::default()
    };
    let peak = |dur: f64, stream: bool| {
        let c = emsc::cycle::constant_speed("c", 20.0, dur, 5.0);
        let mut ctrl = common::test_controller::TestController::for_plant(&p);
        peak_bytes(|| {
            let grid = emsc::cycle::Grid::new(&c, 0.1).unwrap();
            let mut sim = emsc::sim::Simulation::on_grid(&p, grid, &opts);
            if stream {
                let mut rows = emsc::sim::trace::CsvRows::new(std::io::sink(), p.trace_columns(), 1).unwrap();
                sim.run_into(&mut ctrl, &mut rows);
                rows.finish().unwrap();
            } else {
                sim.run(&mut ctrl);
            }
            sim.finish()
        })
    };
    for stream in [false, true] {
        let (a, b) = (peak(10.0, stream), peak(10_000.0, stream));
        assert!(a > 0 && a < 200_000, "a run holds {a} bytes");
        assert_eq!(a, b, "streamed {stream}: {a} bytes at 100 steps, {b} at 100 000");
    }
}

#[test]
fn vm_step_does_not_allocate() {
    let src = SourceFile::new("style_example.ems", include_str!("../fixtures/pass/style_example.ems"));
    let c = emsc::compile(&emsc::CompileInput::new(&src, None, 0.1)).unwrap();
    let mut vm = c.vm();
    let inputs = common::random_inputs::trace(7, 5000);
    let mut out = HcuOutputs::default();
    let before = allocs();
    for i in &inputs {
        vm.step(i, &mut out);
    }
    let after = allocs();
    assert_eq!(
        after - before,
        0,
        "Vm::step allocated {} times in 5000 steps",
        after - before
    );
}
