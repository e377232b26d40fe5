//! Every bundled strategy passes `emsc check --vehicle` for the vehicle that
//! runs it with zero findings (issue 4), and every bundled vehicle's default
//! strategy compiles for it.

use crate::common::vehicles::vehicle_and_strategy;

#[test]
fn bundled_strategies_have_no_errors_or_warnings() {
    for stem in [
        "v1_p0_mhev",
        "v2_p0p2_phev",
        "v3_p2_phev",
        "bev_compact",
        "conv_gasoline",
        "p2p4_phev",
        "series_rex",
        "prius_c_split",
    ] {
        let (v, src) = vehicle_and_strategy(stem);
        let res = emsc::check(&emsc::CompileInput::new(&src, Some(v.context()), 0.1));
        let text: String = res
            .diagnostics
            .iter()
            .map(|d| emsc::diag::render_plain(d, &src, Some(&v.file), 80))
            .collect();
        assert!(
            res.diagnostics.is_empty(),
            "{stem}: {} findings\n{text}",
            res.diagnostics.len()
        );
        for dt in [0.05, 0.01] {
            let res = emsc::check(&emsc::CompileInput::new(&src, Some(v.context()), dt));
            assert!(!res.has_errors(), "{stem} at dt {dt}");
        }
    }
}
