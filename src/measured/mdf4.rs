//! MDF4 runs: the channels a column map names, read through [`crate::mdf4`]
//! into the table the CSV import reads (docs/gap.md, "MDF4 logs").

use super::columns::ColumnMap;
use super::import::ImportError;
use crate::mdf4::{as_table, Request};
use std::path::Path;

pub use crate::mdf4::is_mdf4;

/// The MDF4 run at `path` as CSV text with the columns `map` names (its
/// time column first, on the time base of the first mapped channel found).
pub fn table(path: &Path, map: &ColumnMap) -> Result<String, ImportError> {
    let mut names: Vec<&str> = Vec::new();
    for c in &map.channels {
        if c.sum.is_empty() {
            names.push(&c.column);
        } else {
            names.extend(c.sum.iter().map(|(col, _)| col.as_str()));
        }
    }
    names.extend(map.phase_totals.iter().filter_map(|p| p.spread_by.as_deref()));
    let req = Request {
        names: &names,
        ignore_case: false,
        time_header: &map.time.column,
        time_scale: if map.time.unit == "ms" { 1e3 } else { 1.0 },
        delimiter: map.delimiter,
    };
    as_table(path, &req).map_err(|e| ImportError::Mdf4 {
        file: path.display().to_string(),
        reason: e.0,
    })
}
