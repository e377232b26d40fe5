//! The bundled vehicle files: they parse, validate, and their generated map
//! blocks match their `generate` sections (set `EMSC_BLESS=1` to rewrite them,
//! as `emsc vehicle maps` does).

use emsc::vehicle::maps::regenerate;

const VEHICLES: [&str; 11] = [
    "v1_p0_mhev",
    "v2_p0p2_phev",
    "v3_p2_phev",
    "bev_compact",
    "conv_gasoline",
    "anl_camry",
    "co2mpas_hev",
    "prius_c",
    "p2p4_phev",
    "series_rex",
    "prius_c_split",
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
        let want = regenerate(stem, &src).unwrap_or_else(|e| panic!("{stem}: {e}")).text;
        if bless {
            if want != src {
                std::fs::write(&p, &want).unwrap();
            }
        } else {
            assert!(
                want == src,
                "{stem}.ron: generated maps are stale; run `emsc vehicle maps vehicles/{stem}.ron`"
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
fn negative_gearbox_spin_loss_is_rejected() {
    let src = v1_src().replace(
        "final_drive_efficiency: 0.98",
        "final_drive_efficiency: 0.98,\n        spin_loss: (torque_nm: -2.0, per_1000rpm_nm: 1.1)",
    );
    rejects(
        &src,
        "transmission.spin_loss.torque_nm",
        "must be within [0, 50], is -2",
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

#[test]
fn rated_figures_out_of_range_are_located_in_the_full_parse() {
    let src = v1_src().replace("rated_power_kw: 81.0", "rated_power_kw: 181.0");
    rejects(&src, "generate.engine.rated_power_kw", "more than `max_torque_nm`");
}

/// The whole way a user writes a vehicle without cargo: rated figures and
/// empty marked blocks → `emsc vehicle maps` → `emsc vehicle check`.
#[test]
fn a_vehicle_with_empty_blocks_is_completed_by_emsc_vehicle_maps() {
    use std::process::Command;
    let original = std::fs::read_to_string(path("v3_p2_phev")).unwrap();
    // Empty every generated block, as a user writes a new file.
    let mut emptied = String::new();
    let mut inside = false;
    for l in original.lines() {
        if l.trim_start().starts_with("// END GENERATED") {
            inside = false;
        }
        if !inside {
            emptied.push_str(l);
            emptied.push('\n');
        }
        if l.trim_start().starts_with("// BEGIN GENERATED") {
            inside = true;
        }
    }
    assert!(emptied.len() < original.len() / 2);
    let dir = std::env::temp_dir().join(format!("emsc-vehicle-maps-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("mine.ron");
    std::fs::write(&file, &emptied).unwrap();
    let strategy = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("strategies/v3_p2_phev.ems");
    let emsc = |args: &[&std::ffi::OsStr]| Command::new(env!("CARGO_BIN_EXE_emsc")).args(args).output().unwrap();
    let check = |f: &std::path::Path| {
        emsc(&[
            "vehicle".as_ref(),
            "check".as_ref(),
            f.as_os_str(),
            "--strategy".as_ref(),
            strategy.as_os_str(),
        ])
    };

    // Without its maps the file is incomplete, and the check says which field.
    let out = check(&file);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("`engine.full_load`: missing"), "{err}");

    let out = emsc(&[
        "vehicle".as_ref(),
        "maps".as_ref(),
        "--check".as_ref(),
        file.as_os_str(),
    ]);
    assert_eq!(out.status.code(), Some(1), "{}", String::from_utf8_lossy(&out.stderr));
    let out = emsc(&["vehicle".as_ref(), "maps".as_ref(), file.as_os_str()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    // The same figures give back the bundled file byte for byte.
    assert!(std::fs::read_to_string(&file).unwrap() == original);

    let out = check(&file);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("p2: 90 kW, 440 N·m"), "{text}");

    // A figure the generator cannot honour is refused at its line, and the file is left alone.
    let bad = original.replace("rated_power_kw: 143.0", "rated_power_kw: 243.0");
    std::fs::write(&file, &bad).unwrap();
    let out = emsc(&["vehicle".as_ref(), "maps".as_ref(), file.as_os_str()]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("generate.engine.rated_power_kw"), "{err}");
    assert!(err.contains("mine.ron:"), "{err}");
    assert!(std::fs::read_to_string(&file).unwrap() == bad);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn figures_no_road_vehicle_has_are_refused_and_unusual_ones_warned() {
    let src = v1_src().replace("final_drive_ratio: 3.9", "final_drive_ratio: 1e300");
    rejects(
        &src,
        "transmission.final_drive_ratio",
        "outside what a road vehicle has",
    );
    let src = v1_src().replace("cell_capacity_ah: 0.156", "cell_capacity_ah: 1e300");
    rejects(&src, "battery.cell_capacity_ah", "outside what a road vehicle has");
    let src = v1_src().replace("f0_n: 115.1", "f0_n: 1151.0");
    let spec = emsc::vehicle::parse("vehicles/odd.ron", &src).expect("unusual is not wrong");
    let w = emsc::vehicle::load::warnings("vehicles/odd.ron", &src, &spec);
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(
        w[0].contains("`road_load.nedc.f0_n`: 1151 N is unusual") && w[0].starts_with("vehicles/odd.ron:"),
        "{w:?}"
    );
    // The bundled vehicles are all usual.
    for stem in VEHICLES {
        let src = std::fs::read_to_string(path(stem)).unwrap();
        let spec = emsc::vehicle::parse(stem, &src).unwrap();
        assert!(emsc::vehicle::load::warnings(stem, &src, &spec).is_empty(), "{stem}");
    }
}

/// A vehicle file that quotes what emsc prints for it (`// … SOC start → end
/// A → B %`, after the command it names) quotes it right: the comments
/// agree with the tool.
#[test]
fn figures_quoted_in_vehicle_comments_are_what_emsc_prints() {
    let mut checked = 0;
    for stem in crate::common::ALL {
        let text = std::fs::read_to_string(path(stem)).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        for (i, l) in lines.iter().enumerate() {
            let Some(q) = l.split("SOC start → end").nth(1) else {
                continue;
            };
            // The command is quoted on the lines before: `emsc run … --cycle X`.
            let cmd = lines[..i]
                .iter()
                .rev()
                .take(3)
                .find_map(|l| l.split("--cycle ").nth(1))
                .unwrap_or_else(|| panic!("{stem}:{}: a quoted figure without its command", i + 1));
            let cycle = cmd.split(|c: char| c == '`' || c.is_whitespace()).next().unwrap();
            let nums: Vec<f64> = q
                .split(|c: char| !(c.is_ascii_digit() || c == '.'))
                .filter_map(|t| t.trim_end_matches('.').parse().ok())
                .collect();
            let out = std::process::Command::new(env!("CARGO_BIN_EXE_emsc"))
                .arg("run")
                .arg(path(stem))
                .args(["--cycle", cycle, "--format", "json"])
                .output()
                .unwrap();
            let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
            let (a, b) = (j["soc_start_pct"].as_f64().unwrap(), j["soc_end_pct"].as_f64().unwrap());
            assert!(
                (nums[0] - a).abs() < 0.051 && (nums[1] - b).abs() < 0.051,
                "{stem}:{}: the comment quotes {:?}, emsc prints {a:.1} → {b:.1} %",
                i + 1,
                &nums[..2]
            );
            checked += 1;
        }
    }
    assert!(checked >= 1);
}

fn bundled_src(stem: &str) -> String {
    std::fs::read_to_string(path(stem)).unwrap()
}

/// The composition's checks point at the seat or section at fault: a part on
/// a seat it cannot sit on, a part placed twice, a part without its section
/// and a section without a seat, an engine that drives nothing, a coupling
/// with nothing to couple, an `architecture` beside the topology that names
/// another one, and no composition at all.
#[test]
fn composition_errors_point_at_the_seat() {
    let v3 = bundled_src("v3_p2_phev");
    let seat = "topology: (crank: [engine], engine_to_gearbox: clutch, gearbox_input: [p2]),";
    assert!(v3.contains(seat));
    let with = |t: &str| v3.replace(seat, t);
    rejects(
        &with("topology: (crank: [engine, p2], engine_to_gearbox: clutch),"),
        "topology.crank[1]",
        "`p2` is on the gearbox input",
    );
    rejects(
        &with("topology: (crank: [engine], engine_to_gearbox: clutch, gearbox_input: [p2, p2]),"),
        "topology.gearbox_input[1]",
        "already placed at `topology.gearbox_input[0]`",
    );
    rejects(
        &with("topology: (crank: [engine], engine_to_gearbox: clutch, gearbox_input: [p2], other_axle: [p4]),"),
        "topology.other_axle[0]",
        "has no `p4` section",
    );
    rejects(
        &with("topology: (crank: [engine], engine_to_gearbox: clutch),"),
        "p2",
        "not in the powertrain",
    );
    rejects(
        &with("topology: (crank: [engine], engine_to_gearbox: none, gearbox_input: [p2]),"),
        "topology.crank",
        "drives nothing",
    );
    rejects(
        &with("topology: (crank: [engine], engine_to_gearbox: motor, gearbox_input: [p2]),"),
        "topology.engine_to_gearbox",
        "clutch",
    );
    rejects(
        &with(&format!("{seat}\n    architecture: p0p2,")),
        "architecture",
        "which is `p2`",
    );
    rejects(
        &with("topology: (crank: [engine], engine_to_gearbox: clutch, gearbox_output: [p2]),"),
        "topology.gearbox_output[0]",
        "`p2` is on the gearbox input",
    );
    rejects(
        &with("topology: (crank: [engine], engine_to_gearbox: clutch, gearbox_input: [p2], gearbox_output: [p3]),"),
        "topology.gearbox_output[0]",
        "has no `p3` section",
    );
    rejects(&with(""), "topology", "missing");
    // A P3 behind a fixed reduction is a P2 by another name.
    let mut bev_p3 = crate::common::spec("bev_compact");
    bev_p3.p3 = crate::common::spec("p2p4_phev").p4;
    bev_p3.topology.as_mut().unwrap().gearbox_output = vec![emsc::vehicle::topology::PartSpec::P3];
    let issues = emsc::vehicle::validate::validate(&bev_p3);
    assert!(
        issues
            .iter()
            .any(|i| i.path == "topology.gearbox_output" && i.message.contains("behind a shifting gearbox")),
        "{issues:?}"
    );
    let bev = bundled_src("bev_compact");
    rejects(
        &bev.replace("engine_to_gearbox: none", "engine_to_gearbox: clutch"),
        "topology.engine_to_gearbox",
        "no `engine` on the crank",
    );
    rejects(
        &bev.replace(
            "topology: (engine_to_gearbox: none, gearbox_input: [p2]),",
            "topology: (engine_to_gearbox: none),",
        ),
        "topology.gearbox_input",
        "nothing drives the gearbox's axle",
    );
}

/// `architecture` alone is a shorthand for the topology it names: the same
/// plant, the same run to the bit.
#[test]
fn an_architecture_name_is_its_topology() {
    use emsc::sim::{simulate, Plant, PlantOptions, SimOptions};
    for stem in ["v3_p2_phev", "prius_c_split", "series_rex", "bev_compact", "v1_p0_mhev"] {
        let src = bundled_src(stem);
        let line = src.lines().find(|l| l.trim_start().starts_with("topology:")).unwrap();
        let spec = emsc::vehicle::parse("a.ron", &src).unwrap();
        let short = src.replace(line, &format!("    architecture: {},", spec.architecture()));
        let spec2 = emsc::vehicle::parse("b.ron", &short).unwrap();
        assert_eq!(spec.topology(), spec2.topology(), "{stem}");
        let c = emsc::cycle::bundled("nedc").unwrap().resample(1.0).unwrap();
        let run = |s: &emsc::vehicle::VehicleSpec| {
            let p = Plant::from_spec(s, &PlantOptions::default()).unwrap();
            let mut ctrl = crate::common::test_controller::TestController::for_plant(&p);
            simulate(&p, &c, &mut ctrl, &SimOptions::default()).summary
        };
        let (a, b) = (run(&spec), run(&spec2));
        assert_eq!(a.fuel_g.to_bits(), b.fuel_g.to_bits(), "{stem}");
        assert_eq!(a.soc_end_pct.to_bits(), b.soc_end_pct.to_bits(), "{stem}");
    }
}

/// The new topologies' own checks point at the field: a gear set that is no
/// gear set, a power split without one, a MG1 off the sun, an e-axle on an
/// AWD car, an e-axle reduction that loses more than it has.
#[test]
fn topology_errors_point_at_the_field() {
    let split = bundled_src("prius_c_split");
    rejects(
        &split.replace("ring_teeth: 78.0", "ring_teeth: 20.0"),
        "planetary.ring_teeth",
        "more teeth than its sun",
    );
    rejects(
        &split.replace("sun_teeth: 30.0", "sun_teeth: 30.5"),
        "planetary.sun_teeth",
        "not a tooth count",
    );
    rejects(
        &split.replace("    planetary: (sun_teeth: 30.0, ring_teeth: 78.0),\n", ""),
        "topology.engine_to_gearbox",
        "needs a `planetary` section",
    );
    rejects(
        &split.replace("        belt_ratio: 1.0,", "        belt_ratio: 2.0,"),
        "p0.belt_ratio",
        "MG1 sits on the sun",
    );
    let p2p4 = bundled_src("p2p4_phev");
    rejects(
        &p2p4.replace("drive: fwd,", "drive: awd,"),
        "body.drive",
        "the other one",
    );
    rejects(
        &p2p4.replace(
            "gear_efficiency: 0.96,\n        machine:",
            "gear_efficiency: 1.2,\n        machine:",
        ),
        "p4.gear_efficiency",
        "must be > 0 and <= 1",
    );
    rejects(
        &bundled_src("v3_p2_phev").replace(
            "    p0: None,",
            "    p0: None,\n    planetary: (sun_teeth: 30.0, ring_teeth: 78.0),",
        ),
        "planetary",
        "used only by `engine_to_gearbox: planetary`",
    );
    rejects(
        &bundled_src("series_rex").replace("kind: single_speed,\n        gear_ratios: [9.665],\n        gear_efficiency: [0.98],", "kind: dct,\n        gear_ratios: [9.665, 5.0],\n        gear_efficiency: [0.98, 0.98],\n        shift_rule: (pedal: [0.0, 1.0], upshift_rpm: [2000.0, 4000.0], downshift_rpm: [1000.0, 2000.0], min_time_in_gear_s: 1.0),"),
        "transmission.kind",
        "series vehicle here drives through a single-speed reduction",
    );
}
