//! Measured runs named on a command line: files, folders of them and
//! `FILE@FROM:TO` windows, imported through a column map onto the model's grid.

use super::Warn;
use crate::measured::{columns, import};
use std::path::{Path, PathBuf};

/// Files named directly, and the `.csv` / `.csv.gz` / `.mf4` files of named folders (sorted).
fn expand(paths: &[PathBuf]) -> miette::Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    for p in paths {
        if p.is_dir() {
            let mut v: Vec<PathBuf> = std::fs::read_dir(p)
                .map_err(|e| miette::miette!("{}: {e}", p.display()))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|f| {
                    let n = f.to_string_lossy();
                    n.ends_with(".csv") || n.ends_with(".csv.gz") || crate::measured::mdf4::is_mdf4(f)
                })
                .collect();
            if v.is_empty() {
                return Err(miette::miette!(
                    help = "a run folder holds the logs as *.csv, *.csv.gz or *.mf4",
                    "{}: the folder holds no run",
                    p.display()
                ));
            }
            v.sort();
            out.extend(v);
        } else {
            out.push(p.clone());
        }
    }
    Ok(out)
}

/// A run argument `FILE@FROM:TO` (s; `TO` empty = to the end): the part of
/// the run in that time window, e.g. the warm phases of a cold test as base.
fn split_window(p: &Path) -> miette::Result<(PathBuf, Option<(f64, f64)>)> {
    let s = p.to_string_lossy();
    let Some((file, w)) = s.rsplit_once('@') else {
        return Ok((p.to_path_buf(), None));
    };
    if Path::new(&*s).exists() {
        return Ok((p.to_path_buf(), None));
    }
    let (from, to) = from_to(w)
        .ok_or_else(|| miette::miette!("{s}: expected FILE@FROM:TO with times in s (TO may be empty: to the end)"))?;
    Ok((PathBuf::from(file), Some((from, to))))
}

/// `FROM:TO` in s (`TO` empty: to the end, ∞); `None` unless both are
/// numbers (the order is checked by the caller: a run's window reports a
/// short window with its own error).
fn from_to(w: &str) -> Option<(f64, f64)> {
    let (a, b) = w.split_once(':')?;
    let from: f64 = a.trim().parse().ok()?;
    let to: f64 = if b.trim().is_empty() {
        f64::INFINITY
    } else {
        b.trim().parse().ok()?
    };
    Some((from, to))
}

/// The runs `paths` name, imported at the step `dt` (files in parallel).
pub fn load_runs(paths: &[PathBuf], map: &columns::ColumnMap, dt: f64) -> miette::Result<Vec<import::Run>> {
    use rayon::prelude::*;
    let mut plain = Vec::new();
    let mut windows = Vec::new();
    for p in paths {
        match split_window(p)? {
            (f, Some(w)) => windows.push((f, w)),
            (f, None) => plain.push(f),
        }
    }
    let files = expand(&plain)?;
    let mut runs: Vec<import::Run> = files
        .par_iter()
        .map(|f| import::import(f, map, dt))
        .collect::<Result<_, _>>()?;
    for (f, (a, b)) in windows {
        runs.push(import::import(&f, map, dt)?.window(a, b)?);
    }
    Ok(runs)
}

/// The import warnings of every run, each once (the windows of one file
/// share its warnings).
pub fn warn_once<'a>(runs: impl Iterator<Item = &'a import::Run>, warn: Warn) {
    let mut seen = std::collections::BTreeSet::new();
    for w in runs.flat_map(|r| &r.warnings) {
        if seen.insert(w.as_str()) {
            warn(&format!("warning: {w}\n"));
        }
    }
}

/// Read and parse a column map.
pub fn load_map(path: &Path) -> miette::Result<columns::ColumnMap> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| miette::miette!("cannot read column map `{}`: {e}", path.display()))?;
    Ok(columns::parse(&path.display().to_string(), &text)?)
}

/// `FROM:TO` windows (s; `TO` empty = to the end) of a command line, checked.
pub fn parse_windows(args: &[String], flag: &str) -> miette::Result<Vec<(f64, f64)>> {
    args.iter()
        .map(|w| {
            from_to(w)
                .filter(|(from, to)| from.is_finite() && to > from)
                .ok_or_else(|| miette::miette!("{flag} {w}: expected FROM:TO in s (TO may be empty: to the end)"))
        })
        .collect()
}
