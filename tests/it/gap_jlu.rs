//! JLU BEV: base = lab dyno tests, target = odd road trips, holdout = even road
//! trips (bundled in measured/jlu_bev). Acceptance of issue 5.
use crate::gap_support::*;
use emsc::gap::{diagnose, Config, EffectId, Input};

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
    let r = sound(diagnose(&input, &Config::default()).unwrap());
    assert_base_fit_physical(&r);
    // 40 lab tests determine the base load: its standard error is well below its value.
    let aux = r
        .base_fit
        .params
        .iter()
        .find(|p| p.effect == "aux_load")
        .expect("aux_load in the base fit");
    assert!(aux.std_error.unwrap() < 0.5 * aux.value, "{aux:?}");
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
    // Where: the trips' extra energy is drawn while driving, not at stops
    // (a quarter of the time, almost none of the residual), so what explains
    // it first acts while driving — not a constant accessory load, which
    // would show at the stops too.
    let share = |bin: &str| {
        r.r#where
            .iter()
            .find(|w| w.dimension == "event" && w.bin == bin)
            .unwrap_or_else(|| panic!("an event bin {bin}"))
            .share_of_error
    };
    assert!(share("stop").abs() < 0.05 && share("moving") > 0.9, "{:?}", r.r#where);
    let driving = ["grade", "drivetrain_loss", "road_load", "mass"];
    assert!(
        r.selected.first().is_some_and(|s| driving.contains(&s.as_str())),
        "{:?}",
        r.selected
    );
    // How much: what global effects can explain (each trip's own offset
    // stays: the trips differ in traffic and accessories).
    let (b, a) = (
        g.holdout.before.energy_rel_error_mean_abs,
        g.holdout.after.energy_rel_error_mean_abs,
    );
    assert!(a <= 0.6 * b, "holdout {b} -> {a}");
    assert!(a <= 0.06, "holdout after {a}");
    // The forecast (nothing of the holdout trips used) shrinks the gap by at
    // least 30 % (issue 12); it is weaker than the cross-fitted figure.
    let f = g
        .holdout
        .forecast
        .as_ref()
        .expect("a forecast")
        .energy_rel_error_mean_abs;
    assert!(f <= 0.7 * b, "forecast holdout {b} -> {f}");
    assert!(f >= a - 1e-9, "the forecast {f} cannot beat the cross-fitted {a}");
    let (b, a) = (
        g.target.before.energy_rel_error_mean_abs,
        g.target.after.energy_rel_error_mean_abs,
    );
    assert!(a <= 0.6 * b && a <= 0.06, "target {b} -> {a}");
    // JSON schema.
    let j: serde_json::Value = serde_json::from_str(&r.to_json()).unwrap();
    for k in ["base_fit", "where", "effects", "gap"] {
        assert!(j.get(k).is_some(), "{k}");
    }
    assert!(j["gap"]["holdout"]["after"]["per_run"][0]["rel_error"].is_number());
    assert!(j["gap"]["holdout"]["forecast"]["per_run"][0]["rel_error"].is_number());
    assert!(j["gap"]["target"].get("forecast").is_none());
    assert!(j["where"][0]["share_of_error"].is_number());
    // Where, per run: every target run, each with its own bins.
    assert_eq!(r.where_per_run.len(), r.runs.target.len());
    assert!(r
        .where_per_run
        .iter()
        .all(|w| w.shares.len() <= 3 && w.shares.iter().all(|x| x.share_of_time < 0.95)));
    assert!(j["where_per_run"][0]["shares"].is_array());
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
    let r = sound(diagnose(&input, &Config::default()).unwrap());
    assert_base_fit_physical(&r);
    println!("{}", r.to_text());
    println!(
        "lab split: base spread {:.2} %, cut floor {:.2} pp",
        r.noise_rel.unwrap_or(f64::NAN) * 100.0,
        r.gap_cut_floor * 100.0
    );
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
    let r = sound(diagnose(&input, &Config::default()).unwrap());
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

/// The forecast uses nothing of a holdout run but its covariates: doubling
/// one holdout trip's measured battery power leaves every forecast replay
/// as it was (and that trip's forecast error grows), while its cross-fitted
/// figure, fitted on the trip's own blocks, follows the change.
#[test]
fn the_forecast_uses_nothing_of_the_holdout_runs_energy() {
    use emsc::gap::columns::Channel;
    let spec = spec("jlu_bev");
    let make = factory("jlu_bev", &spec);
    let m = map("jlu_bev");
    let base = runs("jlu_bev/lab_1hz", &m, |_| true);
    let road = runs("jlu_bev/road_1hz", &m, |_| true);
    let target: Vec<_> = road.iter().step_by(2).cloned().collect();
    let holdout: Vec<_> = road.iter().skip(1).step_by(2).take(4).cloned().collect();
    let mut changed = holdout.clone();
    for c in [Channel::BatteryPower, Channel::BatteryCurrent] {
        if let Some(v) = changed[0].channels.get_mut(&c) {
            v.iter_mut().for_each(|x| *x *= 1.3);
        }
    }
    let diagnose_with = |h: Vec<emsc::gap::import::Run>| {
        let input = Input {
            spec: &spec,
            make: &make,
            base: base.clone(),
            target: target.clone(),
            holdout: h,
        };
        // The grade and the per-run accessory load only: the forecast must
        // predict the load's value for each holdout trip from covariates.
        let cfg = Config {
            effects: vec![EffectId::Grade, EffectId::AuxLoad],
            ..Config::default()
        };
        sound(diagnose(&input, &cfg).unwrap())
    };
    let (a, b) = (diagnose_with(holdout), diagnose_with(changed));
    assert_eq!(a.selected, b.selected);
    assert!(
        a.selected.iter().any(|s| s == "aux_load"),
        "a per-run effect: {:?}",
        a.selected
    );
    assert_eq!(a.forecast_relations[0].effect, "aux_load", "{:?}", a.forecast_relations);
    let (fa, fb) = (
        a.gap.holdout.forecast.as_ref().expect("forecast"),
        b.gap.holdout.forecast.as_ref().expect("forecast"),
    );
    // Same predicted model for every holdout run: the other runs' errors are identical.
    for k in 1..4 {
        assert_eq!(fa.per_run[k].rel_error, fb.per_run[k].rel_error, "run {k}");
    }
    let e = |s: &emsc::gap::report::GapSet| s.per_run[0].rel_error.unwrap().abs();
    assert!(e(fb) > e(fa) + 0.1, "forecast {} -> {}", e(fa), e(fb));
    // The cross-fitted figure absorbs most of the change (fitted on the run itself).
    assert!(
        e(&b.gap.holdout.after) < e(fb) - 0.1,
        "cross-fitted {} forecast {}",
        e(&b.gap.holdout.after),
        e(fb)
    );
}

/// With a selection that names anything (no margin, no consistency test),
/// effects that widen the gap in closed loop are dropped again, and what is
/// kept never widens the target's held-out gap.
#[test]
fn an_effect_that_widens_the_gap_in_closed_loop_is_not_kept() {
    let spec = spec("jlu_bev");
    let make = factory("jlu_bev", &spec);
    let m = map("jlu_bev");
    let lab = runs("jlu_bev/lab_1hz", &m, |_| true);
    let (base, target): (Vec<_>, Vec<_>) = lab.into_iter().enumerate().partition(|(i, _)| i % 2 == 0);
    let (base, target): (Vec<_>, Vec<_>) = (
        base.into_iter().map(|x| x.1).collect(),
        target.into_iter().map(|x| x.1).collect(),
    );
    let mut cfg = Config::default();
    cfg.select.margin = f64::NEG_INFINITY;
    cfg.select.t_min = f64::NEG_INFINITY;
    cfg.select.min_gap_cut = -1.0;
    cfg.select.cut_noise_sigmas = f64::NEG_INFINITY;
    cfg.select.large_gain = f64::NEG_INFINITY;
    let diagnose_with = |effects: Vec<EffectId>| {
        let input = Input {
            spec: &spec,
            make: &make,
            base: base.clone(),
            target: target.clone(),
            holdout: vec![],
        };
        sound(diagnose(&input, &Config { effects, ..cfg.clone() }).unwrap())
    };
    // Everything may be named: nothing kept widens the held-out gap.
    let r = diagnose_with(Config::default().effects);
    println!("{}", r.to_text());
    let t = &r.gap.target;
    assert!(
        t.after.energy_rel_error_mean_abs <= t.before.energy_rel_error_mean_abs + 1e-4,
        "{:?}: {} -> {}",
        r.selected,
        t.before.energy_rel_error_mean_abs,
        t.after.energy_rel_error_mean_abs
    );
    // `mass` alone: its linearised fit narrows the gap, its closed-loop
    // re-run widens it (2.8 % → 3.2 %): it is dropped, and says why.
    let r = diagnose_with(vec![EffectId::Mass]);
    assert!(r.selected.is_empty(), "{:?}", r.selected);
    assert_eq!(r.dropped.len(), 1, "{:?}", r.dropped);
    assert!(
        r.dropped[0].starts_with("mass was not kept") && r.dropped[0].contains("widens"),
        "{:?}",
        r.dropped
    );
    assert_eq!(
        r.gap.target.after.energy_rel_error_mean_abs,
        r.gap.target.before.energy_rel_error_mean_abs
    );
}
