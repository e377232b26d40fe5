//! One `Vm::step` of each bundled strategy on recorded inputs, and the V3
//! logic written by hand in Rust for comparison (target: VM within 2×).
//! With `--features jit` each strategy also runs as native code.

use criterion::{black_box, criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use emsc::diag::SourceFile;
use emsc::hcu::{Controller, HcuInputs, HcuOutputs, Mode};

#[path = "../tests/it/common/mod.rs"]
mod common;

/// The V3 strategy (strategies/v3_p2_phev.ems) written directly in Rust,
/// same computations, same order, for the speed comparison.
struct HandV3 {
    cd: bool,
    saving: bool,
    at_entry: f64,
    soc_low: bool,
    state: u8,
    timer: u32,
    held_stop: u32,
    prev_eng: f64,
    first: bool,
}

impl HandV3 {
    fn new() -> Self {
        HandV3 {
            cd: true,
            saving: false,
            at_entry: 0.0,
            soc_low: false,
            state: 0,
            timer: 0,
            held_stop: 0,
            prev_eng: 0.0,
            first: true,
        }
    }
    fn lerp(ax: &[f64], d: &[f64], x: f64) -> f64 {
        emsc::sema::ops::lookup1(ax, d, x, false)
    }
}

const V_HYB_AX: [f64; 5] = [0.0, 500.0, 1000.0, 2000.0, 3000.0];
const V_HYB_D: [f64; 5] = [75.0 / 3.6, 62.0 / 3.6, 48.0 / 3.6, 32.0 / 3.6, 22.0 / 3.6];
const LPS_G: [f64; 9] = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0];
const LPS_T: [f64; 5] = [0.0, 500.0, 1000.0, 2000.0, 4000.0];
const LPS: [f64; 45] = [
    0., 0., 0., 0., 0., 40., 35., 25., 10., 0., 50., 45., 35., 15., 0., 60., 55., 45., 20., 0., 65., 60., 50., 25., 0.,
    70., 65., 55., 30., 0., 70., 65., 55., 30., 0., 70., 65., 55., 30., 0., 70., 65., 55., 30., 0.,
];

impl Controller for HandV3 {
    fn reset(&mut self) {
        *self = HandV3::new();
    }
    fn step(&mut self, i: &HcuInputs, o: &mut HcuOutputs) {
        let (v, trq, soc) = (
            i.v_mps.clamp(0.0, 83.4),
            i.wheel_torque_req_nm.clamp(-2e4, 2e4),
            i.soc.clamp(0.0, 1.0),
        );
        let user = i.user_mode.clamp(0.0, 3.0);
        let (user_ev, user_save, user_charge) = (user == 1.0, user == 2.0, user == 3.0);
        if !self.first && self.cd && (i.battery_energy_used_j >= 9.3 * 3.6e6 || soc <= 0.06) {
            self.cd = false;
        }
        if self.first {
            self.saving = false;
        } else if !self.saving && user_save {
            self.saving = true;
            self.at_entry = soc;
        } else if self.saving && !user_save {
            self.saving = false;
        }
        let cs = !self.cd;
        let aim = if user_charge {
            0.8
        } else if self.saving {
            self.at_entry
        } else {
            0.13
        };
        let sustaining = cs || user_save || user_charge;
        let v_thr = if sustaining {
            Self::lerp(&V_HYB_AX, &V_HYB_D, trq)
        } else {
            135.0 / 3.6
        };
        let p_thr = if sustaining { 18e3 } else { 80e3 };
        self.soc_low = if soc > aim {
            false
        } else if soc < aim - 0.03 {
            true
        } else {
            self.soc_low
        };
        let p = i.wheel_power_req_w;
        let hyb = i.kickdown
            || ((v > v_thr || p > p_thr || (sustaining && self.soc_low))
                && trq > 0.0
                && (!sustaining || soc < 0.15 || user_save || user_charge)
                && v > 20.0 / 3.6
                && !user_ev)
            || (cs && soc < 0.06 && v > 20.0 / 3.6);
        let ed = v < 135.0 / 3.6
            && (!cs || soc > 0.06)
            && v < 0.85 * v_thr
            && p < 0.85 * p_thr
            && !(sustaining && self.soc_low)
            && !i.kickdown
            && i.coolant_temp_c > -10.0;
        self.held_stop = if ed && !hyb { (self.held_stop + 1).min(20) } else { 0 };
        let it = i.ratio_total;
        let trq_in = if it > 0.5 { trq / it } else { 0.0 };
        let first_gear = i.gear < 1.5;
        if self.first {
            self.state = 0;
            self.timer = 0;
        } else {
            self.timer += 1;
            let next = match self.state {
                0 if hyb && !first_gear => Some(1),
                1 if i.engine_on && self.timer >= 3 => Some(2),
                1 if self.timer >= 30 => Some(0),
                2 if first_gear || self.held_stop >= 20 => Some(3),
                3 if hyb && !first_gear => Some(1),
                3 if self.timer >= 5 => Some(0),
                _ => None,
            };
            if let Some(n) = next {
                self.state = n;
                self.timer = 0;
            }
        }
        *o = p2_trq_req_nm_default(trq_in);
        match self.state {
            0 => {
                o.mode = if trq < 0.0 {
                    Mode::Regen
                } else if v < 0.5 / 3.6 {
                    Mode::Standstill
                } else {
                    Mode::Ev
                };
            }
            1 => {
                o.engine_on_req = true;
                o.mode = Mode::EngineStart;
            }
            2 => {
                o.engine_on_req = true;
                o.clutch_closed_req = true;
                let lps = emsc::sema::ops::lookup2(&LPS_G, &LPS_T, &LPS, i.gear, trq, false);
                let e = if trq > 0.0 {
                    (trq_in + lps * ((aim - soc) / 0.04).clamp(0.0, 1.5)).clamp(0.0, i.engine_torque_max_nm)
                } else {
                    0.0
                };
                o.engine_torque_req_nm = e;
                o.p2_torque_req_nm = trq_in - self.prev_eng;
                let m = o.p2_torque_req_nm;
                o.mode = if trq < 0.0 {
                    Mode::Regen
                } else if m < -2.0 {
                    Mode::Charge
                } else if m > 2.0 {
                    Mode::Boost
                } else {
                    Mode::EngineOnly
                };
            }
            _ => o.mode = Mode::EngineStop,
        }
        self.prev_eng = o.engine_torque_req_nm;
        self.first = false;
    }
}

#[allow(non_snake_case)]
fn p2_trq_req_nm_default(x: f64) -> HcuOutputs {
    HcuOutputs {
        p2_torque_req_nm: x,
        ..Default::default()
    }
}

fn recorded_inputs() -> Vec<HcuInputs> {
    common::random_inputs::trace(42, 18_000)
}

fn bench(c: &mut Criterion) {
    let inputs = recorded_inputs();
    let mut g = c.benchmark_group("step");
    g.throughput(Throughput::Elements(inputs.len() as u64));
    let dir = common::vehicles::root().join("strategies");
    let mut paths: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .collect();
    paths.sort();
    for p in paths.iter().filter(|p| p.extension().is_some_and(|x| x == "ems")) {
        let name = p.file_stem().unwrap().to_string_lossy().to_string();
        let src = SourceFile::new(format!("strategies/{name}.ems"), std::fs::read_to_string(p).unwrap());
        let veh = common::vehicles::context_for(&src);
        let compiled =
            emsc::compile(&emsc::CompileInput::new(&src, veh.as_ref().map(|v| v.context()), 0.1)).expect("compiles");
        let mut vm = compiled.vm();
        let mut out = HcuOutputs::default();
        g.bench_function(BenchmarkId::new("vm", &name), |b| {
            b.iter(|| {
                vm.reset();
                for i in &inputs {
                    vm.step(black_box(i), &mut out);
                }
                black_box(out.p2_torque_req_nm)
            })
        });
        // The same chunk as native code (`cargo bench --features jit`).
        #[cfg(feature = "jit")]
        {
            let mut vm = compiled.native_vm().expect("native code builds");
            g.bench_function(BenchmarkId::new("native", &name), |b| {
                b.iter(|| {
                    vm.reset();
                    for i in &inputs {
                        vm.step(black_box(i), &mut out);
                    }
                    black_box(out.p2_torque_req_nm)
                })
            });
        }
    }
    let mut hand = HandV3::new();
    let mut out = HcuOutputs::default();
    g.bench_function(BenchmarkId::new("hand_written_rust", "v3_p2_phev"), |b| {
        b.iter(|| {
            hand.reset();
            for i in &inputs {
                hand.step(black_box(i), &mut out);
            }
            black_box(out.p2_torque_req_nm)
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
