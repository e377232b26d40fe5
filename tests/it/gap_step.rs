//! The model step of `emsc gap`. Without `--dt` it is the coarsest step at
//! which no run's closed-loop replay oscillates; given one that does, the
//! report lists the runs and its verdict says to distrust it. The CO2MPAS
//! demo hybrid (measured/co2mpas_hev) oscillates at 0.5 s: its strategy's
//! motor torque is the request less the engine's of the previous step, and
//! at that step the correction lands a step late against the driver's
//! gain (docs/physics.md, "Checks of a run").
use crate::gap_support::root;
use emsc::sim::checks::MAX_REQUEST_ALTERNATION;
use std::process::Command;

fn gap(dt: Option<&str>) -> (serde_json::Value, String) {
    let data = root().join("measured/co2mpas_hev/hev_p0p2_gasoline_WLTP-H.csv.gz");
    let mut c = Command::new(env!("CARGO_BIN_EXE_emsc"));
    c.args(["gap", "--vehicle"])
        .arg(root().join("vehicles/co2mpas_hev.ron"))
        .arg("--columns")
        .arg(root().join("measured/co2mpas_hev.ron"))
        .arg("--base")
        .arg(format!("{}@1022:", data.display()))
        .arg("--target")
        .arg(&data)
        // One cheap effect: this is about the step, not the selection.
        .args(["--effects", "aux_load", "--format", "json"]);
    if let Some(dt) = dt {
        c.args(["--dt", dt]);
    }
    let out = c.output().unwrap();
    let (stdout, stderr) = (
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    );
    assert!(out.status.success(), "{stderr}\n{stdout}");
    (serde_json::from_str(&stdout).unwrap(), stderr)
}

#[test]
fn without_a_step_gap_refines_it_until_the_closed_loop_is_sound() {
    // At the step the strategy's timers allow, both runs oscillate.
    let (coarse, _) = gap(Some("0.5"));
    assert_eq!(coarse["dt_s"], 0.5);
    let osc = coarse["oscillating_runs"].as_array().unwrap();
    assert_eq!(osc.len(), 2, "{osc:?}");
    for o in osc {
        assert!(
            o["request_alternation_share"].as_f64().unwrap() > MAX_REQUEST_ALTERNATION,
            "{o}"
        );
        assert_eq!(o["dt_s"], 0.5);
    }
    let verdict = coarse["verdict"].as_str().unwrap();
    assert!(verdict.starts_with("caution: the closed loop oscillates"), "{verdict}");

    // Without --dt the step goes down to the first sound one, and says why.
    let (chosen, stderr) = gap(None);
    assert!(
        stderr.contains("at 0.5 s the closed loop oscillates on 2 of the runs"),
        "{stderr}"
    );
    assert!(stderr.contains("so the model steps at 0.2 s"), "{stderr}");
    assert_eq!(chosen["dt_s"], 0.2);
    assert!(chosen["oscillating_runs"].as_array().unwrap().is_empty());
    assert!(!chosen["verdict"].as_str().unwrap().starts_with("caution"));
}
