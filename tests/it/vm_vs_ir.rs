//! S10: the bytecode VM and the IR reference interpreter agree bit for bit,
//! on every bundled strategy and every passing fixture, over seeded random
//! input traces.

use crate::common;
use crate::common::random_inputs::trace;
use emsc::diag::SourceFile;
use emsc::lower::interp::Interp;
use std::path::Path;

fn sources() -> Vec<(SourceFile, Option<String>)> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut out = Vec::new();
    for dir in ["tests/fixtures/pass", "strategies"] {
        let Ok(rd) = std::fs::read_dir(root.join(dir)) else {
            continue;
        };
        let mut paths: Vec<_> = rd
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "ems"))
            .collect();
        paths.sort();
        for p in paths {
            let text = std::fs::read_to_string(&p).unwrap();
            out.push((SourceFile::new(p.display().to_string(), text), None));
        }
    }
    out
}

#[test]
fn vm_matches_interpreter_bit_for_bit() {
    let mut checked = 0;
    for (src, _) in sources() {
        let vehicle = common::vehicles::context_for(&src);
        let input = emsc::CompileInput::new(&src, vehicle.as_ref().map(|v| v.context()), 0.1);
        let compiled = match emsc::compile(&input) {
            Ok(c) => c,
            Err(d) => panic!(
                "{} does not compile: {:?}",
                src.name,
                d.iter().map(|x| &x.message).collect::<Vec<_>>()
            ),
        };
        for seed in 0..8u64 {
            #[cfg(feature = "jit")]
            let mut native = compiled.native_vm().expect("native code builds");
            let mut vm = compiled.vm();
            let mut it = Interp::new(&compiled.ir);
            for (k, inp) in trace(seed, 3000).iter().enumerate() {
                let want = it.step(inp);
                vm.run(inp);
                if let Err(e) = common::vm_equals_ir(&compiled.ir, &want, &it.slots, &vm) {
                    panic!("{} seed {seed} step {k}: {e}", src.name);
                }
                #[cfg(feature = "jit")]
                {
                    // The outputs and the state carried between steps (signals,
                    // locals and temporaries stay in registers).
                    native.run(inp);
                    assert!(native.is_native());
                    let kinds = &compiled.chunk.slot_kinds;
                    let bits = |v: &[f64]| {
                        v.iter()
                            .zip(kinds)
                            .filter(|(_, k)| common::carried(**k))
                            .map(|(x, _)| x.to_bits())
                            .collect::<Vec<_>>()
                    };
                    let outs = |vm: &emsc::vm::Vm| vm.output_values().map(f64::to_bits).collect::<Vec<_>>();
                    assert_eq!(outs(&native), outs(&vm), "{} seed {seed} step {k}: outputs", src.name);
                    assert_eq!(
                        bits(native.slots()),
                        bits(vm.slots()),
                        "{} seed {seed} step {k}: native code and interpreter differ",
                        src.name
                    );
                    assert_eq!(native.clamped_inputs(), vm.clamped_inputs());
                    assert_eq!(native.faults(), vm.faults());
                }
            }
        }
        checked += 1;
    }
    assert!(checked >= 1);
}
