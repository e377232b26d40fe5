//! Reading the files a command names: sources and vehicles.

use emsc::diag::SourceFile;
use emsc::setup::Vehicle;
use std::path::Path;

pub fn read_source(path: &Path) -> miette::Result<SourceFile> {
    let text = std::fs::read_to_string(path).map_err(|e| miette::miette!("cannot read {}: {e}", path.display()))?;
    Ok(SourceFile::new(path.display().to_string(), text))
}

/// Read, parse and validate a vehicle file.
pub fn load(path: &Path) -> miette::Result<Vehicle> {
    let file = read_source(path)?;
    let v = Vehicle::parse(file).map_err(miette::Report::new)?;
    for w in emsc::vehicle::load::warnings(&v.file.name, &v.file.text, &v.spec) {
        eprintln!("warning: {w}");
    }
    Ok(v)
}
