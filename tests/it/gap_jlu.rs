//! JLU BEV: base = lab dyno tests, target = odd road trips, holdout = even road
//! trips (bundled in measured/jlu_bev). Acceptance of issue 5.
use crate::gap_support::*;
use emsc::gap::{diagnose, Config, Input};

#[test]
fn jlu_road_gap_is_found_and_shrinks_on_held_out_trips() {
    let t0 = std::time::Instant::now();
    let spec = spec("jlu_bev");
    let make = factory("jlu_bev", &spec);
    let m = map("jlu_bev");
    let base = runs("jlu_bev/lab_1hz", &m, |_| true);
    let road = runs("jlu_bev/road_1hz", &m, |_| true);
    let (target, holdout): (Vec<_>, Vec<_>) = road.into_iter().enumerate().partition(|(i, _)| i % 2 == 0);
    let input = Input {
        spec: &spec,
        make: &make,
        base,
        target: target.into_iter().map(|x| x.1).collect(),
        holdout: holdout.into_iter().map(|x| x.1).collect(),
    };
    let r = diagnose(&input, &Config::default()).unwrap();
    assert_base_fit_physical(&r);
    // A BEV has no engine decisions to compare.
    assert!(r.decisions.is_none());
    let secs = t0.elapsed().as_secs_f64();
    println!("{}", r.to_text());
    println!(
        "JLU: {} road trips + {} lab tests, all effects, CV: {secs:.1} s",
        r.runs.target.len() + r.runs.holdout.len(),
        r.runs.base.len()
    );
    let g = &r.gap;
    // The road trips are under-predicted before effects.
    assert!(
        g.target.before.mean_rel_error < -0.05,
        "before: {}",
        g.target.before.mean_rel_error
    );
    assert!(
        g.holdout.before.mean_rel_error < -0.05,
        "before: {}",
        g.holdout.before.mean_rel_error
    );
    assert!(
        r.selected.iter().any(|s| s == "aux_load" || s == "hvac_load"),
        "{:?}",
        r.selected
    );
    let (b, a) = (
        g.holdout.before.energy_rel_error_mean_abs,
        g.holdout.after.energy_rel_error_mean_abs,
    );
    assert!(a <= 0.5 * b, "holdout {b} -> {a}");
    assert!(a <= 0.06, "holdout after {a}");
    let (b, a) = (
        g.target.before.energy_rel_error_mean_abs,
        g.target.after.energy_rel_error_mean_abs,
    );
    assert!(a <= 0.5 * b && a <= 0.06, "target {b} -> {a}");
    // JSON schema.
    let j: serde_json::Value = serde_json::from_str(&r.to_json()).unwrap();
    for k in ["base_fit", "where", "effects", "gap"] {
        assert!(j.get(k).is_some(), "{k}");
    }
    assert!(j["gap"]["holdout"]["after"]["per_run"][0]["rel_error"].is_number());
    assert!(j["where"][0]["share_of_error"].is_number());
    assert!(j["effects"][0]["per_run"].is_array());
}

#[test]
fn negative_control_lab_split_names_nothing() {
    let spec = spec("jlu_bev");
    let make = factory("jlu_bev", &spec);
    let m = map("jlu_bev");
    let lab = runs("jlu_bev/lab_1hz", &m, |_| true);
    let (base, target): (Vec<_>, Vec<_>) = lab.into_iter().enumerate().partition(|(i, _)| i % 2 == 0);
    let input = Input {
        spec: &spec,
        make: &make,
        base: base.into_iter().map(|x| x.1).collect(),
        target: target.into_iter().map(|x| x.1).collect(),
        holdout: vec![],
    };
    let r = diagnose(&input, &Config::default()).unwrap();
    assert_base_fit_physical(&r);
    println!("{}", r.to_text());
    assert!(r.selected.is_empty(), "{:?}", r.selected);
    assert!(r.verdict.contains("within noise"), "{}", r.verdict);
}

#[test]
fn with_one_base_run_the_noise_is_not_estimated_and_no_statistic_is_a_placeholder() {
    let spec = spec("jlu_bev");
    let make = factory("jlu_bev", &spec);
    let m = map("jlu_bev");
    let mut lab = runs("jlu_bev/lab_1hz", &m, |_| true);
    let target = lab.split_off(1);
    let input = Input {
        spec: &spec,
        make: &make,
        base: lab,
        target: target.into_iter().take(4).collect(),
        holdout: vec![],
    };
    let r = diagnose(&input, &Config::default()).unwrap();
    assert_base_fit_physical(&r);
    println!("{}", r.verdict);
    assert!(r.noise_rel.is_none(), "{:?}", r.noise_rel);
    if r.selected.is_empty() {
        assert!(
            r.verdict.contains("not estimated") && !r.verdict.contains("within noise"),
            "{}",
            r.verdict
        );
    }
    // A statistic is a number or absent, never a stand-in value.
    assert!(r
        .effects
        .iter()
        .all(|e| e.t_stat.is_none_or(|t| t.is_finite() && t.abs() < 1e8)));
    let text = r.to_text();
    assert!(!text.contains("999.0"), "{text}");
    let j = serde_json::to_value(&r).unwrap();
    assert!(j["noise_rel"].is_null());
}
