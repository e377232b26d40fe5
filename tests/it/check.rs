//! `emsc check` output: every fixture of `tests/fixtures/lint/` (one per code,
//! named `EMSxxx_<rule>.ems`) rendered as miette would print it (unicode, no
//! colour, width 80) under its source, in `tests/it/snapshots/`; the pass
//! fixtures are clean; errors are collected, not stopped at.
//!
//! A fixture with a sibling `<stem>.ron` is checked against a small P2
//! vehicle (engine, P2 machine, K0 clutch) whose calibration section is that
//! file. Pedantic codes (EMS3xx) are checked with `--pedantic`. The step is
//! 100 ms.
//!
//! Create or update snapshots with `INSTA_UPDATE=always cargo test --test check`
//! and review them; with `CI=true` insta writes nothing.

use emsc::diag::{render_plain, Diagnostic, Severity, SourceFile};
use emsc::hcu::calibration::Calibration;
use emsc::hcu::signals::Actuator;
use emsc::lint::codes::{lookup, Level, CODES};
use emsc::{CompileInput, VehicleContext};
use std::path::{Path, PathBuf};

const ACTUATORS: [Actuator; 4] = [
    Actuator::EngineOn,
    Actuator::EngineTorque,
    Actuator::P2Torque,
    Actuator::ClutchClosed,
];

fn fixtures(dir: &str) -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures").join(dir);
    let mut v: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "ems"))
        .collect();
    v.sort();
    v
}

/// `EMS105` from `EMS105_chattering_risk.ems`.
fn code_of(path: &Path) -> String {
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_default();
    stem.split('_').next().unwrap_or_default().to_string()
}

struct Checked {
    src: SourceFile,
    vehicle: Option<SourceFile>,
    diags: Vec<Diagnostic>,
}

fn check_file(path: &Path, pedantic: bool) -> Checked {
    let name = path
        .file_name()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_default();
    let src = SourceFile::new(name, std::fs::read_to_string(path).expect("fixture"));
    let ron = path.with_extension("ron");
    let vehicle = ron.exists().then(|| {
        let name = ron
            .file_name()
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or_default();
        SourceFile::new(name, std::fs::read_to_string(&ron).expect("vehicle"))
    });
    let cal: Option<Calibration> = vehicle
        .as_ref()
        .map(|v| ron::from_str(&v.text).unwrap_or_else(|e| panic!("{}: {e}", v.name)));
    let ctx = match (&vehicle, &cal) {
        (Some(file), Some(calibration)) => Some(VehicleContext {
            file,
            calibration,
            actuators: &ACTUATORS,
            architecture: emsc::hcu::Architecture::P2,
        }),
        _ => None,
    };
    let input = CompileInput::new(&src, ctx, 0.1).with_pedantic(pedantic);
    let diags = emsc::check(&input).diagnostics;
    Checked { src, vehicle, diags }
}

fn render(c: &Checked) -> String {
    c.diags
        .iter()
        .map(|d| render_plain(d, &c.src, c.vehicle.as_ref(), 80))
        .collect()
}

fn codes(ds: &[Diagnostic]) -> Vec<&'static str> {
    ds.iter().map(|d| d.code.id()).collect()
}

#[test]
fn lint_fixtures() {
    insta::glob!("../fixtures/lint", "*.ems", |path| {
        let code = code_of(path);
        let info = lookup(&code).unwrap_or_else(|| panic!("{}: `{code}` is not a code", path.display()));
        let c = check_file(path, info.level == Level::Pedantic);
        assert!(
            c.diags.iter().any(|d| d.code == info.code),
            "{} does not emit {code}: {:?}",
            c.src.name,
            codes(&c.diags)
        );
        let want = if info.level == Level::Error {
            Severity::Error
        } else {
            Severity::Warning
        };
        assert!(
            c.diags
                .iter()
                .filter(|d| d.code == info.code)
                .all(|d| d.severity == want),
            "{}: severity",
            c.src.name
        );
        let mut snap = format!("----- SOURCE CODE\n{}\n", c.src.text);
        if let Some(v) = &c.vehicle {
            snap.push_str(&format!("----- VEHICLE {}\n{}\n", v.name, v.text));
        }
        snap.push_str(&format!("----- DIAGNOSTICS\n{}", render(&c)));
        insta::assert_snapshot!(snap);
    });
}

#[test]
fn every_code_has_a_fixture() {
    let files = fixtures("lint");
    let have: Vec<String> = files.iter().map(|p| code_of(p)).collect();
    let missing: Vec<&str> = CODES
        .iter()
        .map(|c| c.code.id())
        .filter(|c| !have.iter().any(|h| h == c))
        .collect();
    assert!(
        missing.is_empty(),
        "codes without a fixture in tests/fixtures/lint: {missing:?}"
    );
    for p in &files {
        let name = p.file_stem().unwrap_or_default().to_string_lossy().to_string();
        let c = lookup(&code_of(p)).unwrap_or_else(|| panic!("{name}: unknown code"));
        assert_eq!(name, format!("{}_{}", c.code, c.name.replace('-', "_")), "fixture name");
    }
}

#[test]
fn pass_fixtures_are_clean() {
    let files = fixtures("pass");
    assert!(!files.is_empty());
    for p in files {
        let c = check_file(&p, false);
        assert!(c.diags.is_empty(), "{}:\n{}", c.src.name, render(&c));
    }
}

fn check_text(text: &str) -> Vec<Diagnostic> {
    let src = SourceFile::new("t.ems", text);
    emsc::check(&CompileInput::new(&src, None, 0.1)).diagnostics
}

#[test]
fn every_independent_error_is_reported() {
    let text = "strategy s for p2;\n\
        input v_veh : km/h in [0 km/h, 200 km/h];\n\
        input speed : km/h in [0 km/h, 200 km/h];\n\
        output eng_on : bool = v_veh > 80;\n\
        output eng_trq : Nm = trq_nominal;\n";
    let d = check_text(text);
    let c = codes(&d);
    assert!(d.iter().all(|x| x.severity == Severity::Error), "{c:?}");
    for want in ["EMS011", "EMS001", "EMS008"] {
        assert_eq!(c.iter().filter(|x| **x == want).count(), 1, "{want} in {c:?}");
    }
    // Sorted by position: the unknown plant signal comes first.
    assert_eq!(c, ["EMS011", "EMS001", "EMS008"]);
}

#[test]
fn a_syntax_error_does_not_hide_later_ones() {
    let text = "strategy s for p2;\n\
        input v_veh : km/h in [0 km/h, 200 km/h]\n\
        output eng_on : bool = v_veh > 80 km/h;\n\
        signal a = 1 +;\n\
        signal ok = v_veh < 3 km/h;\n\
        output k0_close : bool = ok && ;\n";
    let d = check_text(text);
    let lines: Vec<usize> = d
        .iter()
        .filter(|x| x.code == "EMS000")
        .map(|x| SourceFile::new("t", text).line_col(x.primary_span().start).0)
        .collect();
    assert_eq!(lines.len(), 3, "{:?}", codes(&d));
    assert!(lines.windows(2).all(|w| w[0] < w[1]), "{lines:?}");
    assert!(
        *lines.last().unwrap_or(&0) >= 6,
        "the last error is on the last line: {lines:?}"
    );
    // Follow-on "unknown name" errors of the broken declarations are dropped.
    assert!(d.iter().all(|x| x.code == "EMS000"), "{:?}", codes(&d));
}

#[test]
fn semantic_errors_next_to_a_syntax_error_are_still_reported() {
    let text = "strategy s for p2;\n\
        signal a = 1 +;\n\
        input speed : km/h in [0 km/h, 200 km/h];\n";
    let c = codes(&check_text(text));
    assert!(c.contains(&"EMS000") && c.contains(&"EMS011"), "{c:?}");
}

#[test]
fn allow_drops_a_warning_but_not_an_error() {
    let base = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/lint/EMS105_chattering_risk.ems"),
    )
    .expect("fixture");
    assert!(codes(&check_text(&base)).contains(&"EMS105"));
    let allowed = format!("{base}allow chattering-risk \"the plant filters t_batt and soc\";\n");
    let c = codes(&check_text(&allowed));
    assert!(!c.contains(&"EMS105"), "{c:?}");
    assert!(c.is_empty(), "{c:?}");
}

#[test]
fn pedantic_rules_run_only_when_asked() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/lint/EMS301_magic_threshold.ems");
    assert!(check_file(&path, false).diags.is_empty());
    assert!(codes(&check_file(&path, true).diags).iter().all(|c| *c == "EMS301"));
}

#[test]
fn warnings_do_not_stop_compilation() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/lint/EMS105_chattering_risk.ems");
    let src = SourceFile::new("EMS105.ems", std::fs::read_to_string(path).expect("fixture"));
    let c = emsc::compile(&CompileInput::new(&src, None, 0.1)).expect("warnings only");
    assert!(c.warnings.iter().any(|d| d.code == "EMS105"));
}

#[test]
fn deeply_nested_expressions_are_an_error_not_a_crash() {
    let head = "strategy s;\ninput soc : % in [0 %, 100 %];\n";
    let cases = [
        format!(
            "{head}output eng_on : bool = {}soc > 0.5{};\n",
            "(".repeat(100_000),
            ")".repeat(100_000)
        ),
        format!("{head}output eng_on : bool = {}(soc > 0.5);\n", "!".repeat(100_000)),
        format!("{head}output p2_trq : Nm = 0 Nm{};\n", " + 1 Nm".repeat(100_000)),
        format!(
            "{head}output p2_trq : Nm = {}0 Nm;\n",
            "if soc > 0.5 then 1 Nm else ".repeat(20_000)
        ),
        format!(
            "{head}table t(x: 1) -> 1 {{ x = [0, 1]; data = {}0{}; }}\n",
            "[".repeat(100_000),
            "]".repeat(100_000)
        ),
    ];
    // A 2 MB stack, as the test harness gives, must be enough.
    let h = std::thread::Builder::new()
        .stack_size(2 << 20)
        .spawn(move || cases.iter().map(|t| codes(&check_text(t))).collect::<Vec<_>>())
        .expect("thread");
    for c in h.join().expect("no crash") {
        assert_eq!(c, ["EMS000"]);
    }
    // Long but flat code is fine: many statements, and big tables.
    let mut ok = String::from(head);
    for i in 0..2000 {
        ok.push_str(&format!(
            "signal s{i} = soc * {i} + soc * soc - 3 % > 50 % && soc < 90 %;\n"
        ));
    }
    let row: Vec<String> = (0..300).map(|i| format!("-{i}")).collect();
    ok.push_str(&format!(
        "table t(x: 1) -> 1 {{ x = [{}]; data = [{}]; }}\n",
        (0..300).map(|i| i.to_string()).collect::<Vec<_>>().join(", "),
        row.join(", ")
    ));
    ok.push_str("output eng_on : bool = s1999 || t(soc) > 0;\n");
    let d = check_text(&ok);
    assert!(d.iter().all(|x| x.severity == Severity::Warning), "{:?}", codes(&d));
}

#[test]
fn a_calibration_entry_the_strategy_does_not_declare_is_flagged_in_the_vehicle_file() {
    let src = SourceFile::new(
        "s.ems",
        "strategy s;\ninput v_veh : km/h in [0 km/h, 200 km/h];\nparam v_on : km/h;\noutput eng_on : bool = v_veh > v_on;\n",
    );
    let text = r#"(params: {"v_on": 50.0, "v_of": 40.0}, tables: {"trq_map": (axes: [[0.0, 1.0]], data: [0.0, 1.0])})"#;
    let vfile = SourceFile::new("v.ron", text);
    let cal: Calibration = ron::from_str(text).unwrap();
    let ctx = VehicleContext {
        file: &vfile,
        calibration: &cal,
        actuators: &ACTUATORS,
        architecture: emsc::hcu::Architecture::P2,
    };
    let d = emsc::check(&CompileInput::new(&src, Some(ctx), 0.1)).diagnostics;
    let unused: Vec<&Diagnostic> = d.iter().filter(|x| x.code == "EMS201").collect();
    assert_eq!(unused.len(), 2, "{:?}", codes(&d));
    assert!(unused
        .iter()
        .all(|x| x.severity == Severity::Warning && x.source == emsc::diag::SourceKind::Vehicle));
    let param = unused
        .iter()
        .find(|x| x.message.contains("param `v_of`"))
        .expect("the param typo");
    // The label points at the key in the vehicle file.
    let sp = param.primary_span();
    assert_eq!(&text[sp.start..sp.end], "\"v_of\"");
    assert!(
        param.message.contains("is not declared by strategy s.ems"),
        "{}",
        param.message
    );
    assert!(unused.iter().any(|x| x.message.contains("table `trq_map`")));
}

#[test]
fn a_signal_reading_itself_is_a_causality_cycle() {
    let text = "strategy s for p2;\n\
        input v_veh : km/h in [0 km/h, 200 km/h];\n\
        signal deep = deep + 1;\n\
        output eng_trq : Nm = deep * 1 Nm;\n";
    let d = check_text(text);
    assert_eq!(codes(&d), ["EMS002"]);
    assert!(
        d[0].message.contains("signal `deep` → signal `deep`"),
        "{}",
        d[0].message
    );
    // Last step's value is what such a counter means, and is fine.
    let ok = check_text(&text.replace("deep + 1", "prev(deep) + 1"));
    assert!(ok.iter().all(|x| x.severity != Severity::Error), "{:?}", codes(&ok));
}

/// Syntax errors speak the language, never the grammar: no rule name of
/// grammar/ems.pest (`item_only`, `kw_final`, `EOI`, …) reaches a message,
/// over deletions of every token boundary of the bundled strategies.
#[test]
fn syntax_errors_never_name_grammar_rules() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let grammar = std::fs::read_to_string(root.join("grammar/ems.pest")).unwrap();
    let rules: Vec<&str> = grammar
        .lines()
        .filter_map(|l| l.split_once('=').map(|(n, _)| n.trim()))
        .filter(|n| !n.is_empty() && n.chars().all(|c| c.is_ascii_alphanumeric() || c == '_'))
        .filter(|n| n.contains('_') || n.chars().all(|c| c.is_ascii_uppercase()))
        .collect();
    assert!(rules.len() > 20, "{rules:?}");
    let mut seen = 0;
    for stem in ["v1_p0_mhev", "v3_p2_phev", "co2mpas_hev"] {
        let text = std::fs::read_to_string(root.join(format!("strategies/{stem}.ems"))).unwrap();
        // Cut one character at each of 300 spread positions.
        let chars: Vec<(usize, char)> = text.char_indices().collect();
        for k in 0..300 {
            let (at, c) = chars[k * (chars.len() - 1) / 299];
            let mut t = text.clone();
            t.replace_range(at..at + c.len_utf8(), "");
            for d in check_text(&t).iter().filter(|d| d.code == "EMS000") {
                seen += 1;
                let words = format!("{} {}", d.message, d.help.clone().unwrap_or_default());
                for r in &rules {
                    let named = words
                        .split(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
                        .any(|w| w == *r);
                    assert!(!named, "{stem} without byte {at}: `{r}` in {words:?}");
                }
            }
        }
    }
    assert!(seen > 50, "only {seen} syntax errors seen");
}

/// The checks added for same-priority overlaps, latches whose set and reset
/// can both hold, and latches on a shared non-constant threshold, each on a
/// minimal example (and silent on the exclusive variant).
#[test]
fn same_prio_overlaps_and_latch_overlaps_are_reported() {
    let machine = |a: &str, b: &str| {
        format!(
            "strategy s for p2;\n\
             input v_veh : km/h in [0 km/h, 200 km/h];\n\
             input soc : % in [0 %, 100 %];\n\
             output eng_on : bool;\n\
             machine M initial E {{\n\
               state E {{ eng_on = false; on {a} v_veh > 80 km/h -> H; on {b} soc < 20 % -> C; }}\n\
               state H {{ eng_on = true; on v_veh < 60 km/h -> E; }}\n\
               state C {{ eng_on = true; on soc > 30 % -> E; }}\n\
             }}\n"
        )
    };
    let same = codes(&check_text(&machine("prio 1", "prio 1")));
    assert!(same.contains(&"EMS104"), "{same:?}");
    let ordered = codes(&check_text(&machine("prio 2", "prio 1")));
    assert!(!ordered.contains(&"EMS104"), "{ordered:?}");

    let latch = |set: &str, reset: &str| {
        let t = format!(
            "strategy s for p2;\n\
             input soc : % in [0 %, 100 %];\n\
             input v_veh : km/h in [0 km/h, 100 km/h];\n\
             table lo(v: km/h) -> % {{ v = [0, 100]; data = [20, 30]; }}\n\
             signal low = latch(set: {set}, reset: {reset});\n\
             output eng_on : bool = low;\n"
        );
        check_text(&t)
    };
    let d = latch("soc < 20 %", "soc < 30 %");
    assert!(codes(&d).contains(&"EMS104"), "{:?}", codes(&d));
    assert!(d.iter().any(|x| x.message.contains("set and reset can both be true")));
    assert!(!codes(&latch("soc < 20 %", "soc > 30 %")).contains(&"EMS104"));
    // A threshold from a table: the same lookup on both sides.
    let d = latch("soc < lo(v_veh)", "soc >= lo(v_veh)");
    assert!(codes(&d).contains(&"EMS105"), "{:?}", codes(&d));
    let d = latch("soc < lo(v_veh)", "lo(v_veh) > soc");
    assert!(codes(&d).contains(&"EMS104"), "{:?}", codes(&d));
    // A reset on another quantity winning over the set is intended.
    assert!(!codes(&latch("soc < 20 %", "v_veh > 90 km/h")).contains(&"EMS104"));
}

/// `emsc check --all` checks each bundled vehicle's strategy against that
/// vehicle and says so in one line; the exit statuses are in `--help`.
#[test]
fn check_all_pairs_every_vehicle_with_its_strategy() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let n = std::fs::read_dir(root.join("vehicles"))
        .unwrap()
        .filter(|e| e.as_ref().unwrap().path().extension().is_some_and(|x| x == "ron"))
        .count();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_emsc"))
        .args(["check", "--all"])
        .arg(root.join("vehicles"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert_eq!(
        stderr.trim(),
        format!("{n} strategies clean (each against its vehicle)")
    );
    let help = std::process::Command::new(env!("CARGO_BIN_EXE_emsc"))
        .args(["check", "--help"])
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&help.stdout).contains("Exit status: 0 clean"));
}
