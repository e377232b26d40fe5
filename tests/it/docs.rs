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

/// docs/outputs.md describes every trace column.
#[test]
fn outputs_md_names_every_trace_column() {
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
}
