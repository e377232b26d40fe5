//! The series range extender with its `.ems` strategy
//! (`strategies/series_rex.ems`): the engine never drives the wheels, the
//! genset runs at the speed the strategy asks (held by its generator, within
//! the engine's free speed rate), every watt of the engine goes through the
//! generator, and the SOC is sustained on an NEDC from the start threshold.
//! Each check is shown to reject a strategy that gets it wrong.

use crate::common::vehicles::{mutant, passes_and_rejects, run_vm, RunOpts};
use emsc::diag::SourceFile;
use emsc::sim::trace::col;
use emsc::sim::RoadLoadSet;

const STEM: &str = "series_rex";

fn nedc_from_7_pct(s: Option<&SourceFile>) -> emsc::sim::SimResult {
    run_vm(
        STEM,
        s,
        &emsc::cycle::bundled("nedc").unwrap(),
        &RunOpts {
            soc0: Some(0.07),
            road_load: RoadLoadSet::Nedc,
            ..Default::default()
        },
    )
}

/// The genset's physics on the run the strategy makes: decoupled, at a speed
/// the free speed rate reaches, and its shaft power is the generator's.
#[test]
fn the_genset_is_decoupled_and_its_generator_takes_all_its_power() {
    let r = nedc_from_7_pct(None);
    let t = &r.trace;
    let (on, n_e, t_e, n_g, t_g, clutch, crank) = (
        t.column(col::ENGINE_ON),
        t.column(col::ENGINE_SPEED_RPM),
        t.column(col::ENGINE_TORQUE_NM),
        t.column(col::P0_SPEED_RPM),
        t.column(col::P0_TORQUE_NM),
        t.column(col::CLUTCH_CLOSED),
        t.column(col::ENGINE_CRANKING),
    );
    let running: Vec<usize> = (1..on.len()).filter(|&k| on[k] > 0.5 && on[k - 1] > 0.5).collect();
    println!("{} steps with the genset running", running.len());
    assert!(running.len() > 1000, "the genset hardly ran");
    assert!(clutch.iter().all(|c| *c < 0.5), "a series powertrain closed a clutch");
    let mut worst = 0.0f64;
    for &k in &running {
        // 1500 rpm/s at 0.1 s: at most 150 rpm a step.
        assert!(
            (n_e[k] - n_e[k - 1]).abs() <= 150.0 + 1e-6 || crank[k - 1] > 0.5,
            "step {k}: the engine jumped from {} to {} rpm",
            n_e[k - 1],
            n_e[k]
        );
        assert!((n_g[k] - n_e[k]).abs() < 1e-9, "the generator is on the crank (1:1)");
        let p_e = t_e[k] * n_e[k];
        let p_g = -t_g[k] * n_g[k];
        worst = worst.max((p_e - p_g).abs() / p_e.abs().max(1.0));
    }
    println!("largest relative mismatch of engine and generator shaft power: {worst:.1e}");
    assert!(worst < 1e-9);
    let speeds: Vec<f64> = running.iter().map(|&k| n_e[k]).collect();
    let (lo, hi) = speeds
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), x| (a.min(*x), b.max(*x)));
    println!("genset speed {lo:.0} .. {hi:.0} rpm");
    assert!(
        lo >= 1300.0 - 1e-6 && hi <= 4800.0 + 1e-6,
        "off the operating line: {lo:.0} .. {hi:.0} rpm"
    );
    assert!(hi > 2100.0, "the genset never left its lowest point");
    assert!(r.summary.energy_audit.residual_rel < 1e-4);
}

#[test]
fn the_range_extender_sustains_the_soc_from_its_start_threshold() {
    let check = |s: Option<&SourceFile>| -> Result<String, String> {
        let r = nedc_from_7_pct(s);
        let soc = r.trace.column(col::SOC_PCT);
        let (lo, hi) = soc
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), x| (a.min(*x), b.max(*x)));
        let sm = &r.summary;
        let seen = format!(
            "NEDC from 7 %: SOC {lo:.2} .. {hi:.2} %, end {:.2} %, {} starts, CO2 {:.1} g/km",
            sm.soc_end_pct, sm.engine_starts, sm.co2_g_per_km
        );
        if (sm.soc_end_pct - 7.0).abs() > 1.5 || lo < 5.0 || hi > 11.0 {
            return Err(format!("the SOC is not sustained: {seen}"));
        }
        Ok(seen)
    };
    passes_and_rejects(
        check,
        &[
            (
                "the genset never starts",
                mutant(STEM, "param soc_on    : %  = 6.5 %;", "param soc_on    : %  = 0 %;"),
            ),
            (
                "no speed request: the engine idles",
                mutant(STEM, "    eng_spd = n_target;", "    eng_spd = 0 rpm;"),
            ),
        ],
    );
}

/// Above the start threshold the car is a BEV: no fuel on a charged battery.
#[test]
fn electric_above_the_start_threshold() {
    let r = run_vm(
        STEM,
        None,
        &emsc::cycle::bundled("wltc3b").unwrap(),
        &RunOpts {
            soc0: Some(0.9),
            ..Default::default()
        },
    );
    println!(
        "WLTC from 90 %: SOC {:.1} → {:.1} %, fuel {:.1} g",
        r.summary.soc_start_pct, r.summary.soc_end_pct, r.summary.fuel_g
    );
    assert_eq!(r.summary.engine_starts, 0);
    assert_eq!(r.summary.fuel_g, 0.0);
    assert!(r.summary.soc_end_pct < r.summary.soc_start_pct - 5.0);
}
