//! TUM BMW i3: base = summer trips, target / holdout = alternate winter trips;
//! the heater and A/C columns are withheld (measured/tum_bmw_i3.ron).
use crate::gap_support::*;
use emsc::gap::columns::Channel;
use emsc::gap::{diagnose, Config, Input};

#[test]
fn tum_winter_load_is_found_and_matches_the_logged_heating() {
    let spec = spec("tum_bmw_i3");
    let make = factory("tum_bmw_i3", &spec);
    let m = map("tum_bmw_i3");
    let base = runs("tum_bmw_i3/trips_1hz", &m, |f| f.starts_with("TripA"));
    let winter = runs("tum_bmw_i3/trips_1hz", &m, |f| f.starts_with("TripB"));
    let (t, h): (Vec<_>, Vec<_>) = winter.into_iter().enumerate().partition(|(i, _)| i % 2 == 0);
    let target: Vec<_> = t.into_iter().map(|x| x.1).collect();
    let holdout: Vec<_> = h.into_iter().map(|x| x.1).collect();
    let cfg = Config::default();
    let input = Input {
        spec: &spec,
        make: &make,
        base: base.clone(),
        target: target.clone(),
        holdout: holdout.clone(),
    };
    let r = sound(diagnose(&input, &cfg).unwrap());
    assert_base_fit_physical(&r);
    println!("{}", r.to_text());
    let first = r.selected.first().cloned().unwrap_or_default();
    assert!(first == "aux_load" || first == "hvac_load", "{:?}", r.selected);
    let g = &r.gap;
    assert!(g.holdout.after.energy_rel_error_mean_abs <= 0.5 * g.holdout.before.energy_rel_error_mean_abs);
    // The forecast is reported; with an ambient band this narrow it has little
    // to predict the per-trip load from (docs/gap.md), so it is only bounded.
    let f = g
        .holdout
        .forecast
        .as_ref()
        .expect("a forecast")
        .energy_rel_error_mean_abs;
    assert!(
        f.is_finite() && f < g.holdout.before.energy_rel_error_mean_abs,
        "forecast {f}"
    );
    println!(
        "TUM forecast: holdout {:.1} % -> {:.1} % (cross-fitted {:.1} %); {}",
        g.holdout.before.energy_rel_error_mean_abs * 100.0,
        f * 100.0,
        g.holdout.after.energy_rel_error_mean_abs * 100.0,
        r.forecast_relations
            .iter()
            .map(|x| x.text.clone())
            .collect::<Vec<_>>()
            .join("; ")
    );
    assert!(g.target.after.energy_rel_error_mean_abs <= 0.5 * g.target.before.energy_rel_error_mean_abs);

    // Estimated mean extra load per winter trip vs the logged heater + A/C power.
    let known = map("tum_bmw_i3_known");
    let logged = runs("tum_bmw_i3/trips_1hz", &known, |f| f.starts_with("TripB"));
    let e = r.effects.iter().find(|e| e.name == first).unwrap();
    let (mut est, mut log) = (vec![], vec![]);
    for pr in &e.per_run {
        let l = logged.iter().find(|x| x.name == pr.run).unwrap();
        est.push(pr.value);
        log.push(l.mean(Channel::AuxPower));
    }
    let rr = pearson(&est, &log);
    println!(
        "{first}: per-run estimate vs logged heater + A/C over {} winter trips: r = {rr:.3}",
        est.len()
    );
    for (a, b) in est.iter().zip(&log) {
        println!("  estimated {a:8.0} W   logged {b:8.0} W");
    }
    assert!(rr >= 0.7, "r = {rr}");

    // The logged load as a known input: what is left to attribute.
    let kt = runs("tum_bmw_i3/trips_1hz", &known, |f| f.starts_with("TripB"));
    let kb = runs("tum_bmw_i3/trips_1hz", &known, |f| f.starts_with("TripA"));
    let (t2, h2): (Vec<_>, Vec<_>) = kt.into_iter().enumerate().partition(|(i, _)| i % 2 == 0);
    let input2 = Input {
        spec: &spec,
        make: &make,
        base: kb,
        target: t2.into_iter().map(|x| x.1).collect(),
        holdout: h2.into_iter().map(|x| x.1).collect(),
    };
    let cfg2 = Config {
        known_aux: true,
        effects: cfg.effects.clone(),
        ..Config::default()
    };
    let r2 = sound(diagnose(&input2, &cfg2).unwrap());
    println!("--- logged heater + A/C as a known input ---\n{}", r2.to_text());
    println!(
        "attribution: the tool's load explains the winter gap {:.1} % -> {:.1} % (holdout); with the logged load as input the gap before effects is {:.1} % (holdout), after {:.1} %",
        g.holdout.before.energy_rel_error_mean_abs * 100.0,
        g.holdout.after.energy_rel_error_mean_abs * 100.0,
        r2.gap.holdout.before.energy_rel_error_mean_abs * 100.0,
        r2.gap.holdout.after.energy_rel_error_mean_abs * 100.0
    );
    assert!(r2.gap.holdout.before.energy_rel_error_mean_abs < g.holdout.before.energy_rel_error_mean_abs);

    // battery_temperature made available.
    let input3 = Input {
        spec: &spec,
        make: &make,
        base,
        target,
        holdout,
    };
    let r3 = sound(diagnose(&input3, &Config::default()).unwrap());
    let bt = r3.effects.iter().find(|e| e.name == "battery_temperature").unwrap();
    println!(
        "--- battery_temperature available --- selected {:?}; battery_temperature: held-out gain {:.2} %, selected {}, params {:?}; holdout gap after {:.2} % (without it {:.2} %)",
        r3.selected, bt.cv_gain * 100.0, bt.selected, bt.params, r3.gap.holdout.after.energy_rel_error_mean_abs * 100.0, g.holdout.after.energy_rel_error_mean_abs * 100.0
    );
}
