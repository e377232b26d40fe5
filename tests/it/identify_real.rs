//! Strategy identification on real data (the CO2MPAS demo's cold WLTC) and
//! on bad input. Two WLTC phases are fitted, the other two held out (the
//! replay runs through them, the fit never counts their steps), in both
//! directions; the identified strategy must beat its prior and the depth-4
//! tree baseline on the held-out phases.
use crate::gap_support::{map, root, sound};
use emsc::diag::SourceFile;
use emsc::gap::columns::Channel;
use emsc::gap::import::{import, Run};
use emsc::identify::{self, IdentifyError, Input};
use emsc::setup::{load, Setup, SetupOptions, Vehicle};

const DT: f64 = 0.5;
/// WLTC phase ends of the test, s.
const LOW: (f64, f64) = (0.0, 589.0);
const MEDIUM: (f64, f64) = (589.0, 1022.0);
const HIGH: (f64, f64) = (1022.0, 1477.0);
const EXTRA_HIGH: (f64, f64) = (1477.0, 1800.0);

fn setup_with(strategy: &str) -> Setup {
    setup_with_dt(strategy, DT)
}

fn setup_with_dt(strategy: &str, dt: f64) -> Setup {
    let v = std::fs::read_to_string(root().join("vehicles/co2mpas_hev.ron")).unwrap();
    let vehicle = Vehicle::parse(SourceFile::new("vehicles/co2mpas_hev.ron", v)).unwrap();
    let opts = SetupOptions {
        dt_s: dt,
        ..Default::default()
    };
    load(vehicle, SourceFile::new("strategies/co2mpas_hev.ems", strategy), &opts).unwrap_or_else(|e| panic!("{e:?}"))
}

fn strategy() -> String {
    std::fs::read_to_string(root().join("strategies/co2mpas_hev.ems")).unwrap()
}

fn run() -> Run {
    import(
        &root().join("measured/co2mpas_hev/hev_p0p2_gasoline_WLTP-H.csv.gz"),
        &map("co2mpas_hev"),
        DT,
    )
    .unwrap()
}

fn held_out(windows: &[(f64, f64)]) -> identify::Report {
    let st = setup_with(&strategy());
    let runs = [run()];
    let found = identify::identify(&Input {
        setup: &st,
        fit: &runs,
        holdout: &[],
        held_windows: windows,
        held_steps: &[],
        first_guesses: true,
    })
    .unwrap_or_else(|e| panic!("{e:?}"));
    // The written strategy compiles for the vehicle.
    setup_with(&found.text);
    found.report
}

#[test]
fn co2mpas_phases_held_out_both_ways() {
    for windows in [[MEDIUM, EXTRA_HIGH], [LOW, HIGH]] {
        let r = held_out(&windows);
        let (p, i) = (
            r.held_windows_prior.as_ref().unwrap().engine_on_agreement,
            r.held_windows_identified.as_ref().unwrap().engine_on_agreement,
        );
        let tree = r.baseline.held_windows.unwrap();
        eprintln!("held out {windows:?}: prior {p:.3}, identified {i:.3}, tree {tree:.3}");
        assert!(i > p, "identification lowered the held-out agreement: {p} -> {i}");
        assert!(
            i > tree,
            "the depth-4 tree ({tree}) beats the identified strategy ({i})"
        );
        // Fitted on the fit phases only: better there than before.
        assert!(r.fit_identified.engine_on_agreement > r.fit_prior.engine_on_agreement);
    }
}

#[test]
fn nothing_free_is_refused_with_the_way_to_mark_one() {
    // Every ` fit in [..]` clause removed.
    let mut plain = strategy();
    while let Some(a) = plain.find(" fit in [") {
        let b = a + plain[a..].find(']').unwrap() + 1;
        plain.replace_range(a..b, "");
    }
    let st = setup_with(&plain);
    let err = identify::identify(&Input {
        setup: &st,
        fit: &[run()],
        holdout: &[],
        held_windows: &[],
        held_steps: &[],
        first_guesses: true,
    })
    .unwrap_err();
    assert!(matches!(err, IdentifyError::NothingFree { .. }), "{err:?}");
    let help = miette::Diagnostic::help(&err).unwrap().to_string();
    assert!(help.contains("fit in ["), "{help}");
}

#[test]
fn a_log_without_engine_speed_names_the_channel_and_its_use() {
    let st = setup_with(&strategy());
    let mut r = run();
    r.channels.remove(&Channel::EngineSpeed);
    let err = identify::identify(&Input {
        setup: &st,
        fit: &[r],
        holdout: &[],
        held_windows: &[],
        held_steps: &[],
        first_guesses: true,
    })
    .unwrap_err();
    match &err {
        IdentifyError::MissingChannel { channel, purpose, .. } => {
            assert_eq!(*channel, "engine_speed");
            assert!(purpose.contains("engine runs"), "{purpose}");
        }
        e => panic!("{e:?}"),
    }
}

#[test]
fn a_fit_range_without_its_prior_is_a_located_error() {
    let text = strategy().replace("= 12 kW fit in [3 kW, 40 kW];", "= 12 kW fit in [15 kW, 40 kW];");
    let src = SourceFile::new("s.ems", text.as_str());
    let r = emsc::check(&emsc::CompileInput::new(&src, None, DT));
    let d = r
        .diagnostics
        .iter()
        .find(|d| d.message.contains("outside its fit range"))
        .unwrap_or_else(|| panic!("{:?}", r.diagnostics));
    assert!(d.message.contains("p_hyb_warm"));
    // Labelled at the value and at the range.
    let at = |s: &str| text.find(s).unwrap();
    assert!(d.labels.iter().any(|l| l.span.start == at("12 kW fit")));
    assert!(d.labels.iter().any(|l| l.span.start == at("fit in [15 kW")));
    // A free param without a range, and an empty range, are errors too.
    for (from, to, msg) in [
        ("= 12 kW fit in [3 kW, 40 kW];", "= 12 kW fit;", "has no search range"),
        (
            "= 12 kW fit in [3 kW, 40 kW];",
            "= 12 kW fit in [40 kW, 3 kW];",
            "empty fit range",
        ),
    ] {
        let t = strategy().replace(from, to);
        let src = SourceFile::new("s.ems", t.as_str());
        let r = emsc::check(&emsc::CompileInput::new(&src, None, DT));
        assert!(
            r.diagnostics.iter().any(|d| d.message.contains(msg)),
            "{msg}: {:?}",
            r.diagnostics
        );
    }
}

/// The Prius c road log (normal operation, 690 s in three segments), split
/// at 179 s of its third segment into two halves of equal length: fitted on
/// one, judged on the other, both ways; with the car's power split and with
/// the P0-P2 approximation the identification was first built on.
#[test]
fn prius_c_halves_both_ways() {
    let read = |p: &str| std::fs::read_to_string(root().join(p)).unwrap();
    let m = map("prius_c");
    let runs: Vec<Run> = (1..=3)
        .map(|k| import(&root().join(format!("measured/prius_c/segment{k}.csv.gz")), &m, DT).unwrap())
        .collect();
    for stem in ["prius_c_split", "prius_c"] {
        let (v, s) = (format!("vehicles/{stem}.ron"), format!("strategies/{stem}.ems"));
        let vehicle = Vehicle::parse(SourceFile::new(v.as_str(), read(&v))).unwrap();
        let opts = SetupOptions {
            dt_s: DT,
            ..Default::default()
        };
        let st = load(vehicle, SourceFile::new(s.as_str(), read(&s)), &opts).unwrap_or_else(|e| panic!("{e:?}"));
        for windows in [[(179.0, f64::INFINITY)], [(0.0, 179.0)]] {
            let found = |first_guesses| {
                identify::identify(&Input {
                    setup: &st,
                    fit: &runs,
                    holdout: &[],
                    held_windows: &windows,
                    held_steps: &[],
                    first_guesses,
                })
                .unwrap_or_else(|e| panic!("{e:?}"))
                .report
            };
            let r = found(false);
            let held = |r: &identify::Report| r.held_windows_identified.as_ref().unwrap().engine_on_agreement;
            let (p, i) = (r.held_windows_prior.as_ref().unwrap().engine_on_agreement, held(&r));
            let tree = r.baseline.held_windows.unwrap();
            eprintln!("{stem}, held out {windows:?}: prior {p:.3}, identified {i:.3}, tree {tree:.3}");
            assert!(
                i > p && i > tree,
                "{stem}, held out {windows:?}: prior {p}, identified {i}, tree {tree}"
            );
            if stem == "prius_c" {
                // Fitted on the warm half, the coolant threshold at the 5th
                // percentile of the coolant at the starts (79 °C) explains
                // one restart, less than 2 s of decisions: not taken, as it
                // would run the engine through the cold half (77.6 % held
                // out when it was).
                let g = found(true);
                let guessed: Vec<&str> = g.first_guesses.iter().map(|f| f.name.as_str()).collect();
                eprintln!(
                    "{stem}, held out {windows:?}, first guesses {guessed:?}: {:.3}",
                    held(&g)
                );
                assert!(!guessed.contains(&"t_warm"), "{guessed:?}");
                assert!(
                    held(&g) > tree && held(&g) >= i - 0.01,
                    "with first guesses {}",
                    held(&g)
                );
            }
        }
    }
}

/// `emsc gap` without the measured split: its decision channel says where
/// the strategy file runs the engine when the car does not, and the
/// disagreement shrinks once the strategy is identified on the same run.
#[test]
fn gap_decision_channel_on_co2mpas() {
    use crate::gap_support::co2mpas_run;
    use emsc::gap::{diagnose, diagnose_with, Config, Input as GapInput};
    use emsc::hcu::Controller;
    let st = setup_with(&strategy());
    let found = identify::identify(&Input {
        setup: &st,
        fit: &[run()],
        holdout: &[],
        held_windows: &[],
        held_steps: &[],
        first_guesses: true,
    })
    .unwrap();
    let spec = st.vehicle.spec.clone();
    let target = co2mpas_run();
    let warm = target.window(1022.0, f64::INFINITY).unwrap();
    let disagreement = |text: &str, with_strategy: bool| {
        let s = setup_with_dt(text, crate::gap_support::CO2MPAS_DT);
        let chunk = s.compiled.chunk.clone();
        let make = move || -> Box<dyn Controller> { Box::new(emsc::vm::Vm::new(chunk.clone()).unwrap()) };
        let input = GapInput {
            spec: &spec,
            make: &make,
            base: vec![warm.clone()],
            target: vec![target.clone()],
            holdout: vec![],
        };
        let r = if with_strategy {
            sound(diagnose_with(&input, &Config::default(), Some(&s)).unwrap())
        } else {
            sound(diagnose(&input, &Config::default()).unwrap())
        };
        if with_strategy {
            // The strategy effect: identified on the even phases for the odd
            // ones and back; it brings the replayed decisions closer to the
            // car's, and is named only if it wins on the held-out blocks.
            let st = r.strategy.as_ref().expect("the CO2MPAS strategy marks values fit");
            eprintln!(
                "strategy effect: gain {:.3}, score {:.3}, gap {:.3} -> {:.3}, disagreement {:?} -> {:?}, named {}",
                st.gain,
                st.score,
                st.gap_before.energy_rel_error_mean_abs,
                st.gap_after.energy_rel_error_mean_abs,
                st.disagreement_before,
                st.disagreement_after,
                st.named
            );
            assert!(st.disagreement_after.unwrap() < st.disagreement_before.unwrap());
            crate::gap_support::assert_strategy_naming_rule(&r);
            assert!(!st.values.is_empty());
        }
        // The replay followed the logged speed (the follow check of the target run).
        let follow: Vec<_> = r.import.iter().filter_map(|i| i.follow.as_ref()).collect();
        assert_eq!(follow.len(), 1);
        assert!(follow[0].followed && follow[0].max_speed_error_kmh < 5.0, "{follow:?}");
        // The HTML report draws every plot (traces, both heat maps, the bars).
        let page = emsc::gap::html::page(&r);
        assert!(page.matches("<svg").count() >= 4 && !page.contains("plot failed"));
        let d = r
            .decisions
            .expect("a hybrid with logged engine speed has a decision channel");
        // The bins of every dimension share out all the disagreeing time.
        let mut dims: Vec<&str> = d.shares.iter().map(|s| s.dimension.as_str()).collect();
        dims.sort();
        dims.dedup();
        for dim in dims {
            let sum: f64 = d
                .shares
                .iter()
                .filter(|s| s.dimension == dim)
                .map(|s| s.share_of_disagreement)
                .sum();
            assert!((sum - 1.0).abs() < 1e-9, "{dim}: {sum}");
        }
        d.disagreement
    };
    let (shipped, identified) = (disagreement(&strategy(), true), disagreement(&found.text, false));
    eprintln!("gap decision channel, disagreement: shipped {shipped:.3}, identified {identified:.3}");
    assert!(shipped > 0.05, "{shipped}");
    assert!(identified < shipped, "{identified} against {shipped}");
}

/// The BEV cases' strategies mark nothing free: the `strategy` effect is
/// not evaluated there, so it cannot be selected and every BEV result holds.
#[test]
fn bev_strategies_offer_no_strategy_effect() {
    for stem in ["jlu_bev", "tum_bmw_i3"] {
        let read = |p: &str| std::fs::read_to_string(root().join(p)).unwrap();
        let v = format!("vehicles/{stem}.ron");
        let vehicle = Vehicle::parse(SourceFile::new(v.clone(), read(&v))).unwrap();
        let sp = format!("strategies/{stem}.ems");
        let st = load(
            vehicle,
            SourceFile::new(sp.clone(), read(&sp)),
            &SetupOptions {
                dt_s: DT,
                ..Default::default()
            },
        )
        .unwrap_or_else(|e| panic!("{e:?}"));
        assert!(
            matches!(identify::free_values(&st), Err(IdentifyError::NothingFree { .. })),
            "{stem}"
        );
    }
}

/// A value fitted at a bound is written inside its range (the compiler
/// would refuse a rounding just outside it).
#[test]
fn written_numbers_stay_inside_their_fit_range() {
    use emsc::identify::emit::{short, short_within};
    assert_eq!(short(12.345), "12.35");
    let s = short_within(12.345, 10.0, 12.345);
    let v: f64 = s.parse().unwrap();
    assert!((10.0..=12.345).contains(&v) && (v - 12.345).abs() < 1e-3, "{s}");
    assert_eq!(short_within(11.0, 10.0, 12.345), "11");
}

/// Held-out step flags must match the fitting runs; holding out everything
/// is refused instead of returning the prior as "identified".
#[test]
fn held_out_steps_are_checked() {
    let st = setup_with(&strategy());
    let runs = [run()];
    let identify_with = |held: &[Vec<bool>]| {
        identify::identify(&Input {
            setup: &st,
            fit: &runs,
            holdout: &[],
            held_windows: &[],
            held_steps: held,
            first_guesses: true,
        })
    };
    assert!(matches!(
        identify_with(&[vec![false; 3]]),
        Err(IdentifyError::HeldSteps { .. })
    ));
    assert!(matches!(
        identify_with(&[vec![true; runs[0].n]]),
        Err(IdentifyError::NothingToFit)
    ));
}

/// The default step of `gap` and `identify` suits the strategy: its
/// shortest timer spans at least three steps; without timers, 0.5 s.
#[test]
fn the_default_step_suits_the_strategy() {
    use emsc::compile::suited_step;
    let at = |stem: &str| {
        let read = |p: &str| std::fs::read_to_string(root().join(p)).unwrap();
        let v = format!("vehicles/{stem}.ron");
        let vehicle = Vehicle::parse(SourceFile::new(v.clone(), read(&v))).unwrap();
        let sp = format!("strategies/{stem}.ems");
        let st = load(
            vehicle,
            SourceFile::new(sp.clone(), read(&sp)),
            &SetupOptions {
                dt_s: 0.5,
                ..Default::default()
            },
        )
        .unwrap_or_else(|e| panic!("{e:?}"));
        suited_step(&st.compiled.program, 0.5)
    };
    // V3 debounces the engine start over 0.3 s.
    assert_eq!(at("v3_p2_phev"), (0.1, Some(0.3)));
    assert_eq!(at("prius_c"), (0.5, Some(2.0)));
    assert_eq!(at("jlu_bev"), (0.5, None));
}

/// The battery balance accounts for the strategy's share of a hybrid's fuel
/// gap. On the warm phases the car draws its battery down; a replayed
/// strategy that keeps that energy burns fuel for it. Valued at the model's
/// own margin, the gap at the car's balance (the one `emsc gap` works on)
/// comes within 2.5 points of the measured split's (which imposes the car's
/// balance by construction), for the strategy as shipped and as identified,
/// each much closer than the gap as replayed. Nothing is calibrated (no base runs), so only the strategy
/// differs between the three replays.
#[test]
fn battery_balance_accounts_for_the_strategy_share_on_co2mpas() {
    use crate::gap_support::{co2mpas_run, CO2MPAS_DT};
    use emsc::gap::{diagnose, Config, Input as GapInput};
    use emsc::hcu::Controller;
    let found = identify::identify(&Input {
        setup: &setup_with(&strategy()),
        fit: &[run()],
        holdout: &[],
        held_windows: &[],
        held_steps: &[],
        first_guesses: true,
    })
    .unwrap();
    let spec = setup_with(&strategy()).vehicle.spec.clone();
    let warm = co2mpas_run().window(HIGH.0, f64::INFINITY).unwrap();
    let gap = |text: &str, measured_split: bool| {
        let s = setup_with_dt(text, CO2MPAS_DT);
        let chunk = s.compiled.chunk.clone();
        let make = move || -> Box<dyn Controller> { Box::new(emsc::vm::Vm::new(chunk.clone()).unwrap()) };
        let cfg = Config {
            effects: vec![],
            measured_split,
            strategy_effect: false,
            ..Config::default()
        };
        let input = GapInput {
            spec: &spec,
            make: &make,
            base: vec![],
            target: vec![warm.clone()],
            holdout: vec![],
        };
        sound(diagnose(&input, &cfg).unwrap())
    };
    let split = gap(&strategy(), true);
    assert!(split.battery_balance.is_none(), "the split imposes the car's balance");
    let g_split = split.gap.target.before.mean_rel_error;
    for (name, text) in [("shipped", strategy()), ("identified", found.text.clone())] {
        let r = gap(&text, false);
        let b = r.battery_balance.expect("a hybrid logging battery power and CO2");
        let run = &b.runs[0];
        eprintln!(
            "{name}: drawn car {:.0} Wh, model {:.0} Wh, worth {:.0} Wh fuel (engine {:.3}, machines {:.3}); gap {:+.4} -> {:+.4} at the car's balance; measured split {g_split:+.4}",
            run.car_drawn_kwh * 1e3,
            run.model_drawn_kwh * 1e3,
            run.fuel_worth_kwh * 1e3,
            run.engine_marginal_eff,
            run.machine_eff,
            run.gap,
            run.gap_at_car_balance
        );
        // The report's gap is the one at the car's balance; the car drew
        // more than the model, so the model's fuel as replayed holds the
        // worth of what it kept.
        assert!((run.gap_at_car_balance - r.gap.target.before.mean_rel_error).abs() < 1e-9);
        assert!(run.car_drawn_kwh > run.model_drawn_kwh && run.fuel_worth_kwh > 0.0);
        assert!((0.25..0.5).contains(&run.engine_marginal_eff) && (0.6..1.0).contains(&run.machine_eff));
        let (off, off_corrected) = ((run.gap - g_split).abs(), (run.gap_at_car_balance - g_split).abs());
        assert!(
            off_corrected <= 0.025 && off_corrected < 0.5 * off,
            "{name}: {off} -> {off_corrected}"
        );
    }
}
