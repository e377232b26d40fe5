//! Two runs give bit-identical traces.

use crate::common;
#[test]
fn reruns_are_bit_identical() {
    for stem in common::ALL {
        let a = common::run(stem, "wltc3b", 0.1);
        let b = common::run(stem, "wltc3b", 0.1);
        let mut ca = Vec::new();
        let mut cb = Vec::new();
        a.trace.write_csv(&mut ca).unwrap();
        b.trace.write_csv(&mut cb).unwrap();
        assert!(ca == cb, "{stem}: traces differ");
        for c in 0..emsc::sim::trace::col::N {
            let (x, y) = (a.trace.column(c), b.trace.column(c));
            assert!(
                x.iter().zip(y).all(|(p, q)| p.to_bits() == q.to_bits()),
                "{stem}: column {c}"
            );
        }
        assert_eq!(a.summary, b.summary);
    }
}

/// A run without its trace gives the bit-identical summary and keeps no
/// trace rows (its memory does not grow with the run).
#[test]
fn the_summary_is_the_same_without_the_trace() {
    for stem in ["v3_p2_phev", "v1_p0_mhev"] {
        let plant = crate::common::plant(stem, crate::common::rl_for("wltc3b"));
        let cyc = crate::common::cycle("wltc3b", 0.1);
        let run = |record_trace: bool| {
            let (v, src) = crate::common::vehicles::vehicle_and_strategy(stem);
            let mut vm = crate::common::vehicles::compile(&v, &src, 0.1);
            let opts = emsc::sim::SimOptions {
                record_trace,
                ..Default::default()
            };
            emsc::sim::simulate(&plant, &cyc, &mut vm, &opts)
        };
        let (with, without) = (run(true), run(false));
        assert_eq!(
            format!("{:?}", with.summary),
            format!("{:?}", without.summary),
            "{stem}"
        );
        assert_eq!(with.trace.n, cyc.n);
        assert_eq!(without.trace.n, 0);
    }
}
