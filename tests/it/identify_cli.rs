//! `emsc identify` as a user runs it: the binary on the bundled Prius c log,
//! with the identified strategy written, an HTML report and JSON on stdout;
//! and a column map without engine speed, refused with the channel named.
use crate::gap_support::root;
use std::process::Command;

fn tmp(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("emsc-identify-cli-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn identify_writes_the_strategy_the_report_and_json() {
    let dir = tmp("ok");
    let out = Command::new(env!("CARGO_BIN_EXE_emsc"))
        .current_dir(root())
        .args([
            "identify",
            "--strategy",
            "strategies/prius_c.ems",
            "--vehicle",
            "vehicles/prius_c.ron",
            "--columns",
            "measured/prius_c.ron",
            "--runs",
            "measured/prius_c/",
            "--held-out-windows",
            "179:",
            "--format",
            "json",
        ])
        .arg("--emit")
        .arg(dir.join("identified.ems"))
        .arg("--report")
        .arg(dir.join("report"))
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    crate::schema::assert_valid("identify.schema.json", &j);
    let held = j["held_windows_identified"]["engine_on_agreement"].as_f64().unwrap();
    let tree = j["baseline"]["held_windows"].as_f64().unwrap();
    assert!(held > tree, "held-out agreement {held} against the tree's {tree}");
    assert_eq!(j["values"].as_array().unwrap().len(), 8);
    // The written strategy checks clean for the vehicle and says what it was fitted on.
    let ems = std::fs::read_to_string(dir.join("identified.ems")).unwrap();
    assert!(ems.starts_with("// emsc identify: fitted on segment1, segment2, segment3"));
    let check = Command::new(env!("CARGO_BIN_EXE_emsc"))
        .current_dir(root())
        .args(["check", "--vehicle", "vehicles/prius_c.ron"])
        .arg(dir.join("identified.ems"))
        .output()
        .unwrap();
    assert!(check.status.success(), "{}", String::from_utf8_lossy(&check.stderr));
    let html = std::fs::read_to_string(dir.join("report/index.html")).unwrap();
    assert!(html.matches("<svg").count() >= 4 && !html.contains("plot failed"));
}

#[test]
fn identify_names_the_missing_channel() {
    let dir = tmp("bad");
    let map = std::fs::read_to_string(root().join("measured/prius_c.ron")).unwrap();
    let without: String = map
        .lines()
        .filter(|l| !l.contains("engine_speed"))
        .collect::<Vec<_>>()
        .join("\n");
    std::fs::write(dir.join("map.ron"), without).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_emsc"))
        .current_dir(root())
        .args([
            "identify",
            "--strategy",
            "strategies/prius_c.ems",
            "--vehicle",
            "vehicles/prius_c.ron",
            "--columns",
        ])
        .arg(dir.join("map.ron"))
        .args(["--runs", "measured/prius_c/"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("engine_speed") && err.contains("engine runs"), "{err}");
}
