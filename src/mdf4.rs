//! ASAM MDF4 files (`.mf4`), read through the `mdf4-rs` crate into the CSV
//! text the measured-run and cycle imports already read: the channels asked
//! for are found by name in any channel group, their conversion blocks
//! applied (physical values), and each one interpolated linearly from its
//! own group's master (time) onto the master of the group holding the first
//! name found — several rasters become one time base. Every check of the CSV
//! path then applies unchanged; an error's "line" there is the sample number
//! of that time base.
//!
//! Not read: compressed data blocks (DZ; `mdf4-rs` 0.3 does not inflate
//! them — re-save the file uncompressed) and MDF 3 files.

use mdf4_rs::{DecodedValue, MDF};
use std::fmt::Write as _;
use std::path::Path;

/// Why an MDF4 file cannot be read (the caller names the file).
#[derive(Clone, Debug, PartialEq)]
pub struct Mdf4Error(pub String);

/// What to take from a file.
pub struct Request<'a> {
    /// Channel names, in order of preference for the time base.
    pub names: &'a [&'a str],
    /// Match names ignoring ASCII case (the table's header then uses `names`' spelling).
    pub ignore_case: bool,
    /// Header of the time column, and its scale from seconds (1000 for ms).
    pub time_header: &'a str,
    pub time_scale: f64,
    pub delimiter: char,
}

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

fn error(reason: impl Into<String>) -> Mdf4Error {
    Mdf4Error(reason.into())
}

/// A reader error about `what`; compressed data blocks get the way out.
fn read_error(what: &str, e: mdf4_rs::Error) -> Mdf4Error {
    let e = e.to_string();
    if e.contains("##DZ") {
        error("its data blocks are compressed (DZ), which the MDF4 reader does not inflate: save the file uncompressed (e.g. asammdf `save(..., compression=0)`)")
    } else {
        error(format!("{what}: {e}"))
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

/// Every channel of the file with a name asked for (first occurrence), with
/// the name as asked.
fn read_channels(mdf: &MDF, req: &Request<'_>) -> Result<Vec<Read>, Mdf4Error> {
    let asked = |name: &str| {
        req.names.iter().find(|w| {
            if req.ignore_case {
                w.eq_ignore_ascii_case(name)
            } else {
                **w == name
            }
        })
    };
    let mut out: Vec<Read> = Vec::new();
    for g in mdf.channel_groups() {
        let chans = g.channels();
        let master = chans.iter().find(|c| matches!(c.block().channel_type, 2 | 3));
        let mut t: Option<Vec<f64>> = None;
        for c in &chans {
            let Ok(Some(found)) = c.name() else { continue };
            let Some(name) = asked(&found) else { continue };
            if out.iter().any(|r| r.name == *name) || master.is_some_and(|m| std::ptr::eq(m, c)) {
                continue;
            }
            let m =
                master.ok_or_else(|| error(format!("channel `{found}`: its group has no master (time) channel")))?;
            if t.is_none() {
                let raw = m
                    .values()
                    .map_err(|e| read_error(&format!("the master of `{found}`'s group"), e))?;
                t = Some(raw.iter().map(|x| number(x).unwrap_or(f64::NAN)).collect());
            }
            let raw = c.values().map_err(|e| read_error(&format!("channel `{found}`"), e))?;
            let v: Option<Vec<f64>> = raw.iter().map(number).collect();
            let v = v.ok_or_else(|| error(format!("channel `{found}` is not numeric")))?;
            out.push(Read {
                name: name.to_string(),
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

/// Runs the MDF4 reader in `f`, turning a panic of the reader (it indexes
/// past the end of some damaged files) into an error. The panic message is
/// silenced on this thread only; other threads' panics reach the previous hook.
fn guarded<T>(f: impl FnOnce() -> Result<T, Mdf4Error>) -> Result<T, Mdf4Error> {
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
            "damaged or unsupported structure (the reader stopped inside a block)",
        ))
    })
}

/// The MDF4 file at `path` as CSV text: the time column, then every channel
/// of `req.names` the file has, on the time base of the first one found.
pub fn as_table(path: &Path, req: &Request<'_>) -> Result<String, Mdf4Error> {
    guarded(|| table_of(path, req))
}

fn table_of(path: &Path, req: &Request<'_>) -> Result<String, Mdf4Error> {
    let len = std::fs::metadata(path)
        .map_err(|e| error(format!("cannot read: {e}")))?
        .len();
    if len == 0 {
        return Err(error("the file is empty"));
    }
    let mdf = MDF::from_file(&path.to_string_lossy()).map_err(|e| read_error("not a readable MDF4 file", e))?;
    let read = read_channels(&mdf, req)?;
    let base = req
        .names
        .iter()
        .find_map(|w| read.iter().find(|r| r.name == *w))
        .ok_or_else(|| {
            error(format!(
                "none of the channels asked for ({}) is in the file",
                req.names.join(", ")
            ))
        })?;
    let d = req.delimiter;
    let mut s = String::new();
    let _ = write!(s, "{}", req.time_header);
    for r in &read {
        let _ = write!(s, "{d}{}", r.name);
    }
    s.push('\n');
    let mut cursors = vec![0usize; read.len()];
    for &tk in &base.t {
        // `{}` of an f64 is its shortest exact text: the CSV path reads back the same value.
        let _ = write!(s, "{}", tk * req.time_scale);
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
