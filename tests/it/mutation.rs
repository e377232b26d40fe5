//! Robustness: 10 000 mutated versions (100 000 with `EMSC_MUTANTS=100000`) of the bundled strategies
//! (`strategies/*.ems`, whatever exists when the test runs) and the pass
//! fixtures (`tests/fixtures/pass/*.ems`) go through `emsc::compile`
//! (which runs `emsc::check` first; every tenth is also checked alone). Nothing may panic; every rejected input carries at least
//! one error; every accepted one runs 50 VM steps on random inputs.
//!
//! Mutations: tokens deleted, duplicated, swapped, moved or replaced by
//! another token of the file; bytes deleted, duplicated, swapped or replaced
//! (the result is made valid UTF-8 lossily). A seeded xorshift makes every
//! run identical; the work is split over the available cores. A failure
//! prints the mutant.

use emsc::diag::{Severity, SourceFile};
use emsc::hcu::{Controller, HcuInputs, HcuOutputs};
use emsc::CompileInput;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;
use std::time::Instant;

/// Mutants per run: 10 000 by default (a few seconds), the full 100 000 with
/// `EMSC_MUTANTS=100000` (the second stage of `.ci/run`).
fn mutants() -> usize {
    std::env::var("EMSC_MUTANTS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(10_000)
}
const VM_STEPS: usize = 50;

#[derive(Clone)]
struct Rng(u64);

impl Rng {
    fn new(seed: u64) -> Rng {
        Rng(seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1)
    }
    fn next(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        self.0 = x;
        x
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % (n.max(1) as u64)) as usize
    }
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn sources() -> Vec<(String, String)> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut out = Vec::new();
    for dir in [root.join("strategies"), root.join("tests/fixtures/pass")] {
        let Ok(rd) = std::fs::read_dir(&dir) else {
            continue;
        };
        let mut files: Vec<_> = rd
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "ems"))
            .collect();
        files.sort();
        for p in files {
            if let Ok(t) = std::fs::read_to_string(&p) {
                out.push((p.file_name().unwrap_or_default().to_string_lossy().to_string(), t));
            }
        }
    }
    out
}

/// Byte ranges of tokens: names/numbers, runs of blanks, single other characters.
fn tokens(s: &str) -> Vec<(usize, usize)> {
    let b = s.as_bytes();
    let mut v = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        let start = i;
        if c.is_ascii_alphanumeric() || c == b'_' || c == b'.' {
            while i < b.len() && (b[i].is_ascii_alphanumeric() || b[i] == b'_' || b[i] == b'.') {
                i += 1;
            }
        } else if c.is_ascii_whitespace() {
            while i < b.len() && b[i].is_ascii_whitespace() {
                i += 1;
            }
        } else {
            i += 1;
            while i < b.len() && (b[i] & 0xC0) == 0x80 {
                i += 1; // rest of a UTF-8 character
            }
        }
        v.push((start, i));
    }
    v
}

const NOISE: &[u8] = b";{}()[],.:=<>!&|+-*/#%\"0123456789 \naz_";

fn mutate(rng: &mut Rng, src: &str) -> String {
    let mut bytes = src.as_bytes().to_vec();
    let n_ops = 1 + rng.below(3);
    for _ in 0..n_ops {
        let text = String::from_utf8_lossy(&bytes).into_owned();
        let toks = tokens(&text);
        if toks.is_empty() {
            break;
        }
        let t = toks[rng.below(toks.len())];
        let tb = text.as_bytes();
        let mut out: Vec<u8>;
        match rng.below(10) {
            // delete a token
            0 | 1 => {
                out = [&tb[..t.0], &tb[t.1..]].concat();
            }
            // duplicate a token
            2 => {
                out = [&tb[..t.1], &tb[t.0..t.1], &tb[t.1..]].concat();
            }
            // swap with the next non-blank token
            3 => {
                let k = toks.iter().position(|x| *x == t).unwrap_or(0);
                match toks[k + 1..].iter().find(|x| !tb[x.0].is_ascii_whitespace()) {
                    Some(&u) => out = [&tb[..t.0], &tb[u.0..u.1], &tb[t.1..u.0], &tb[t.0..t.1], &tb[u.1..]].concat(),
                    None => out = tb.to_vec(),
                }
            }
            // replace by (or insert) another token of the file
            4 | 5 => {
                let u = toks[rng.below(toks.len())];
                let keep = if rng.below(2) == 0 { t.0 } else { t.1 };
                out = [&tb[..t.0], &tb[u.0..u.1], &tb[keep..]].concat();
            }
            // delete a byte
            6 => {
                let i = rng.below(tb.len());
                out = [&tb[..i], &tb[(i + 1).min(tb.len())..]].concat();
            }
            // duplicate a byte or a short range
            7 => {
                let i = rng.below(tb.len());
                let j = (i + 1 + rng.below(8)).min(tb.len());
                out = [&tb[..j], &tb[i..j], &tb[j..]].concat();
            }
            // swap two adjacent bytes
            8 => {
                out = tb.to_vec();
                let i = rng.below(tb.len().saturating_sub(1));
                if i + 1 < out.len() {
                    out.swap(i, i + 1);
                }
            }
            // replace a byte with syntax noise
            _ => {
                out = tb.to_vec();
                let i = rng.below(tb.len());
                out[i] = NOISE[rng.below(NOISE.len())];
            }
        }
        bytes = out;
    }
    String::from_utf8_lossy(&bytes).into_owned()
}

fn random_inputs(rng: &mut Rng) -> HcuInputs {
    let mut f = || -> f64 {
        match rng.below(40) {
            0 => f64::NAN,
            1 => f64::INFINITY,
            2 => f64::NEG_INFINITY,
            3 => 0.0,
            4 => 1e300,
            _ => (rng.unit() - 0.3) * 400.0,
        }
    };
    HcuInputs {
        time_s: f(),
        v_mps: f(),
        a_mps2: f(),
        v_target_mps: f(),
        a_target_mps2: f(),
        wheel_torque_req_nm: f() * 10.0,
        wheel_power_req_w: f() * 100.0,
        pedal: f() / 400.0,
        brake_pedal: f() / 400.0,
        kickdown: f() > 100.0,
        grade_rad: f() / 1000.0,
        soc: f() / 400.0,
        battery_energy_used_j: f(),
        battery_temp_c: f() / 4.0,
        battery_ocv_v: f(),
        battery_power_dis_max_w: f() * 100.0,
        battery_power_chg_max_w: f() * 100.0,
        gear: (f() / 40.0).round(),
        ratio_total: f() / 20.0,
        engine_on: f() > 0.0,
        engine_speed_radps: f() * 2.0,
        engine_torque_max_nm: f(),
        coolant_temp_c: f() / 4.0,
        input_shaft_speed_radps: f() * 2.0,
        p0_speed_radps: f() * 2.0,
        p0_torque_max_nm: f(),
        p0_torque_min_nm: -f(),
        p2_speed_radps: f() * 2.0,
        p2_torque_max_nm: f(),
        p2_torque_min_nm: -f(),
        user_mode: (f() / 100.0).round(),
        key_on: f() > 0.0,
        // Last, so the inputs before them keep their random draws.
        p4_speed_radps: f() * 2.0,
        p4_torque_max_nm: f(),
        p4_torque_min_nm: -f(),
        p3_speed_radps: f() * 2.0,
        p3_torque_max_nm: f(),
        p3_torque_min_nm: -f(),
    }
}

/// What went wrong with one mutant.
fn run_one(text: &str, dt: f64, rng: &mut Rng) -> Result<bool, String> {
    let src = SourceFile::new("mutant.ems", text);
    let input = CompileInput::new(&src, None, dt).with_pedantic(rng.below(4) == 0);
    // `compile` runs `check` first; every tenth mutant is also checked on
    // its own, to compare the verdicts.
    let checked = if rng.below(10) == 0 {
        Some(
            catch_unwind(AssertUnwindSafe(|| emsc::check(&input)))
                .map_err(|e| format!("check panicked: {}", panic_text(&e)))?,
        )
    } else {
        None
    };
    let compiled = catch_unwind(AssertUnwindSafe(|| emsc::compile(&input)))
        .map_err(|e| format!("compile panicked: {}", panic_text(&e)))?;
    match compiled {
        Err(diags) => {
            if !diags.iter().any(|d| d.severity == Severity::Error) {
                return Err(format!("rejected without an error: {diags:?}"));
            }
            if checked.is_some_and(|c| !c.has_errors()) {
                return Err(format!("check found no error but compile failed: {diags:?}"));
            }
            Ok(false)
        }
        Ok(c) => {
            if checked.is_some_and(|c| c.has_errors()) {
                return Err("check found errors but compile succeeded".into());
            }
            if c.warnings.iter().any(|d| d.severity == Severity::Error) {
                return Err("compiled with an error".into());
            }
            let mut inputs: Vec<HcuInputs> = (0..VM_STEPS).map(|_| random_inputs(rng)).collect();
            inputs.rotate_left(rng.below(VM_STEPS));
            catch_unwind(AssertUnwindSafe(|| {
                let mut vm = c.vm();
                let mut out = HcuOutputs::default();
                for x in &inputs {
                    vm.step(x, &mut out);
                }
            }))
            .map_err(|e| format!("VM panicked: {}", panic_text(&e)))?;
            // Every tenth mutant runs beside the IR reference interpreter too:
            // the VM's threaded form (fused comparisons and jumps, gathered
            // `&&` / `||` chains) must compute every named slot to the bit.
            if rng.below(10) == 0 {
                let mut vm = c.vm();
                let mut it = emsc::lower::interp::Interp::new(&c.ir);
                for (k, x) in inputs.iter().enumerate() {
                    let want = it.step(x);
                    vm.run(x);
                    crate::common::vm_equals_ir(&c.ir, &want, &it.slots, &vm)
                        .map_err(|e| format!("the VM differs from the IR interpreter at step {k}: {e}"))?;
                }
            }
            // Every tenth mutant also runs as native code, bit for bit the interpreter.
            #[cfg(feature = "jit")]
            if rng.below(10) == 0 {
                let mut vm = c.vm();
                let mut native = c.native_vm().map_err(|e| e.to_string())?;
                for (k, x) in inputs.iter().enumerate() {
                    vm.run(x);
                    native.run(x);
                    // The outputs and the state carried between steps.
                    let differ = vm
                        .slots()
                        .iter()
                        .zip(native.slots())
                        .zip(&c.chunk.slot_kinds)
                        .any(|((a, b), k)| crate::common::carried(*k) && a.to_bits() != b.to_bits())
                        || vm
                            .output_values()
                            .zip(native.output_values())
                            .any(|(a, b)| a.to_bits() != b.to_bits());
                    if differ || vm.clamped_inputs() != native.clamped_inputs() || vm.faults() != native.faults() {
                        return Err(format!("native code differs from the interpreter at step {k}"));
                    }
                }
            }
            Ok(true)
        }
    }
}

fn panic_text(e: &Box<dyn std::any::Any + Send>) -> String {
    if let Some(s) = e.downcast_ref::<&str>() {
        s.to_string()
    } else if let Some(s) = e.downcast_ref::<String>() {
        s.clone()
    } else {
        "?".into()
    }
}

#[test]
fn mutated_strategies_never_panic() {
    let srcs = sources();
    assert!(!srcs.is_empty(), "no strategies and no pass fixtures");
    // The unmutated files are accepted (a sanity check of the harness).
    for (name, text) in &srcs {
        let s = SourceFile::new(name.clone(), text.clone());
        assert!(
            emsc::compile(&CompileInput::new(&s, None, 0.1)).is_ok(),
            "{name} does not compile"
        );
    }
    let threads = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(2)
        .clamp(1, 8);
    let start = Instant::now();
    let total = mutants();
    // Silence the expected panics of the mutant workers only: the other
    // tests of this binary run alongside and keep their panic messages.
    let prev: std::sync::Arc<dyn Fn(&std::panic::PanicHookInfo<'_>) + Send + Sync> = std::panic::take_hook().into();
    let chained = prev.clone();
    std::panic::set_hook(Box::new(move |info| {
        if !std::thread::current().name().is_some_and(|n| n.starts_with("mutant-")) {
            chained(info)
        }
    }));
    let results: Vec<(usize, usize, usize, Vec<String>)> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..threads)
            .map(|t| {
                let srcs = &srcs;
                let worker = std::thread::Builder::new().name(format!("mutant-{t}"));
                worker.spawn_scoped(scope, move || {
                    let (mut done, mut accepted, mut failed, mut failures) = (0, 0, 0, Vec::new());
                    let mut i = t;
                    while i < total {
                        let mut rng = Rng::new(i as u64 + 1);
                        let (name, base) = &srcs[rng.below(srcs.len())];
                        let text = mutate(&mut rng, base);
                        let dt = [0.1, 0.01, 0.05, 0.25][rng.below(4)];
                        match run_one(&text, dt, &mut rng) {
                            Ok(ok) => accepted += usize::from(ok),
                            Err(e) => {
                                failed += 1;
                                if failures.len() < 5 {
                                    failures.push(format!(
                                        "mutant #{i} of {name} (dt = {dt} s): {e}\n----- mutant\n{text}\n-----"
                                    ));
                                }
                            }
                        }
                        done += 1;
                        i += threads;
                    }
                    (done, accepted, failed, failures)
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| match h {
                Ok(h) => h.join().unwrap_or((0, 0, 1, vec!["worker died".into()])),
                Err(e) => (0, 0, 1, vec![format!("cannot start a worker: {e}")]),
            })
            .collect()
    });
    std::panic::set_hook(Box::new(move |info| prev(info)));
    let done: usize = results.iter().map(|r| r.0).sum();
    let accepted: usize = results.iter().map(|r| r.1).sum();
    let failed: usize = results.iter().map(|r| r.2).sum();
    let failures: Vec<&String> = results.iter().flat_map(|r| r.3.iter()).collect();
    eprintln!(
        "{done} mutants of {} files, {accepted} accepted, {} rejected, {:.1} s on {threads} threads",
        srcs.len(),
        done - accepted,
        start.elapsed().as_secs_f64()
    );
    assert!(
        failed == 0,
        "{failed} failures, e.g.:\n{}",
        failures
            .iter()
            .take(5)
            .map(|s| s.as_str())
            .collect::<Vec<_>>()
            .join("\n")
    );
    assert_eq!(done, total);
    // Mutants must exercise both paths.
    assert!(accepted > total / 50, "only {accepted} mutants compiled");
    assert!(
        done - accepted > total / 4,
        "only {} mutants were rejected",
        done - accepted
    );
}
