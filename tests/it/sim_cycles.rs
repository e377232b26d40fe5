//! Acceptance: every reference vehicle follows NEDC and WLTC 3b (max speed
//! error ≤ 2 km/h) and the energy audit closes (≤ 0.5 %) on every vehicle × cycle.

use crate::common;
#[test]
fn cycle_following_and_audit() {
    let mut failures = Vec::new();
    for stem in common::ALL {
        for cyc in ["nedc", "wltc3b"] {
            let r = common::run(stem, cyc, 0.1);
            let s = &r.summary;
            println!(
                "{stem:>14} {cyc:>6}: max err {:5.2} km/h  dist {:.3}/{:.3} km  fuel {:7.1} g  CO2 {:6.1} g/km  elec {:6.2} kWh/100km  SOC {:5.1}→{:5.1} %  starts {:3}  audit residual {:.2e}",
                s.max_speed_error_kmh, s.distance_km, s.target_distance_km, s.fuel_g, s.co2_g_per_km,
                s.elec_kwh_per_100km, s.soc_start_pct, s.soc_end_pct, s.engine_starts, s.energy_audit.residual_rel
            );
            if s.max_speed_error_kmh > 2.0 {
                failures.push(format!(
                    "{stem} {cyc}: max speed error {:.2} km/h",
                    s.max_speed_error_kmh
                ));
            }
            if s.energy_audit.residual_rel > 0.005 {
                failures.push(format!(
                    "{stem} {cyc}: audit residual {:.3e}\n{}",
                    s.energy_audit.residual_rel,
                    s.to_text()
                ));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// A run's checks pass on a sound run and catch each way a summary can lie.
#[test]
fn a_run_checks_its_audit_its_following_and_its_numbers() {
    let r = common::run("v3_p2_phev", "wltc3b", 0.1);
    let c = r.summary.checks();
    assert!(c.all_pass(), "{:?}", c.findings);
    let mut s = r.summary.clone();
    s.energy_audit.residual_rel = 0.02;
    let c = s.checks();
    assert!(
        !c.audit_closes && c.followed && c.findings.len() == 1,
        "{:?}",
        c.findings
    );
    let mut s = r.summary.clone();
    s.distance_km *= 0.9;
    assert!(!s.checks().followed);
    let mut s = r.summary.clone();
    s.max_speed_error_kmh = 9.0;
    assert!(!s.checks().followed);
    let mut s = r.summary.clone();
    s.phases[2].co2_g_per_km = f64::NAN;
    assert_eq!(s.checks().non_finite, ["phases[2].co2_g_per_km"]);
}

/// The run report draws each of its plots (a failed plot says so on the page).
#[test]
fn the_run_report_draws_every_plot() {
    let r = common::run("v2_p0p2_phev", "wltc3b", 0.5);
    let page = emsc::run_report::page(&r.summary, &r.trace);
    assert_eq!(
        page.matches("<svg").count(),
        6,
        "speed, SOC, torque, modes, fuel, battery"
    );
    assert!(!page.contains("plot failed"));
    for h in ["Speed", "State of charge", "Torque split", "Modes", "Cumulative fuel"] {
        assert!(page.contains(h), "{h}");
    }
}

/// The WLTP OVC report: one bar per reported CD cycle in each of its four
/// bar charts, the CD test's traces cut at its last reported cycle, the CS
/// test's traces, and the report's text.
#[test]
fn the_ovc_report_draws_its_cycles_and_both_tests() {
    let (v, src) = common::vehicles::vehicle_and_strategy("v3_p2_phev");
    let opts = emsc::setup::SetupOptions {
        dt_s: 0.5,
        plant: Default::default(),
        overrides: Default::default(),
    };
    let setup = emsc::setup::load(v, src, &opts).unwrap();
    let plant = setup.plant.clone().with_initial_soc(1.0);
    let cycle = emsc::cycle::bundled("wltc3b").unwrap();
    let run = emsc::sim::wltp::ovc_procedure_traced(&plant, &cycle, &mut setup.controller(), 0.5, None, 12).unwrap();
    let r = &run.report;
    assert!(r.break_off_reached && r.cd_test.len() < 12, "{}", r.to_text());
    // Cut at the end of the last reported cycle (1800 s each, 0.5 s steps).
    assert_eq!(run.cd_rows, r.cd_test.len() * 3600 + 1);
    let page = emsc::run_report::ovc_page(&run);
    assert!(!page.contains("plot failed"));
    assert_eq!(
        page.matches("<svg").count(),
        4 + 2 * 5,
        "4 bar charts, 5 charts per test"
    );
    // Each bar chart has a bar per reported cycle (plotters draws a bar as a <rect>).
    let bars = page.split("<h1>The charge-depleting test").next().unwrap();
    let charts: Vec<&str> = bars.split("<svg").skip(1).collect();
    assert_eq!(charts.len(), 4);
    for c in &charts {
        let filled = c.matches("<rect").count();
        assert!(
            filled >= r.cd_test.len(),
            "{filled} rects for {} cycles",
            r.cd_test.len()
        );
    }
    assert!(page.contains(&format!("{:.1} g/km", r.weighted_co2_g_per_km)));
    assert!(page.contains("The charge-sustaining test"));
}

/// A coarse step makes the V3 strategy's one-step feedback (its motor
/// torque is the request less the engine's of the previous step) fight the
/// driver's speed loop: the request flips sign every step and the SOC
/// drains (13 → 7.9 % at 0.5 s against 13 → 13.9 % at 0.1 s). The run says
/// so; at the default step it does not, nor does a conventional car at 1 s.
#[test]
fn a_speed_loop_oscillating_at_a_coarse_step_is_a_finding() {
    use crate::common::vehicles::{run_vm, RunOpts};
    let wltc = emsc::cycle::bundled("wltc3b").unwrap();
    let at = |stem: &str, dt: f64| {
        run_vm(
            stem,
            None,
            &wltc,
            &RunOpts {
                soc0: Some(0.13),
                dt,
                ..Default::default()
            },
        )
        .summary
    };
    let (fine, coarse) = (at("v3_p2_phev", 0.1), at("v3_p2_phev", 0.5));
    println!(
        "V3 WLTC: alternating requests {:.2} % at 0.1 s (SOC → {:.1} %), {:.1} % at 0.5 s (SOC → {:.1} %)",
        100.0 * fine.request_alternation_share,
        fine.soc_end_pct,
        100.0 * coarse.request_alternation_share,
        coarse.soc_end_pct
    );
    assert!(fine.checks().all_pass(), "{:?}", fine.checks().findings);
    let c = coarse.checks();
    assert!(
        c.findings
            .iter()
            .any(|f| f.contains("oscillates at this step of 0.5 s")),
        "{:?}",
        c.findings
    );
    let conv = at("conv_gasoline", 1.0);
    assert!(
        conv.request_alternation_share < 0.02,
        "{}",
        conv.request_alternation_share
    );
}
