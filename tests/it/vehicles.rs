//! The bundled vehicle files: they parse, validate, and their generated map
//! blocks match `emsc::vehicle::generate` (set `EMSC_BLESS=1` to rewrite them).

use emsc::vehicle::generate::{reference, splice};

const VEHICLES: [&str; 8] = [
    "v1_p0_mhev",
    "v2_p0p2_phev",
    "v3_p2_phev",
    "bev_compact",
    "conv_gasoline",
    "anl_camry",
    "co2mpas_hev",
    "prius_c",
];

fn path(stem: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("vehicles")
        .join(format!("{stem}.ron"))
}

#[test]
fn generated_blocks_are_up_to_date() {
    let bless = std::env::var("EMSC_BLESS").is_ok_and(|v| v == "1");
    for stem in VEHICLES {
        let p = path(stem);
        let src = std::fs::read_to_string(&p).unwrap();
        let blocks = reference::blocks(stem).unwrap();
        let want = splice(&src, &blocks).unwrap_or_else(|e| panic!("{stem}: {e}"));
        if bless {
            if want != src {
                std::fs::write(&p, &want).unwrap();
            }
        } else {
            assert!(
                want == src,
                "{stem}.ron: generated maps are stale; run `EMSC_BLESS=1 cargo test --test vehicles`"
            );
        }
    }
}

#[test]
fn bundled_vehicles_parse_and_validate() {
    for stem in VEHICLES {
        let p = path(stem);
        let src = std::fs::read_to_string(&p).unwrap();
        let name = format!("vehicles/{stem}.ron");
        match emsc::vehicle::parse(&name, &src) {
            Ok(v) => assert_eq!(v.name, stem),
            Err(e) => {
                let mut s = String::new();
                miette::GraphicalReportHandler::new_themed(miette::GraphicalTheme::unicode_nocolor())
                    .with_width(100)
                    .render_report(&mut s, &e)
                    .unwrap();
                panic!("{s}");
            }
        }
    }
}

#[test]
fn strategies_are_named_relative_to_the_file() {
    for stem in VEHICLES {
        let src = std::fs::read_to_string(path(stem)).unwrap();
        let v = emsc::vehicle::parse(stem, &src).unwrap();
        assert_eq!(v.strategy, format!("../strategies/{stem}.ems"));
    }
}

fn v1_src() -> String {
    std::fs::read_to_string(path("v1_p0_mhev")).unwrap()
}

fn render(e: &emsc::vehicle::LoadError) -> String {
    let mut s = String::new();
    miette::GraphicalReportHandler::new_themed(miette::GraphicalTheme::unicode_nocolor())
        .with_width(80)
        .render_report(&mut s, e)
        .unwrap();
    s
}

/// Parse a modified V1 file; the error must name the file, a line:column and the field.
fn rejects(src: &str, field: &str, words: &str) -> String {
    let e = emsc::vehicle::parse("vehicles/bad.ron", src).expect_err("must be rejected");
    let msg = e.to_string();
    let shown = render(&e);
    assert!(msg.starts_with("vehicles/bad.ron:"), "{msg}");
    let loc = msg.trim_start_matches("vehicles/bad.ron:");
    let mut it = loc.splitn(3, ':');
    let line: usize = it.next().unwrap().parse().unwrap_or_else(|_| panic!("line in {msg}"));
    let col: usize = it.next().unwrap().parse().unwrap_or_else(|_| panic!("column in {msg}"));
    assert!(line > 0 && col > 0);
    assert!(
        e.fields().iter().any(|f| f == field),
        "fields {:?} should contain {field}: {msg}",
        e.fields()
    );
    assert!(msg.contains(words) || shown.contains(words), "{shown}");
    shown
}

#[test]
fn missing_field_is_named() {
    let src = v1_src().replace("        wheel_radius_m: 0.33,\n", "");
    let s = rejects(&src, "body.wheel_radius_m", "missing field `wheel_radius_m`");
    assert!(s.contains("body"), "{s}");
}

#[test]
fn unknown_field_is_named() {
    let src = v1_src().replace(
        "        wheel_radius_m: 0.33,\n",
        "        wheel_radius_m: 0.33,\n        wheel_colour: 3.0,\n",
    );
    let s = rejects(&src, "body.wheel_colour", "unknown field `wheel_colour`");
    assert!(s.contains("expected one of"), "{s}");
}

#[test]
fn negative_mass_is_rejected() {
    let src = v1_src().replace("curb_mass_kg: 1615.0", "curb_mass_kg: -1615.0");
    rejects(&src, "body.curb_mass_kg", "must be > 0");
}

#[test]
fn non_monotonic_axis_is_rejected() {
    let src = v1_src().replace("pedal: [0.0, 0.5, 1.0]", "pedal: [0.0, 0.7, 0.5]");
    rejects(&src, "transmission.shift_rule.pedal[2]", "strictly increasing");
}

#[test]
fn table_shape_mismatch_is_rejected() {
    let src = v1_src().replace("share: [[0.9, 0.9], [0.85, 0.85]", "share: [[0.9, 0.9], [0.85]");
    rejects(&src, "brakes.regen_share.share[1]", "table shape mismatch");
}

#[test]
fn efficiency_above_one_is_rejected() {
    let src = v1_src().replace("final_drive_efficiency: 0.98", "final_drive_efficiency: 1.02");
    rejects(
        &src,
        "transmission.final_drive_efficiency",
        "efficiency must be > 0 and <= 1",
    );
}

#[test]
fn wrong_type_and_bad_enum_point_at_the_field() {
    let src = v1_src().replace("drive: fwd", "drive: sideways");
    rejects(&src, "body.drive", "sideways");
    let src = v1_src().replace("curb_mass_kg: 1615.0", "curb_mass_kg: \"heavy\"");
    rejects(&src, "body.curb_mass_kg", "");
}

#[test]
fn inconsistent_limits_are_rejected() {
    let src = v1_src().replace("discharge_cont_a: 120.0", "discharge_cont_a: 300.0");
    rejects(&src, "battery.current_limits.discharge_cont_a", "limits inconsistent");
}

#[test]
fn rendered_error_snapshot() {
    let src = v1_src().replace("curb_mass_kg: 1615.0", "curb_mass_kg: -1615.0");
    let e = emsc::vehicle::parse("vehicles/bad.ron", &src).unwrap_err();
    insta::assert_snapshot!("negative_mass", render(&e));
}
