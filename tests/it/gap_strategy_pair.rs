//! The `strategy` effect paired with a physical one (`src/gap/joint.rs`):
//! the car (synthetic) has both a strategy calibrated unlike the file's and
//! an electrical load the model lacks. The load alone is selected first,
//! but it overstates the load: it also stands for the energy the car's
//! strategy spends unlike the file's. The strategy's part is identified on
//! either half of the blocks, and paired with it the load is found at its
//! true size; the pair scores best, so the strategy is named together with
//! the load (`docs/gap.md`). Replayed at 0.2 s, the step `emsc gap` chooses:
//! at 0.5 s V3's closed loop oscillates and the pair was not named.
use crate::gap_support::{sound, step_for};
use crate::identify_truth::*;
use emsc::diag::SourceFile;
use emsc::gap::{diagnose_with, Config, Input};
use emsc::hcu::Controller;
use emsc::setup::Vehicle;

/// The car's extra HV load over the vehicle file's 750 W, W.
const EXTRA_LOAD_W: f64 = 600.0;

fn heavier_aux() -> Vehicle {
    let v = vehicle_of(V3);
    let text = sub(
        &v.file.text,
        "aux_load_w: 750.0,",
        &format!("aux_load_w: {},", 750.0 + EXTRA_LOAD_W),
    );
    Vehicle::parse(SourceFile::new(v.file.name.clone(), text)).unwrap()
}

#[test]
fn a_missing_load_is_found_with_the_strategy_competing_and_paired() {
    let truth = truth();
    // The step `emsc gap` would choose: at 0.5 s V3's replays oscillate.
    let dt = step_for(V3);
    let target: Vec<_> = FIT
        .iter()
        .enumerate()
        .map(|(i, s)| measured_with_at(heavier_aux(), &truth, s, 41 + i as u64, dt))
        .collect();
    let base: Vec<_> = HOLDOUT
        .iter()
        .enumerate()
        .map(|(i, s)| measured_with_at(vehicle_of(V3), &truth, s, 141 + i as u64, dt))
        .collect();
    let s = setup(&marked(), dt, 50.0);
    let spec = s.vehicle.spec.clone();
    let chunk = s.compiled.chunk.clone();
    let make = move || -> Box<dyn Controller> { Box::new(emsc::vm::Vm::new(chunk.clone()).unwrap()) };
    let input = Input {
        spec: &spec,
        make: &make,
        base,
        target,
        holdout: vec![],
    };
    let r = sound(diagnose_with(&input, &Config::default(), Some(&s)).unwrap());
    let st = r.strategy.as_ref().expect("the marked V3 strategy has free values");
    for j in &st.joint {
        println!(
            "strategy + {}: gain {:.3}, score {:.3}, fitted {:?} / {:?}",
            j.effect, j.gain, j.score, j.fitted_even, j.fitted_odd
        );
    }
    println!("{}", r.to_text());
    let first_cv = r.effects.iter().find(|e| e.rank == Some(1)).map(|e| e.cv_score);
    println!(
        "strategy named: {} (first selected effect's score {first_cv:?})",
        st.named
    );
    // The load the model lacks is found, with the strategy competing.
    assert_eq!(
        r.selected.first().map(String::as_str),
        Some("aux_load"),
        "{:?}",
        r.selected
    );
    // The strategy's part is identified on either half of the blocks:
    // the CD budget and the CS aim within 5 % of the truth's.
    let moved = |name: &str| {
        st.values
            .iter()
            .find(|v| v.name == name)
            .unwrap_or_else(|| panic!("{name} not identified"))
    };
    for (name, truth) in [("e_cd_budget", TRUE_E_CD_KWH), ("soc_cs_aim", TRUE_SOC_AIM_PCT)] {
        let v = moved(name);
        for x in [v.fitted_even, v.fitted_odd] {
            assert!((x - truth).abs() <= 0.05 * truth, "{name}: {x} against {truth}");
        }
    }
    // Paired with the strategy the load is found too, in both folds, and
    // the pair removes residual (on the selection's own measure).
    let aux = st
        .joint
        .iter()
        .find(|j| j.effect == "aux_load")
        .expect("aux_load is paired");
    assert!(aux.gain > 0.0, "{aux:?}");
    // Paired, the load is the car's: the two folds' mean within 5 % of it
    // and each fold within 15 % (at seed offsets 0 / 1000 / 2000 / 3000:
    // 562 / 607, 574 / 607, 530 / 629, 553 / 630 W). Alone, the selected
    // aux_load takes 16-18 % more (695-705 W): it stands for the strategy too.
    let (even, odd) = (aux.fitted_even[0], aux.fitted_odd[0]);
    assert!(
        (0.5 * (even + odd) - EXTRA_LOAD_W).abs() <= 0.05 * EXTRA_LOAD_W,
        "{aux:?}"
    );
    for x in [even, odd] {
        assert!((x - EXTRA_LOAD_W).abs() <= 0.15 * EXTRA_LOAD_W, "{aux:?}");
    }
    let alone = r.effects.iter().find(|e| e.name == "aux_load").unwrap();
    assert!(alone.params[0].1 > 1.1 * EXTRA_LOAD_W, "{:?}", alone.params);
    // The pair removes more than either alone: the strategy is named with the load.
    assert!(st.named, "strategy score {}, pair {}", st.score, aux.score);
    assert_eq!(st.named_with.as_deref(), Some("aux_load"));
    assert!(
        r.verdict
            .starts_with("the strategy is named first, together with aux_load"),
        "{}",
        r.verdict
    );
    crate::gap_support::assert_strategy_naming_rule(&r);
}
