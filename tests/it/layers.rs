//! The module graph of the library (`docs/architecture.md`): every
//! `crate::…` reference in `src/` goes from a module to one its layer may
//! use, and the graph of top-level modules has no cycle. A file that breaks
//! the rule fails this test with the file and the reference.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// Each top-level module and the modules it may use (directly).
const ALLOWED: &[(&str, &[&str])] = &[
    ("units", &[]),
    ("diag", &[]),
    ("hcu", &["units"]),
    // The language: syntax → sema → lint / lower → bytecode → vm → compile.
    ("syntax", &["diag", "units"]),
    ("sema", &["syntax", "diag", "units", "hcu"]),
    ("lint", &["sema", "syntax", "diag", "units", "hcu"]),
    ("lower", &["sema", "syntax", "diag", "units", "hcu"]),
    ("bytecode", &["lower", "sema", "syntax", "diag", "units", "hcu"]),
    ("vm", &["bytecode", "lower", "sema", "diag", "units", "hcu"]),
    (
        "compile",
        &[
            "vm", "bytecode", "lower", "lint", "sema", "syntax", "diag", "units", "hcu",
        ],
    ),
    // The simulator: physics → cycle, vehicle → sim.
    ("physics", &["units"]),
    // MDF4 files as CSV text (for measured runs and cycles).
    ("mdf4", &[]),
    ("cycle", &["mdf4", "units"]),
    ("vehicle", &["physics", "diag", "units", "hcu"]),
    ("sim", &["physics", "cycle", "vehicle", "units", "hcu"]),
    // Both sides meet here.
    (
        "setup",
        &[
            "compile", "vm", "sim", "vehicle", "cycle", "physics", "diag", "units", "hcu",
        ],
    ),
    // Sweeps: many setups and runs from one spec.
    (
        "sweep",
        &["plot", "setup", "compile", "vm", "sim", "cycle", "diag", "hcu"],
    ),
    // Measured runs: column maps and the import of logs.
    ("measured", &["mdf4", "cycle", "units"]),
    // The reports' shared plot helpers, and the run report.
    ("plot", &[]),
    ("run_report", &["plot", "sim"]),
    // The outputs' JSON Schemas, from the types that write them.
    ("schema", &["gap", "identify", "sim"]),
    (
        "gap",
        &[
            "identify", "measured", "plot", "setup", "sim", "vehicle", "cycle", "physics", "diag", "units", "hcu",
        ],
    ),
    // The commands as library calls (files read, results returned): the
    // top of the library, under the CLI and the Python package.
    (
        "app",
        &[
            "gap", "identify", "sweep", "measured", "setup", "compile", "sim", "cycle", "vm", "hcu", "diag", "vehicle",
        ],
    ),
    // Strategy identification: the compiled program (its free values and
    // spans) replayed on logs imported by `gap::import`.
    (
        "identify",
        &[
            "measured", "plot", "setup", "compile", "vm", "sema", "syntax", "sim", "vehicle", "cycle", "physics",
            "diag", "units", "hcu",
        ],
    ),
];

fn rs_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            rs_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The top-level module of a file under `src/` (None for the crate root and the binary).
fn module_of(src: &Path, file: &Path) -> Option<String> {
    let rel = file.strip_prefix(src).ok()?;
    let first = rel.components().next()?.as_os_str().to_string_lossy().to_string();
    let name = first.trim_end_matches(".rs").to_string();
    (!matches!(name.as_str(), "lib" | "main" | "cli")).then_some(name)
}

/// Top-level modules named by `crate::x` paths, including `crate::{x, y::z}` groups.
fn references(text: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    for (i, _) in text.match_indices("crate::") {
        // `emsc_crate::` or a comment's `foo_crate::` is not ours.
        if text[..i]
            .chars()
            .next_back()
            .is_some_and(|c| c.is_alphanumeric() || c == '_')
        {
            continue;
        }
        let rest = &text[i + "crate::".len()..];
        if let Some(group) = rest.strip_prefix('{') {
            let end = group.find('}').unwrap_or(group.len());
            for item in group[..end].split(',') {
                let head: String = item
                    .trim()
                    .chars()
                    .take_while(|c| c.is_alphanumeric() || *c == '_')
                    .collect();
                if !head.is_empty() {
                    out.insert(head);
                }
            }
        } else {
            let head: String = rest.chars().take_while(|c| c.is_alphanumeric() || *c == '_').collect();
            if !head.is_empty() {
                out.insert(head);
            }
        }
    }
    out
}

/// The library's module graph: module → modules it references.
pub fn module_graph() -> BTreeMap<String, BTreeSet<String>> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rs_files(&src, &mut files);
    let mut g: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for f in files {
        let Some(m) = module_of(&src, &f) else { continue };
        let text = std::fs::read_to_string(&f).unwrap();
        let refs: Vec<String> = references(&text).into_iter().filter(|r| *r != m).collect();
        g.entry(m).or_default().extend(refs);
    }
    g
}

#[test]
fn every_reference_goes_down_a_layer() {
    let allowed: BTreeMap<&str, &[&str]> = ALLOWED.iter().copied().collect();
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rs_files(&src, &mut files);
    let mut bad = Vec::new();
    for f in files {
        let Some(m) = module_of(&src, &f) else { continue };
        let Some(ok) = allowed.get(m.as_str()) else {
            bad.push(format!(
                "{}: module `{m}` has no layer in ALLOWED (tests/it/layers.rs)",
                f.display()
            ));
            continue;
        };
        let text = std::fs::read_to_string(&f).unwrap();
        for r in references(&text) {
            if r != m && !ok.contains(&r.as_str()) {
                bad.push(format!("{}: `{m}` uses `crate::{r}`", f.display()));
            }
        }
    }
    assert!(bad.is_empty(), "layering broken:\n{}", bad.join("\n"));
}

#[test]
fn the_module_graph_has_no_cycle() {
    let g = module_graph();
    // Kahn's algorithm: repeatedly remove modules that use nothing left.
    let mut left = g.clone();
    loop {
        let leaves: Vec<String> = left
            .iter()
            .filter(|(_, uses)| uses.iter().all(|u| !left.contains_key(u)))
            .map(|(m, _)| m.clone())
            .collect();
        if leaves.is_empty() {
            break;
        }
        for m in leaves {
            left.remove(&m);
        }
    }
    assert!(left.is_empty(), "modules on a cycle: {:?}", left);
    // The two sides never meet below `setup`.
    let lang = ["syntax", "sema", "lint", "lower", "bytecode", "vm", "compile"];
    let sim = ["physics", "cycle", "vehicle", "sim"];
    for (m, uses) in &g {
        for u in uses {
            let crosses = (lang.contains(&m.as_str()) && (sim.contains(&u.as_str()) || u == "gap"))
                || (sim.contains(&m.as_str()) && lang.contains(&u.as_str()));
            assert!(!crosses, "`{m}` uses `{u}` across the language/simulator line");
        }
    }
}

#[test]
fn references_are_found_in_groups_and_paths() {
    let r = references("use crate::{diag::Code, hcu};\nlet x = crate::units::Dim::NONE; // emsc_crate::sim\n");
    assert_eq!(r.into_iter().collect::<Vec<_>>(), ["diag", "hcu", "units"]);
}
