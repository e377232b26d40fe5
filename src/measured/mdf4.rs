//! ASAM MDF4 logs (`.mf4`), read through the `mdf4-rs` crate: the channels
//! a column map names are found by name in any channel group, their
//! conversion blocks applied (physical values), and each one interpolated
//! linearly from its own group's master (time) onto the master of the group
//! holding the map's first channel — several rasters become one time base.
//! The result is the table the CSV import reads (`import::import_text`), so
//! every check of a CSV log (time gaps, order, cells without a number,
//! units, plausibility) applies unchanged; an error's "line" is the sample
//! number of that time base.
//!
//! Not read: compressed data blocks (DZ; `mdf4-rs` 0.3 does not inflate
//! them — re-save the file uncompressed) and MDF 3 files.

use super::columns::ColumnMap;
use super::import::ImportError;
use mdf4_rs::{DecodedValue, MDF};
use std::fmt::Write as _;
use std::path::Path;

/// Whether `path` names an MDF4 file (by its extension).
pub fn is_mdf4(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("mf4") || e.eq_ignore_ascii_case("mdf"))
}

/// One channel as read: its name, master times (s) and physical values.
struct Read {
    name: String,
    t: Vec<f64>,
    v: Vec<f64>,
}

fn error(file: &str, reason: impl Into<String>) -> ImportError {
    ImportError::Mdf4 {
        file: file.to_string(),
        reason: reason.into(),
    }
}

/// A reader error about `what`; compressed data blocks get the way out.
fn read_error(file: &str, what: &str, e: mdf4_rs::Error) -> ImportError {
    let e = e.to_string();
    if e.contains("##DZ") {
        error(file, "its data blocks are compressed (DZ), which the MDF4 reader does not inflate: save the file uncompressed (e.g. asammdf `save(..., compression=0)`)")
    } else {
        error(file, format!("{what}: {e}"))
    }
}

fn number(v: &Option<DecodedValue>) -> Option<f64> {
    match v {
        Some(DecodedValue::Float(x)) => Some(*x),
        Some(DecodedValue::UnsignedInteger(x)) => Some(*x as f64),
        Some(DecodedValue::SignedInteger(x)) => Some(*x as f64),
        // An invalid sample (its invalidation bit set) has no value.
        None => Some(f64::NAN),
        _ => None,
    }
}

/// Every channel of the file with a name the map uses.
fn read_channels(file: &str, mdf: &MDF, wanted: &[&str]) -> Result<Vec<Read>, ImportError> {
    let mut out: Vec<Read> = Vec::new();
    for g in mdf.channel_groups() {
        let chans = g.channels();
        let master = chans.iter().find(|c| matches!(c.block().channel_type, 2 | 3));
        let mut t: Option<Vec<f64>> = None;
        for c in &chans {
            let Ok(Some(name)) = c.name() else { continue };
            if !wanted.contains(&name.as_str()) || out.iter().any(|r| r.name == name) {
                continue;
            }
            let m = master.ok_or_else(|| {
                error(
                    file,
                    format!("channel `{name}`: its group has no master (time) channel"),
                )
            })?;
            if t.is_none() {
                let raw = m
                    .values()
                    .map_err(|e| read_error(file, &format!("the master of `{name}`'s group"), e))?;
                t = Some(raw.iter().map(|x| number(x).unwrap_or(f64::NAN)).collect());
            }
            let raw = c
                .values()
                .map_err(|e| read_error(file, &format!("channel `{name}`"), e))?;
            let v: Option<Vec<f64>> = raw.iter().map(number).collect();
            let v = v.ok_or_else(|| error(file, format!("channel `{name}` is not numeric")))?;
            out.push(Read {
                name,
                t: t.clone().unwrap_or_default(),
                v,
            });
        }
    }
    Ok(out)
}

/// Linear interpolation of (t, v) at `x`; NaN outside the samples' span.
fn interp(t: &[f64], v: &[f64], x: f64, j: &mut usize) -> f64 {
    let n = t.len().min(v.len());
    if n == 0 || !(x >= t[0] && x <= t[n - 1]) {
        return f64::NAN;
    }
    while *j + 2 < n && t[*j + 1] < x {
        *j += 1;
    }
    if n == 1 {
        return v[0];
    }
    // At a sample itself, its value exactly (the same raster as the base).
    if x == t[*j] {
        return v[*j];
    }
    if x == t[*j + 1] {
        return v[*j + 1];
    }
    let (ta, tb) = (t[*j], t[*j + 1]);
    let w = if tb > ta { (x - ta) / (tb - ta) } else { 0.0 };
    v[*j] + w.clamp(0.0, 1.0) * (v[*j + 1] - v[*j])
}

thread_local! {
    /// Set while this thread runs the third-party MDF4 reader.
    static IN_READER: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// Runs the MDF4 reader on `f`, turning a panic of the reader (it indexes
/// past the end of some damaged files) into an error naming the file. The
/// panic message is silenced on this thread only; other threads' panics
/// reach the previous hook.
fn guarded<T>(file: &str, f: impl FnOnce() -> Result<T, ImportError>) -> Result<T, ImportError> {
    static HOOK: std::sync::Once = std::sync::Once::new();
    HOOK.call_once(|| {
        let prev = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if !IN_READER.with(|c| c.get()) {
                prev(info);
            }
        }));
    });
    IN_READER.with(|c| c.set(true));
    let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(f));
    IN_READER.with(|c| c.set(false));
    r.unwrap_or_else(|_| {
        Err(error(
            file,
            "damaged or unsupported structure (the reader stopped inside a block)",
        ))
    })
}

/// The MDF4 file at `path` as the CSV table of the columns `map` names
/// (header: the map's time column, then each channel found).
pub fn as_table(path: &Path, map: &ColumnMap) -> Result<String, ImportError> {
    let file = path.display().to_string();
    guarded(&file, || table_of(path, &file, map))
}

fn table_of(path: &Path, file: &str, map: &ColumnMap) -> Result<String, ImportError> {
    let file = file.to_string();
    let bytes = std::fs::metadata(path).map_err(|source| ImportError::Read {
        file: file.clone(),
        source,
    })?;
    if bytes.len() == 0 {
        return Err(ImportError::Empty { file });
    }
    let mdf = MDF::from_file(&path.to_string_lossy()).map_err(|e| read_error(&file, "not a readable MDF4 file", e))?;
    let mut wanted: Vec<&str> = Vec::new();
    for c in &map.channels {
        if c.sum.is_empty() {
            wanted.push(&c.column);
        } else {
            wanted.extend(c.sum.iter().map(|(col, _)| col.as_str()));
        }
    }
    wanted.extend(map.phase_totals.iter().filter_map(|p| p.spread_by.as_deref()));
    let read = read_channels(&file, &mdf, &wanted)?;
    // The time base: the master of the first mapped channel the file has.
    let base = wanted
        .iter()
        .find_map(|w| read.iter().find(|r| r.name == *w))
        .ok_or_else(|| {
            error(
                &file,
                format!(
                    "none of the column map's channels ({}) is in the file",
                    wanted.join(", ")
                ),
            )
        })?;
    let tscale = if map.time.unit == "ms" { 1e3 } else { 1.0 };
    let d = map.delimiter;
    let mut s = String::new();
    let _ = write!(s, "{}", map.time.column);
    for r in &read {
        let _ = write!(s, "{d}{}", r.name);
    }
    s.push('\n');
    let mut cursors = vec![0usize; read.len()];
    for &tk in &base.t {
        // `{}` of an f64 is its shortest exact text: the CSV path reads back the same value.
        let _ = write!(s, "{}", tk * tscale);
        for (r, j) in read.iter().zip(cursors.iter_mut()) {
            let x = interp(&r.t, &r.v, tk, j);
            if x.is_finite() {
                let _ = write!(s, "{d}{x}");
            } else {
                let _ = write!(s, "{d}");
            }
        }
        s.push('\n');
    }
    Ok(s)
}
