//! The Prius c road log (`measured/prius_c/`, `measured/prius_c_derate/`):
//! in segments 4–7 a failing
//! battery block made the battery ECU cut its limits from about +14/−17 kW
//! to +1.5/−2.5 kW (Wout/Win), and the engine ran all the time. `emsc gap`
//! on the power-split model, calibrated on the normal segments 1–3, names
//! `battery_power_limit` first for the derated segments, and does not name it
//! for a normal segment. Its limits are printed beside the logged ones; they
//! are not asserted (docs/gap.md, "battery_power_limit on the Prius c": the
//! replica's strategy in limp mode is not the car's, and that, not the limit,
//! decides how much of the limit the model uses).
use crate::gap_support::*;
use emsc::gap::import::{self, Run};
use emsc::gap::{diagnose, Config, Input};

const STEM: &str = "prius_c_split";

fn segments(which: &[u32]) -> Vec<Run> {
    let m = map("prius_c");
    which
        .iter()
        .map(|s| {
            let dir = if *s <= 3 { "prius_c" } else { "prius_c_derate" };
            import::import(&root().join(format!("measured/{dir}/segment{s}.csv.gz")), &m, DT).unwrap()
        })
        .collect()
}

fn gap(base: &[u32], target: &[u32]) -> emsc::gap::report::Report {
    let spec = spec(STEM);
    let make = factory(STEM, &spec);
    let input = Input {
        spec: &spec,
        make: &make,
        base: segments(base),
        target: segments(target),
        holdout: vec![],
    };
    sound(diagnose(&input, &Config::default()).unwrap())
}

#[test]
fn the_derated_segments_name_the_battery_power_limit_first() {
    let r = gap(&[1, 2, 3], &[4, 5, 6, 7]);
    println!("{}", r.to_text());
    assert_eq!(
        r.selected.first().map(String::as_str),
        Some("battery_power_limit"),
        "{:?}",
        r.selected
    );
    let e = r.effects.iter().find(|e| e.name == "battery_power_limit").unwrap();
    for v in e.per_run.iter().filter(|v| v.set == "target") {
        let win = v.more.first().map(|m| m.1).unwrap_or(f64::NAN);
        println!(
            "{}: Wout {:.2} kW (logged 1.5), Win {:.2} kW (logged 2.5)",
            v.run, v.value, win
        );
        // Whatever it estimates, a limit is within the pack's bounds.
        assert!(v.value > 0.0 && v.value <= 14.0 + 1e-9, "{v:?}");
        assert!(win > 0.0 && win <= 20.16 + 1e-9, "{v:?}");
    }
    // The derate's effect closes much of the battery-power residual
    // (held-out gain of the selection) and the closed-loop gap shrinks.
    assert!(e.cv_gain > 0.3, "gain {}", e.cv_gain);
    assert!(r.gap.target.after.energy_rel_error_mean_abs < 0.5 * r.gap.target.before.energy_rel_error_mean_abs);
}

#[test]
fn a_normal_segment_does_not_name_it() {
    let r = gap(&[1, 2], &[3]);
    assert!(
        !r.selected.iter().any(|s| s == "battery_power_limit"),
        "{:?}",
        r.selected
    );
}
