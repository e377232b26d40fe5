//! Generated references in `docs/` match the code they are generated from.

use emsc::hcu::reference::{markdown, BEGIN, END};
use std::path::Path;

#[test]
fn signal_reference_in_semantics_md_matches_the_signal_list() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/semantics.md");
    let doc = std::fs::read_to_string(&path).unwrap();
    let want = markdown();
    let block = |d: &str| -> Option<(usize, usize)> {
        let a = d.find(BEGIN)?;
        let b = d[a..].find(END)? + a + END.len();
        Some((a, b))
    };
    let (a, b) = block(&doc)
        .or_else(|| doc.find("@@TABLE@@").map(|i| (i, i + "@@TABLE@@".len())))
        .expect("docs/semantics.md has no signal block");
    if std::env::var("EMSC_BLESS").is_ok_and(|v| v == "1") {
        let new = format!("{}{}{}", &doc[..a], want, &doc[b..]);
        std::fs::write(&path, new).unwrap();
        return;
    }
    assert_eq!(
        &doc[a..b],
        want,
        "docs/semantics.md: the signal tables differ from src/hcu/signals.rs; run `EMSC_BLESS=1 cargo test docs`"
    );
}

/// docs/vehicle.md names every field of the vehicle file's schema: a field
/// added to `src/vehicle/spec.rs` without its reference entry fails here.
#[test]
fn vehicle_md_names_every_field_of_the_schema() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let doc = std::fs::read_to_string(root.join("docs/vehicle.md")).unwrap();
    let spec = std::fs::read_to_string(root.join("src/vehicle/spec.rs")).unwrap();
    let mut fields = Vec::new();
    for line in spec.lines() {
        let l = line.trim_start();
        if let Some(rest) = l.strip_prefix("pub ") {
            if let Some((name, _)) = rest.split_once(':') {
                if !name.contains(' ') && !name.contains('(') {
                    fields.push(name.to_string());
                }
            }
        }
    }
    assert!(fields.len() > 100, "only {} fields read from spec.rs", fields.len());
    let missing: Vec<&String> = fields.iter().filter(|f| !doc.contains(&format!("`{f}`"))).collect();
    assert!(missing.is_empty(), "docs/vehicle.md does not name: {missing:?}");
}

/// docs/vehicle.md's plausibility table is the one the validator uses.
#[test]
fn vehicle_md_plausible_ranges_match_the_validator() {
    const BEGIN: &str = "<!-- BEGIN PLAUSIBLE RANGES (generated from src/vehicle/plausible.rs) -->\n";
    const END: &str = "<!-- END PLAUSIBLE RANGES -->";
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/vehicle.md");
    let doc = std::fs::read_to_string(&path).unwrap();
    let a = doc.find(BEGIN).expect("docs/vehicle.md has no plausibility block") + BEGIN.len();
    let b = a + doc[a..].find(END).expect("no end marker");
    let want = emsc::vehicle::plausible::markdown();
    if std::env::var("EMSC_BLESS").is_ok_and(|v| v == "1") {
        std::fs::write(&path, format!("{}{}{}", &doc[..a], want, &doc[b..])).unwrap();
        return;
    }
    assert_eq!(
        &doc[a..b],
        want,
        "docs/vehicle.md: the plausible ranges differ from src/vehicle/plausible.rs; run `EMSC_BLESS=1 cargo test docs`"
    );
}

/// docs/outputs.md describes every trace column, each with the unit
/// `trace::UNITS` gives it (what the Python package hands out with the arrays).
#[test]
fn outputs_md_names_every_trace_column_with_its_unit() {
    let doc = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/outputs.md")).unwrap();
    let missing: Vec<&str> = emsc::sim::trace::NAMES
        .iter()
        .copied()
        .filter(|n| !doc.contains(&format!("`{n}`")))
        .collect();
    assert!(
        missing.is_empty(),
        "docs/outputs.md does not name the trace columns {missing:?}"
    );
    for (i, (n, u)) in emsc::sim::trace::NAMES.iter().zip(emsc::sim::trace::UNITS).enumerate() {
        let row = format!("| {i} | `{n}` | {u} |");
        assert!(doc.contains(&row), "docs/outputs.md has no row `{row}`");
    }
}

/// The trace file written by `emsc run --trace` starts with the metadata
/// docs/outputs.md describes (version, vehicle, strategy fingerprint, cycle,
/// step, initial SOC, road load), then the documented CSV.
#[test]
fn a_trace_file_says_what_produced_it() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let path = std::env::temp_dir().join(format!("emsc-trace-meta-{}.csv", std::process::id()));
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_emsc"))
        .arg("run")
        .arg(root.join("vehicles/v3_p2_phev.ron"))
        .args(["--cycle", "nedc", "--soc0", "40", "--trace"])
        .arg(&path)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = std::fs::read_to_string(&path).unwrap();
    let _ = std::fs::remove_file(&path);
    let meta: Vec<&str> = text.lines().take_while(|l| l.starts_with('#')).collect();
    let strategy = std::fs::read_to_string(root.join("strategies/v3_p2_phev.ems")).unwrap();
    let fnv = strategy.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    });
    let want = [
        format!("# emsc {} trace", env!("CARGO_PKG_VERSION")),
        "(v3_p2_phev)".to_string(),
        format!("{fnv:016x}"),
        "# cycle: nedc (11801 steps)".to_string(),
        "# dt_s: 0.1".to_string(),
        "# soc0: 40.00 % (displayed".to_string(),
        "# road_load: NEDC".to_string(),
    ];
    for w in &want {
        assert!(meta.iter().any(|l| l.contains(w.as_str())), "{w} not in {meta:?}");
    }
    let mut rows = text.lines().skip(meta.len());
    let header: Vec<&str> = rows.next().unwrap().split(',').collect();
    assert_eq!(header.len(), 45);
    // One machine: its torque is `motor_torque_nm` (docs/outputs.md, "Machine columns").
    assert!(
        header
            .iter()
            .all(|h| emsc::sim::trace::NAMES.contains(h) || *h == "motor_torque_nm"),
        "{header:?}"
    );
    assert_eq!(rows.count(), 11801);
}
