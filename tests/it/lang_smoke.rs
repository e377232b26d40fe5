use emsc::diag::SourceFile;
use emsc::hcu::{Controller, HcuInputs, HcuOutputs, Mode};

#[test]
fn style_example_compiles_and_runs() {
    let src = SourceFile::new("style_example.ems", include_str!("../fixtures/pass/style_example.ems"));
    let input = emsc::CompileInput {
        strategy: &src,
        vehicle: None,
        dt_s: 0.1,
        pedantic: false,
        tunable: &[],
    };
    let c = match emsc::compile(&input) {
        Ok(c) => c,
        Err(d) => {
            for x in &d {
                eprintln!("{}", emsc::diag::render_plain(x, &src, None, 80));
            }
            panic!("compile failed");
        }
    };
    println!("{}", emsc::bytecode::disasm::disassemble(&c.chunk, Some(&src)));
    let mut vm = c.vm();
    let mut out = HcuOutputs::default();
    let mut inp = HcuInputs {
        v_mps: 20.0,
        soc: 0.15,
        ratio_total: 10.0,
        wheel_torque_req_nm: 800.0,
        engine_speed_radps: 200.0,
        p2_speed_radps: 200.0,
        ..Default::default()
    };
    vm.step(&inp, &mut out);
    assert_eq!(out.mode, Mode::Ev);
    for _ in 0..5 {
        vm.step(&inp, &mut out);
    }
    // soc below cs-2% → soc_low latch → need_ice → EngStart, n_eng > 900 rpm → Hybrid
    assert!(out.engine_on_req, "{out:?} state {:?}", vm.state_of(1));
    inp.soc = 0.5;
    vm.step(&inp, &mut out);
}
