//! Reading the files a command names: sources and vehicles.

use super::Warn;
use crate::diag::SourceFile;
use crate::setup::Vehicle;
use std::path::Path;

pub fn read_source(path: &Path) -> miette::Result<SourceFile> {
    let text = std::fs::read_to_string(path).map_err(|e| miette::miette!("cannot read {}: {e}", path.display()))?;
    Ok(SourceFile::new(path.display().to_string(), text))
}

/// Read, parse and validate a vehicle file; its plausibility warnings go to `warn`.
pub fn load(path: &Path, warn: Warn) -> miette::Result<Vehicle> {
    let file = read_source(path)?;
    let v = Vehicle::parse(file).map_err(miette::Report::new)?;
    for w in crate::vehicle::load::warnings(&v.file.name, &v.file.text, &v.spec) {
        warn(&format!("warning: {w}\n"));
    }
    Ok(v)
}

/// FNV-1a, 64 bit: a fingerprint of inputs (not a security hash), e.g. of a
/// trace's strategy text or of everything a sweep reads.
pub struct Fnv1a(pub u64);

impl Default for Fnv1a {
    fn default() -> Fnv1a {
        Fnv1a::new()
    }
}

impl Fnv1a {
    pub fn new() -> Fnv1a {
        Fnv1a(0xcbf2_9ce4_8422_2325)
    }

    /// The hash of `bytes` alone.
    pub fn of(bytes: &[u8]) -> u64 {
        let mut h = Fnv1a::new();
        h.bytes(bytes);
        h.0
    }

    pub fn bytes(&mut self, bytes: &[u8]) {
        for b in bytes {
            self.0 = (self.0 ^ u64::from(*b)).wrapping_mul(0x0100_0000_01b3);
        }
    }

    /// `bytes` as one field: followed by a separator, so that ("ab", "c") and
    /// ("a", "bc") differ.
    pub fn field(&mut self, bytes: &[u8]) {
        self.bytes(bytes);
        self.bytes(&[0xff]);
    }
}
