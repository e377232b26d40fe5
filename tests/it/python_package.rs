//! The Python package (`python/`, its own Cargo workspace) builds the
//! library with the main build's crate versions: every crate both lock
//! files hold is pinned at the same version, so `pip install ./python`
//! (maturin with `locked = true`) never resolves anew, and a dependency
//! added to the library without updating `python/Cargo.lock` fails here
//! rather than in the pip stage.

use std::collections::BTreeMap;
use std::path::Path;

fn versions(lock: &str) -> BTreeMap<String, Vec<String>> {
    let mut out: BTreeMap<String, Vec<String>> = BTreeMap::new();
    let mut name = None;
    for line in lock.lines() {
        if let Some(n) = line.strip_prefix("name = ") {
            name = Some(n.trim_matches('"').to_string());
        } else if let (Some(v), Some(n)) = (line.strip_prefix("version = "), name.take()) {
            out.entry(n).or_default().push(v.trim_matches('"').to_string());
        }
    }
    out
}

#[test]
fn the_python_lock_pins_the_main_builds_versions() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let main = versions(&std::fs::read_to_string(root.join("Cargo.lock")).unwrap());
    let py = versions(&std::fs::read_to_string(root.join("python/Cargo.lock")).unwrap());
    for (name, vs) in &py {
        if let Some(m) = main.get(name) {
            assert!(
                vs.iter().all(|v| m.contains(v)),
                "python/Cargo.lock has {name} {vs:?}, Cargo.lock {m:?}: run `cargo update -p {name}` in python/"
            );
        }
    }
    // The library's own dependencies are all in the Python build.
    let manifest = std::fs::read_to_string(root.join("Cargo.toml")).unwrap();
    let deps = manifest
        .split("[dependencies]")
        .nth(1)
        .and_then(|s| s.split("\n[").next())
        .unwrap();
    for line in deps.lines() {
        let Some((dep, rest)) = line.split_once(" = ") else {
            continue;
        };
        if dep.starts_with('#') || rest.contains("optional = true") {
            continue;
        }
        assert!(
            py.contains_key(dep.trim()),
            "python/Cargo.lock lacks `{dep}`, a dependency of the library: run `cargo build` in python/ and commit its Cargo.lock"
        );
    }
}
