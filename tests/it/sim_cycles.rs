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
