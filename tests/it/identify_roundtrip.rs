//! Strategy identification, synthetic round trip (issue 11): the truth is
//! the V3 strategy with its calibration moved; "measured" is emsc's own
//! closed-loop output at 1 Hz with seeded noise, written as CSV and imported
//! through a column map (the path real logs take). `identify` starts from
//! the V3 file as shipped, with the moved values marked `fit`, fits on four
//! runs and is judged on two it never saw.
use crate::identify_truth::*;
use emsc::gap::import::Run;
use emsc::identify::{self, search::Role, Input};

fn value(r: &identify::Report, name: &str) -> f64 {
    r.values
        .iter()
        .find(|v| v.name == name)
        .unwrap_or_else(|| panic!("no value {name}"))
        .fitted
}

/// The V3 case: the marked strategy identified on the truth's four fitting
/// runs, judged on the two held out (returned too), each logged by `measure`.
fn identify_v3(measure: fn(&str, &Spec, u64) -> Run) -> (identify::Identified, Vec<Run>) {
    let (fit, hold) = v3_logs(measure);
    (identify_on(&marked(), &fit, &hold, true), hold)
}

/// The truth's four fitting runs and two held-out runs, each logged by `measure`.
fn v3_logs(measure: fn(&str, &Spec, u64) -> Run) -> (Vec<Run>, Vec<Run>) {
    let truth = truth();
    let fit: Vec<Run> = FIT
        .iter()
        .enumerate()
        .map(|(i, s)| measure(&truth, s, 11 + i as u64))
        .collect();
    let hold: Vec<Run> = HOLDOUT
        .iter()
        .enumerate()
        .map(|(i, s)| measure(&truth, s, 101 + i as u64))
        .collect();
    (fit, hold)
}

/// `marked` (a V3 strategy) identified on `fit`, judged on `hold`.
fn identify_on(marked: &str, fit: &[Run], hold: &[Run], first_guesses: bool) -> identify::Identified {
    let st = setup(marked, DT_FIT, 50.0);
    identify::identify(&Input {
        setup: &st,
        fit,
        holdout: hold,
        held_windows: &[],
        held_steps: &[],
        first_guesses,
    })
    .unwrap_or_else(|e| panic!("{e:?}"))
}

/// A prior far from the car, as a strategy adapted from another vehicle
/// has it. From the prior alone the search is stuck: the prior's CS aim
/// (15 %, the truth's 11 %) switches to charge sustaining before its CD
/// budget (12 kWh, the truth's 8) is ever reached, so the budget moves no
/// decision, is left unidentified, and the aim cannot come down without
/// it. The first guesses read both off the runs (the SOC the car holds,
/// the battery energy used at its starts) and the search refines them
/// (held out ≥ 98 % and both CO2 figures within 1 % with all four seeds
/// of docs/identify.md).
#[test]
fn v3_round_trip_from_a_far_prior() {
    let truth = truth();
    let (fit, hold) = v3_logs(measured);
    let far = far_marked();
    let plain = identify_on(&far, &fit, &hold, false);
    let found = identify_on(&far, &fit, &hold, true);
    let held = |f: &identify::Identified| f.report.holdout_identified.as_ref().unwrap().engine_on_agreement;
    let r = &found.report;
    for v in r
        .values
        .iter()
        .filter(|v| v.role != Role::Unidentified || !v.name.contains('['))
    {
        eprintln!(
            "far: {:<24} {:>8.3} -> {:>8.3} {:?} {:?}",
            v.name, v.prior, v.fitted, v.role, v.plausible
        );
    }
    for g in &r.first_guesses {
        eprintln!(
            "far: first guess {} = {} ({})",
            g.name,
            identify::listing::guess_values(g),
            g.source
        );
    }
    eprintln!(
        "far: held out {:.4} from the prior alone, {:.4} with first guesses; evaluations {} / {}",
        held(&plain),
        held(&found),
        plain.report.evaluations,
        r.evaluations
    );
    assert!(held(&plain) < 0.96, "the far prior alone reaches {}", held(&plain));
    assert!(
        value(&plain.report, "e_cd_budget") == 12.0,
        "the prior masks the CD budget"
    );
    assert!(held(&found) >= 0.98, "held-out agreement {}", held(&found));
    let e_cd = value(r, "e_cd_budget");
    assert!((e_cd / TRUE_E_CD_KWH - 1.0).abs() <= 0.05, "e_cd_budget {e_cd}");
    let aim = value(r, "soc_cs_aim");
    assert!((aim / TRUE_SOC_AIM_PCT - 1.0).abs() <= 0.05, "soc_cs_aim {aim}");
    assert!(r.first_guesses.iter().any(|g| g.name == "soc_cs_aim"));
    let page = identify::html::page(r, &found.pictures);
    assert!(page.contains("First guesses the search started from"));
    for s in &HOLDOUT {
        let (a, b) = (co2_g(&found.text, s), co2_g(&truth, s));
        eprintln!(
            "far: {}: CO2 identified {:+.2} % of the truth's",
            s.name,
            100.0 * (a / b - 1.0)
        );
        assert!((a / b - 1.0).abs() <= 0.01, "{}: CO2 {a:.1} g against {b:.1} g", s.name);
    }
}

#[test]
fn v3_round_trip() {
    let truth = truth();
    let (found, hold) = identify_v3(measured);
    let r = &found.report;
    // `EMSC_REPORT_DIR=…` keeps the HTML report of this case for a look.
    if let Some(dir) = std::env::var_os("EMSC_REPORT_DIR") {
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(
            std::path::Path::new(&dir).join("index.html"),
            identify::html::page(r, &found.pictures),
        )
        .unwrap();
    }
    let page = identify::html::page(r, &found.pictures);
    assert!(page.contains("<svg") && !page.contains("plot failed"));
    // The 41 LPS cells these runs leave unidentified are one row, not 41.
    assert!(page.contains("<summary>trq_lps — ") && !page.contains("<td>trq_lps[g=1, trq=0]</td>"));
    for v in &r.values {
        eprintln!(
            "{:<28} {:>8.3} -> {:>8.3} {:?} {:?}",
            v.name, v.prior, v.fitted, v.role, v.plausible
        );
    }
    eprintln!(
        "fit {:?}",
        (r.fit_prior.engine_on_agreement, r.fit_identified.engine_on_agreement)
    );
    let (hp, hi) = (
        r.holdout_prior.as_ref().unwrap(),
        r.holdout_identified.as_ref().unwrap(),
    );
    eprintln!(
        "holdout {:?} starts {:?} stops {:?}",
        (hp.engine_on_agreement, hi.engine_on_agreement),
        hi.starts,
        hi.stops
    );
    eprintln!("evaluations {}", r.evaluations);
    // The engine torque the logged fuel implies: the identified split is
    // closer to it than the prior, on runs it never saw; the truth's own
    // values set the floor (1 Hz means of a torque that changes within
    // the second).
    let (_, floor) = identify::replay_runs(&setup(&truth, DT_FIT, 50.0), &hold).unwrap();
    let trq = |a: &identify::Agreement| a.engine_torque_rmse_nm.expect("the logs carry the fuel rate");
    eprintln!(
        "engine torque from the logged fuel, held out: RMSE {:.1} -> {:.1} N·m (truth {:.1}) of RMS {:.1} N·m",
        trq(hp),
        trq(hi),
        trq(&floor),
        hi.engine_torque_rms_nm.unwrap_or(f64::NAN)
    );
    assert!(trq(hi) < 0.8 * trq(hp) && trq(hi) <= 1.1 * trq(&floor));
    // The written file checks clean and carries the fitted values.
    let out = setup(&found.text, DT_FIT, 50.0);
    assert!(out
        .compiled
        .warnings
        .iter()
        .all(|w| w.severity != emsc::diag::Severity::Error));
    assert!(found.text.starts_with(identify::emit::MARK));
    // Held out: engine-on agreement ≥ 98 % away from starts and stops, and
    // the timing of starts and stops within 1 s (median).
    assert!(
        hi.engine_on_agreement >= 0.98,
        "held-out agreement {}",
        hi.engine_on_agreement
    );
    assert!(hi.engine_on_agreement > hp.engine_on_agreement + 0.05);
    assert!(hi.starts.median_abs_s.unwrap() <= 1.0 && hi.stops.median_abs_s.unwrap() <= 1.0);
    // Most logged starts have a replica start within ±10 s.
    assert!(hi.starts.matched * 5 >= hi.starts.logged * 4, "{:?}", hi.starts);
    // The values the runs determine, within 5 % of the truth: the CD energy
    // budget (the double WLTC crosses it with SOC below the CS ceiling) and
    // the CS SOC aim.
    let e_cd = value(r, "e_cd_budget");
    assert!((e_cd / TRUE_E_CD_KWH - 1.0).abs() <= 0.05, "e_cd_budget {e_cd}");
    let aim = value(r, "soc_cs_aim");
    assert!((aim / TRUE_SOC_AIM_PCT - 1.0).abs() <= 0.05, "soc_cs_aim {aim}");
    // The hysteresis factor and the threshold speeds are not pinned by
    // these runs (the factor up and the threshold at light load down stop
    // the engine at the same speed), and the report says so: the truth
    // lies in each one's range that fits as well, a profile over the
    // values each trades with. One at a time, `k_hys` fitted as well only
    // within 0.60–0.695, which left the truth's 0.8 out.
    for (name, truth) in [
        ("k_hys", TRUE_K_HYS),
        ("v_hyb_cs[trq=0]", V_HYB_PRIOR[0] * V_HYB_SCALE),
        ("v_hyb_cs[trq=500]", V_HYB_PRIOR[1] * V_HYB_SCALE),
    ] {
        let v = r.values.iter().find(|v| v.name == name).unwrap();
        let (a, b) = v.plausible.unwrap();
        assert!(
            a <= truth && truth <= b,
            "{name} fits as well in {a}..{b}, the truth's {truth} outside"
        );
    }
    // And it names the trade: the factor's range is made up for by the
    // threshold at light load, and the other way round.
    let trades = |name: &str| r.values.iter().find(|v| v.name == name).unwrap().trades_with.clone();
    eprintln!("k_hys trades with {:?}", trades("k_hys"));
    eprintln!("v_hyb_cs[trq=0] trades with {:?}", trades("v_hyb_cs[trq=0]"));
    assert!(trades("k_hys").contains(&"v_hyb_cs[trq=0]".to_string()));
    assert!(trades("v_hyb_cs[trq=0]").contains(&"k_hys".to_string()));
    // The LPS cells fitted by least squares: the report's uncertainty covers
    // the truth. The residual is not noise but the open-loop
    // reconstruction's misfit, which shows as the fitting runs disagreeing
    // with each other (before the fit left out the samples around gear
    // changes, the 3rd-gear cell at 500 N·m was 39.5 ± 5.0 N·m against the
    // truth's 58.5, the runs at ± 9.1).
    for v in r.values.iter().filter(|v| v.role == Role::Split) {
        let truth = v.prior * LPS_SCALE;
        let se = v.std_error().unwrap_or(f64::INFINITY);
        let spread = v.run_spread.expect("four fitting runs inform each split value");
        eprintln!(
            "{}: {:.1} ± {:.1} (runs ± {:.1}), truth {truth:.1}",
            v.name, v.fitted, se, spread
        );
        assert!(
            (v.fitted - truth).abs() <= 3.0 * se.max(spread),
            "{}: {} ± {se} (runs ± {spread}) against the truth's {truth}",
            v.name,
            v.fitted
        );
        // And near it: the 5 % or 5 N·m holds for the cells at
        // 0 N·m; the 4th-gear cell at 500 N·m is 11 % low (the 3rd-gear one
        // was 32 % low while the shift samples counted).
        assert!(
            (v.fitted - truth).abs() <= 0.12 * truth.abs().max(1.0),
            "{}: {} against the truth's {truth}",
            v.name,
            v.fitted
        );
    }
    // Cells the runs never reach keep their prior and say so.
    let first_gear = r.values.iter().filter(|v| v.name.starts_with("trq_lps[g=1,"));
    for v in first_gear {
        assert_eq!((v.role, v.fitted), (Role::Unidentified, v.prior), "{}", v.name);
    }
    // Closed-loop CO2 of the identified strategy against the truth's on the
    // held-out runs: never further off than the shipped prior, and within
    // the 1 % (Artemis rural +0.96 %; it was +1.49 % before the
    // replay cut the torque at the logged gear changes).
    for s in &HOLDOUT {
        let (a, b, p) = (co2_g(&found.text, s), co2_g(&truth, s), co2_g(&marked(), s));
        eprintln!(
            "{}: CO2 identified {a:.1} g, truth {b:.1} g ({:+.2} %; prior {:+.2} %)",
            s.name,
            100.0 * (a / b - 1.0),
            100.0 * (p / b - 1.0)
        );
        assert!(
            (a / b - 1.0).abs() <= (p / b - 1.0).abs(),
            "{}: identified further off than the prior",
            s.name
        );
        assert!(
            (a / b - 1.0).abs() <= 0.01,
            "{}: CO2 {a:.1} g against the truth's {b:.1} g",
            s.name
        );
    }
}

/// Identify `marked` against `truth` on bundled vehicle `stem` at the step
/// `emsc identify` takes by default (the one that suits the strategy's
/// timers); print and return the report and the identified text.
///
/// At a coarser step than the closed loop's the identified thresholds carry
/// the coarse grid's late reaction: on V2 (0.2 s by default) replayed at
/// 0.5 s the held-out Artemis rural CO2 comes out +1.08 % (+0.06 % at 0.2 s;
/// docs/identify.md, "The replay's step").
fn round_trip(stem: &str, marked: &str, truth: &str, fit: &[Spec], hold: &[Spec]) -> identify::Identified {
    let dt = {
        let st = setup_for(stem, marked, DT_FIT, 50.0);
        emsc::compile::suited_step(&st.compiled.program, DT_FIT).0
    };
    let log = |s: &Spec, seed: u64| measured_with_at(vehicle_of(stem), truth, s, seed, dt);
    let fit: Vec<Run> = fit.iter().enumerate().map(|(i, s)| log(s, 31 + i as u64)).collect();
    let hold: Vec<Run> = hold.iter().enumerate().map(|(i, s)| log(s, 131 + i as u64)).collect();
    let st = setup_for(stem, marked, dt, 50.0);
    let found = identify::identify(&Input {
        setup: &st,
        fit: &fit,
        holdout: &hold,
        held_windows: &[],
        held_steps: &[],
        first_guesses: true,
    })
    .unwrap_or_else(|e| panic!("{e:?}"));
    let r = &found.report;
    for v in r.values.iter().filter(|v| v.role != Role::Unidentified) {
        eprintln!(
            "{stem}: {:<28} {:>8.3} -> {:>8.3} {:?} (fits as well: {:?})",
            v.name, v.prior, v.fitted, v.role, v.plausible
        );
    }
    let (hp, hi) = (
        r.holdout_prior.as_ref().unwrap(),
        r.holdout_identified.as_ref().unwrap(),
    );
    eprintln!(
        "{stem}: held out {:.4} -> {:.4}, starts {:?}, stops {:?}, evaluations {}, step {dt} s",
        hp.engine_on_agreement, hi.engine_on_agreement, hi.starts, hi.stops, r.evaluations
    );
    found
}

#[test]
fn v2_round_trip() {
    let stem = "v2_p0p2_phev";
    let shipped = strategy_text(stem);
    let marked = sub(
        &shipped,
        "table v_hyb(trq: Nm, soc: %) -> km/h {",
        "table v_hyb(trq: Nm, soc: %) -> km/h fit in [10 km/h, 160 km/h] {",
    );
    let marked = sub(
        &marked,
        "table trq_load(p: %) -> Nm {",
        "table trq_load(p: %) -> Nm fit in [20 Nm, 200 Nm] {",
    );
    let marked = sub(
        &marked,
        "param soc_aim      : %    = 10.75 %;",
        "param soc_aim      : %    = 10.75 % fit in [5 %, 20 %];",
    );
    let truth = scale_table(&scale_table(&shipped, "v_hyb", 0.85), "trq_load", 1.2);
    let truth = sub(
        &truth,
        "param soc_aim      : %    = 10.75 %;",
        "param soc_aim      : %    = 12 %;",
    );
    let fit = [
        Spec {
            name: "wltc",
            cycles: &["wltc3b"],
            soc0_pct: 40.0,
        },
        Spec {
            name: "nedc",
            cycles: &["nedc"],
            soc0_pct: 12.0,
        },
        Spec {
            name: "artemis_urban",
            cycles: &["artemis_urban"],
            soc0_pct: 20.0,
        },
        Spec {
            name: "artemis_motorway",
            cycles: &["artemis_motorway"],
            soc0_pct: 13.0,
        },
    ];
    let hold = [
        Spec {
            name: "artemis_rural",
            cycles: &["artemis_rural"],
            soc0_pct: 25.0,
        },
        Spec {
            name: "us06",
            cycles: &["us06", "us06"],
            soc0_pct: 12.0,
        },
    ];
    let found = round_trip(stem, &marked, &truth, &fit, &hold);
    let r = &found.report;
    let hi = r.holdout_identified.as_ref().unwrap();
    assert!(
        hi.engine_on_agreement >= 0.98,
        "held-out agreement {}",
        hi.engine_on_agreement
    );
    assert!(hi.starts.median_abs_s.unwrap() <= 1.0 && hi.stops.median_abs_s.unwrap() <= 1.0);
    let aim = value(r, "soc_aim");
    assert!((aim / 12.0 - 1.0).abs() <= 0.05, "soc_aim {aim}");
    // The threshold map's visited cells against the truth's (0.85 × the
    // prior): within 5 % or 2 km/h. The cells the runs do not pin follow
    // the pinned ones (settling); without it 4 of the 12 were, and 7 before
    // the replay cut the torque at the logged gear changes. With first
    // guesses at 0.2 s the runs visit 15 and 10 of them are (12 at the other
    // seed offsets; the count swings with the noise seed, docs/identify.md).
    let cells: Vec<_> = r
        .values
        .iter()
        .filter(|v| v.name.starts_with("v_hyb[") && v.role != Role::Unidentified)
        .collect();
    let close = cells
        .iter()
        .filter(|v| (v.fitted - 0.85 * v.prior).abs() <= (0.05 * 0.85 * v.prior).max(2.0))
        .count();
    eprintln!(
        "{stem}: {close} of {} visited v_hyb cells within 5 % or 2 km/h",
        cells.len()
    );
    assert!(
        cells.len() >= 12 && close >= 10,
        "{close} of {} v_hyb cells",
        cells.len()
    );
    co2_within_1_pct(stem, &found.text, &truth, &marked, &hold);
}

/// V1 (P0 mild hybrid): the engine runs throughout these cycles, so the
/// engine decisions say nothing; the truth boosts, but only with the pedal
/// at 53 % or more, where the prior's 40 % and the truth's 50 % decide
/// alike. What is asserted is what holds: the boost threshold is reported
/// unidentified and the closed-loop CO2 stays within 1 %
/// (docs/identify.md has the values).
#[test]
fn v1_round_trip() {
    let stem = "v1_p0_mhev";
    let shipped = strategy_text(stem);
    let mark = |t: &str| {
        let t = sub(
            t,
            "param v_regen_min    : km/h = 10 km/h;",
            "param v_regen_min    : km/h = 10 km/h fit in [3 km/h, 30 km/h];",
        );
        let t = sub(
            &t,
            "param pedal_boost    : %    = 40 %;",
            "param pedal_boost    : %    = 40 % fit in [10 %, 90 %];",
        );
        sub(
            &t,
            "param v_sail_min     : km/h = 50 km/h;",
            "param v_sail_min     : km/h = 50 km/h fit in [20 km/h, 100 km/h];",
        )
    };
    let marked = mark(&shipped);
    let truth = sub(
        &shipped,
        "param v_regen_min    : km/h = 10 km/h;",
        "param v_regen_min    : km/h = 15 km/h;",
    );
    let truth = sub(
        &truth,
        "param pedal_boost    : %    = 40 %;",
        "param pedal_boost    : %    = 50 %;",
    );
    let truth = sub(
        &truth,
        "param v_sail_min     : km/h = 50 km/h;",
        "param v_sail_min     : km/h = 60 km/h;",
    );
    let fit = [
        Spec {
            name: "wltc",
            cycles: &["wltc3b"],
            soc0_pct: 50.0,
        },
        Spec {
            name: "nedc",
            cycles: &["nedc"],
            soc0_pct: 40.0,
        },
        Spec {
            name: "artemis_urban",
            cycles: &["artemis_urban"],
            soc0_pct: 45.0,
        },
        Spec {
            name: "artemis_motorway",
            cycles: &["artemis_motorway"],
            soc0_pct: 30.0,
        },
    ];
    let hold = [
        Spec {
            name: "artemis_rural",
            cycles: &["artemis_rural"],
            soc0_pct: 45.0,
        },
        Spec {
            name: "us06",
            cycles: &["us06", "us06"],
            soc0_pct: 40.0,
        },
    ];
    let found = round_trip(stem, &marked, &truth, &fit, &hold);
    // The regen cut-off speed (truth 15 km/h) lies near a downshift (2 → 1
    // at 15.5 km/h in these runs), where a 1 Hz sample mixes two gears and
    // the shift's interruption; those samples are left out of the power
    // comparison, and what is left cannot tell 15 from 18 km/h. The report
    // says so: the truth lies in the range that fits as well. (The 18.1 km/h
    // it once reported came from the replay's engine-off gear, which never
    // shifted after its first shift.)
    let v = found.report.values.iter().find(|v| v.name == "v_regen_min").unwrap();
    let (a, b) = v.plausible.expect("the regen cut-off moves the machines' power");
    assert!(a <= 15.0 && 15.0 <= b, "v_regen_min fits as well in {a}..{b}");
    let boost = found.report.values.iter().find(|v| v.name == "pedal_boost").unwrap();
    assert_eq!((boost.role, boost.fitted), (Role::Unidentified, boost.prior));
    co2_within_1_pct(stem, &found.text, &truth, &marked, &hold);
}

/// Closed-loop CO2 of the identified strategy within 1 % of the truth's on
/// every held-out run (the prior's figure printed beside it).
fn co2_within_1_pct(stem: &str, identified: &str, truth: &str, prior: &str, hold: &[Spec]) {
    for s in hold {
        let (a, b, p) = (
            co2_for(stem, identified, s),
            co2_for(stem, truth, s),
            co2_for(stem, prior, s),
        );
        eprintln!(
            "{stem} {}: CO2 {:+.2} % (prior {:+.2} %)",
            s.name,
            100.0 * (a / b - 1.0),
            100.0 * (p / b - 1.0)
        );
        assert!(
            (a / b - 1.0).abs() <= 0.01,
            "{}: CO2 {a:.1} g against the truth's {b:.1} g",
            s.name
        );
    }
}

/// The V3 round trip with the accelerator pedal logged: the replay takes
/// the driver's traction request from it (over the vehicle's pedal map)
/// instead of rebuilding it from the speed, so the request carries the
/// driver's reaction to the powertrain's transients that the speed log
/// hides. The stops lose their bias; the hysteresis factor stays short of
/// the truth's, as from the speed alone (docs/identify.md).
#[test]
fn v3_round_trip_with_the_pedal_logged() {
    let (found, _) = identify_v3(measured_with_pedal);
    let r = &found.report;
    for v in &r.values {
        eprintln!(
            "pedal: {:<28} {:>8.3} -> {:>8.3} {:?} {:?}",
            v.name, v.prior, v.fitted, v.role, v.plausible
        );
    }
    let hi = r.holdout_identified.as_ref().unwrap();
    eprintln!(
        "pedal: holdout {:?} starts {:?} stops {:?}",
        (
            r.holdout_prior.as_ref().unwrap().engine_on_agreement,
            hi.engine_on_agreement
        ),
        hi.starts,
        hi.stops
    );
    assert!(r.assumptions.iter().any(|a| a.contains("accelerator pedal")));
    assert!(
        hi.engine_on_agreement >= 0.98,
        "held-out agreement {}",
        hi.engine_on_agreement
    );
    // What the pedal brings: the stops are no longer early on average
    // (−0.6 s from the speed alone). The hysteresis factor stays above
    // 0.67 (the truth's is 0.8): 0.684, against 0.687 from the speed alone
    // since the replay cuts the torque at the logged gear changes (0.626
    // from the speed before, when the pedal's 0.688 was above the whole
    // range that fitted as well without it).
    let bias = hi.stops.mean_s.expect("stops matched");
    assert!(bias.abs() < 0.3, "stops {bias:+.2} s off on average");
    let k_hys = value(r, "k_hys");
    assert!(k_hys > 0.67, "k_hys {k_hys}");
}
