//! Errors of the drive-cycle module.
//!
//! Every variant carries enough context to be understood on its own: the
//! file (or cycle) name, the 1-based line number of the offending row (the
//! header is line 1), the column name and number, and what was expected.

/// Why a drive cycle could not be found, read, parsed or resampled.
#[derive(Debug, thiserror::Error, miette::Diagnostic)]
pub enum CycleError {
    /// `bundled(name)` with a name that is neither a bundled cycle nor an alias.
    #[error("unknown drive cycle `{name}`{}", did_you_mean(.suggestion))]
    #[diagnostic(
        code(emsc::cycle::unknown),
        help("bundled cycles: {known}; or give a path to a CSV or MDF4 (.mf4) file")
    )]
    UnknownCycle {
        /// The name as given.
        name: String,
        /// The closest known name, if any is reasonably close.
        suggestion: Option<String>,
        /// Comma-separated list of the known names.
        known: String,
    },

    /// The CSV file could not be read.
    #[error("cannot read drive-cycle file `{path}`: {source}")]
    #[diagnostic(
        code(emsc::cycle::io),
        help(
            "a cycle is either a bundled name (an unknown name lists them all) or a path to a CSV or MDF4 (.mf4) file"
        )
    )]
    Io {
        /// The path as given.
        path: String,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },

    /// An MDF4 cycle file could not be read.
    #[error("{path}: MDF4: {reason}")]
    #[diagnostic(
        code(emsc::cycle::mdf4),
        help("an MDF4 cycle names its speed channel as the CSV format names its column (`speed_kmh`, `speed`, `v_kmh`, `speed_mps`, `v_mps`; any case), time from its group's master")
    )]
    Mdf4 { path: String, reason: String },

    /// The text contains no header row.
    #[error("{file}: no header row found (the file is empty)")]
    #[diagnostic(
        code(emsc::cycle::csv::empty),
        help("the first non-empty line must name the columns, e.g. `time_s,speed_kmh`")
    )]
    Empty {
        /// File (or cycle) name.
        file: String,
    },

    /// A required column is missing from the header.
    #[error("{file}: missing required column `{column}` (also accepted: {accepted}); found header: {found}")]
    #[diagnostic(code(emsc::cycle::csv::missing_column))]
    MissingColumn {
        /// File (or cycle) name.
        file: String,
        /// The canonical name of the missing column.
        column: &'static str,
        /// The other names accepted for it.
        accepted: &'static str,
        /// The header as found, columns separated by `, `.
        found: String,
    },

    /// A row has fewer fields than needed to reach a used column.
    #[error("{file}: line {line}: missing value for column `{column}` (column {col_no}): the row has only {fields} field(s)")]
    #[diagnostic(code(emsc::cycle::csv::short_row))]
    ShortRow {
        /// File (or cycle) name.
        file: String,
        /// 1-based line number.
        line: usize,
        /// Column name as in the header.
        column: String,
        /// 1-based column number.
        col_no: usize,
        /// Number of fields found in the row.
        fields: usize,
    },

    /// A field could not be interpreted.
    #[error("{file}: line {line}: expected {expected} in column `{column}` (column {col_no}), found `{found}`")]
    #[diagnostic(code(emsc::cycle::csv::bad_value))]
    BadValue {
        /// File (or cycle) name.
        file: String,
        /// 1-based line number.
        line: usize,
        /// Column name as in the header.
        column: String,
        /// 1-based column number.
        col_no: usize,
        /// What was expected, e.g. "a number".
        expected: &'static str,
        /// The field as found (possibly shortened).
        found: String,
    },

    /// Time does not strictly increase from one row to the next.
    #[error("{file}: line {line}: time must increase strictly, but {time_s} s follows {prev_s} s")]
    #[diagnostic(
        code(emsc::cycle::csv::time_not_increasing),
        help("rows must be sorted by time without duplicates")
    )]
    NonIncreasingTime {
        /// File (or cycle) name.
        file: String,
        /// 1-based line number of the offending row.
        line: usize,
        /// Time of the previous row.
        prev_s: f64,
        /// Time of this row.
        time_s: f64,
    },

    /// A speed below zero.
    #[error("{file}: line {line}: speed must not be negative, found {value} in column `{column}`")]
    #[diagnostic(code(emsc::cycle::csv::negative_speed))]
    NegativeSpeed {
        /// File (or cycle) name.
        file: String,
        /// 1-based line number.
        line: usize,
        /// Column name as in the header.
        column: String,
        /// The value as given (in the column's unit).
        value: f64,
    },

    /// A row no road vehicle can drive after the previous one (spacing, gap,
    /// speed or acceleration outside the bounds of docs/cycles.md).
    #[error("{file}: line {line}: {why}")]
    #[diagnostic(code(emsc::cycle::csv::implausible))]
    Implausible {
        /// File (or cycle) name.
        file: String,
        /// 1-based line number of the offending row.
        line: usize,
        /// What is out of bounds, with the bound.
        why: String,
    },

    /// Fewer than two data rows: no duration.
    #[error("{file}: too few data rows: found {found}, need at least 2")]
    #[diagnostic(code(emsc::cycle::csv::too_few_rows))]
    TooFewRows {
        /// File (or cycle) name.
        file: String,
        /// Number of data rows found.
        found: usize,
    },

    /// A resampling step that is not usable.
    #[error("time step dt = {dt_s} s is out of range: expected a finite value with 0 < dt <= {max_s} s")]
    #[diagnostic(code(emsc::cycle::dt_out_of_range), help("typical steps are 1.0, 0.1 or 0.01 s"))]
    DtOutOfRange {
        /// The step as given.
        dt_s: f64,
        /// The largest accepted step.
        max_s: f64,
    },

    /// Resampling would produce an unreasonably large grid.
    #[error("cycle `{name}`: {duration_s} s at dt = {dt_s} s is {} steps, more than the limit of {limit}", (.duration_s / .dt_s).round())]
    #[diagnostic(
        code(emsc::cycle::too_many_samples),
        help("the sampled cycle (and with --trace every step, ≈ 400 bytes a step) is kept in memory; use a larger --dt, or split the cycle or log into parts")
    )]
    TooManySamples {
        /// Cycle name.
        name: String,
        /// Cycle duration.
        duration_s: f64,
        /// Requested step.
        dt_s: f64,
        /// Maximum number of samples.
        limit: usize,
    },

    /// The cycle prescribes a gear the vehicle's gearbox does not have.
    #[error("cycle `{name}`: gear {gear} prescribed at {time_s} s, but the gearbox has {gears} gears")]
    #[diagnostic(
        code(emsc::cycle::gear_out_of_range),
        help("gears count from 1 (0 = not prescribed); check the cycle's `gear` column against the vehicle")
    )]
    GearOutOfRange {
        name: String,
        time_s: f64,
        gear: u8,
        gears: usize,
    },

    /// A `Cycle` value built in code violates the invariants.
    #[error("cycle `{name}` is invalid: {reason}")]
    #[diagnostic(code(emsc::cycle::invalid))]
    Invalid {
        /// Cycle name.
        name: String,
        /// What is wrong.
        reason: String,
    },
}

fn did_you_mean(suggestion: &Option<String>) -> String {
    match suggestion {
        Some(s) => format!(" (did you mean `{s}`?)"),
        None => String::new(),
    }
}
