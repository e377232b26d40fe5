//! CSV import of drive cycles.
//!
//! Format (see `docs/cycles.md`):
//!
//! * a header row naming the columns (case-insensitive); blank lines and
//!   lines starting with `#` are skipped; the delimiter is `,` (or `;` / tab
//!   when the header has no comma — then a decimal comma is accepted too);
//! * required: time (`time_s`, `time`, `t_s`) and speed (`speed_kmh`,
//!   `speed`, `v_kmh` in km/h, or `speed_mps`, `v_mps` in m/s);
//! * optional: `grade_rad`, or `grade_pct` (angle = atan(pct/100)), or
//!   `elevation_m` / `altitude_m` (grade derived, see [`super::grade`]);
//!   `gear` (integer, 0 = not prescribed); `phase` (name; consecutive equal
//!   names form a phase, an empty cell continues the current phase);
//! * extra columns are ignored; time may be irregular and is shifted to
//!   start at 0.

use super::grade::grade_from_elevation;
use super::{Cycle, CycleError, Phase, KMH_PER_MPS};

const TIME_NAMES: &[&str] = &["time_s", "time", "t_s"];
const SPEED_KMH_NAMES: &[&str] = &["speed_kmh", "speed", "v_kmh"];
const SPEED_MPS_NAMES: &[&str] = &["speed_mps", "v_mps"];
const GRADE_RAD_NAMES: &[&str] = &["grade_rad"];
const GRADE_PCT_NAMES: &[&str] = &["grade_pct", "grade_percent"];
const ELEVATION_NAMES: &[&str] = &["elevation_m", "altitude_m", "elevation", "altitude"];
const GEAR_NAMES: &[&str] = &["gear"];
const PHASE_NAMES: &[&str] = &["phase"];

/// The numeric columns an MDF4 cycle is searched for (the time is the
/// speed channel's master), speed first: its group sets the time base.
pub(super) const MDF4_NAMES: &[&str] = &[
    "speed_kmh",
    "speed",
    "v_kmh",
    "speed_mps",
    "v_mps",
    "grade_rad",
    "grade_pct",
    "grade_percent",
    "elevation_m",
    "altitude_m",
    "elevation",
    "altitude",
    "gear",
];

/// Longest excerpt of a bad field quoted in an error.
const MAX_QUOTE: usize = 40;

/// How the speed column is expressed.
#[derive(Clone, Copy)]
enum SpeedUnit {
    Kmh,
    Mps,
}

/// How the grade is given.
#[derive(Clone, Copy)]
enum GradeSource {
    Rad(usize),
    Pct(usize),
    Elevation(usize),
}

/// Parses a drive cycle from CSV text. `name` is used as the cycle name and
/// in error messages. Pure: no filesystem access.
pub fn parse_csv(name: &str, text: &str) -> Result<Cycle, CycleError> {
    let file = name.to_string();
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l)).filter(|(_, l)| {
        let t = l.trim();
        !t.is_empty() && !t.starts_with('#')
    });

    let Some((_, header_line)) = lines.next() else {
        return Err(CycleError::Empty { file });
    };
    let Layout {
        delim,
        decimal_comma,
        header,
        time_col,
        speed_col,
        unit,
        grade_src,
        gear_col,
        phase_col,
    } = layout(&file, header_line)?;

    let mut time = Vec::new();
    let mut speed = Vec::new();
    let mut grade_raw = Vec::new();
    let mut gear = Vec::new();
    let mut phase_names: Vec<(String, f64)> = Vec::new();

    for (line, raw) in lines {
        let fields = split_fields(raw, delim);
        let ctx = Row {
            file: &file,
            line,
            header: &header,
            fields: &fields,
            decimal_comma,
        };
        let t = ctx.number(time_col)?;
        if let Some(&prev) = time.last() {
            if t <= prev {
                return Err(CycleError::NonIncreasingTime {
                    file,
                    line,
                    prev_s: prev,
                    time_s: t,
                });
            }
        }
        let v = ctx.number(speed_col)?;
        if v < 0.0 {
            return Err(CycleError::NegativeSpeed {
                file,
                line,
                column: header[speed_col].clone(),
                value: v,
            });
        }
        let v_mps = match unit {
            SpeedUnit::Kmh => v / KMH_PER_MPS,
            SpeedUnit::Mps => v,
        };
        let prev = time.last().copied().zip(speed.last().copied());
        if let Some(why) = implausible(prev, t, v_mps) {
            return Err(CycleError::Implausible { file, line, why });
        }
        time.push(t);
        speed.push(v_mps);
        match grade_src {
            Some(GradeSource::Rad(c)) => {
                let g = ctx.number(c)?;
                if g.abs() >= std::f64::consts::FRAC_PI_2 {
                    return Err(ctx.bad(c, "a road angle in rad between -π/2 and π/2"));
                }
                grade_raw.push(g);
            }
            Some(GradeSource::Pct(c)) => grade_raw.push((ctx.number(c)? / 100.0).atan()),
            Some(GradeSource::Elevation(c)) => grade_raw.push(ctx.number(c)?),
            None => {}
        }
        if let Some(c) = gear_col {
            gear.push(ctx.gear(c)?);
        }
        if let Some(c) = phase_col {
            let p = ctx.field(c)?.trim();
            let continues = p.is_empty() || phase_names.last().is_some_and(|(n, _)| n == p);
            if !continues || phase_names.is_empty() {
                let p = if p.is_empty() { "(unnamed)" } else { p };
                phase_names.push((p.to_string(), t));
            }
        }
    }

    if time.len() < 2 {
        return Err(CycleError::TooFewRows {
            file,
            found: time.len(),
        });
    }
    let t0 = time[0];
    for t in &mut time {
        *t -= t0;
    }
    let grade = match grade_src {
        None => vec![0.0; time.len()],
        Some(GradeSource::Elevation(_)) => grade_from_elevation(&time, &speed, &grade_raw),
        Some(_) => grade_raw,
    };
    let end = time[time.len() - 1];
    let phases = if phase_names.is_empty() {
        vec![Phase::new(name, 0.0, end)]
    } else {
        let starts: Vec<f64> = phase_names.iter().map(|(_, t)| t - t0).collect();
        phase_names
            .iter()
            .enumerate()
            .map(|(i, (n, _))| {
                let start = if i == 0 { 0.0 } else { starts[i] };
                let stop = starts.get(i + 1).copied().unwrap_or(end);
                Phase::new(n.clone(), start, stop)
            })
            .collect()
    };
    let cycle = Cycle {
        name: name.to_string(),
        time_s: time,
        speed_mps: speed,
        grade_rad: grade,
        gear: gear_col.map(|_| gear),
        phases,
        key_off: Vec::new(),
    };
    cycle.validate()?;
    Ok(cycle)
}

/// What the header row says: the delimiter and where each column is.
struct Layout {
    delim: char,
    decimal_comma: bool,
    header: Vec<String>,
    time_col: usize,
    speed_col: usize,
    unit: SpeedUnit,
    grade_src: Option<GradeSource>,
    gear_col: Option<usize>,
    phase_col: Option<usize>,
}

/// Find the delimiter and the known columns in the header row.
fn layout(file: &str, header_line: &str) -> Result<Layout, CycleError> {
    let delim = if header_line.contains(',') {
        ','
    } else if header_line.contains(';') {
        ';'
    } else if header_line.contains('\t') {
        '\t'
    } else {
        ','
    };
    let decimal_comma = delim != ',';
    let header: Vec<String> = split_fields(header_line, delim);
    let norm: Vec<String> = header.iter().map(|h| h.to_ascii_lowercase()).collect();
    let find = |names: &[&str]| -> Option<usize> { names.iter().find_map(|n| norm.iter().position(|h| h == n)) };
    let found_header = || {
        if header.iter().all(|h| h.is_empty()) {
            "(empty)".to_string()
        } else {
            header.iter().map(|h| format!("`{h}`")).collect::<Vec<_>>().join(", ")
        }
    };

    let time_col = find(TIME_NAMES).ok_or_else(|| CycleError::MissingColumn {
        file: file.to_string(),
        column: "time_s",
        accepted: "`time`, `t_s`",
        found: found_header(),
    })?;
    let (speed_col, unit) = match (find(SPEED_KMH_NAMES), find(SPEED_MPS_NAMES)) {
        (Some(c), _) => (c, SpeedUnit::Kmh),
        (None, Some(c)) => (c, SpeedUnit::Mps),
        (None, None) => {
            return Err(CycleError::MissingColumn {
                file: file.to_string(),
                column: "speed_kmh",
                accepted: "`speed`, `v_kmh` (km/h) or `speed_mps`, `v_mps` (m/s)",
                found: found_header(),
            })
        }
    };
    let grade_src = if let Some(c) = find(GRADE_RAD_NAMES) {
        Some(GradeSource::Rad(c))
    } else if let Some(c) = find(GRADE_PCT_NAMES) {
        Some(GradeSource::Pct(c))
    } else {
        find(ELEVATION_NAMES).map(GradeSource::Elevation)
    };
    let gear_col = find(GEAR_NAMES);
    let phase_col = find(PHASE_NAMES);
    Ok(Layout {
        delim,
        decimal_comma,
        header,
        time_col,
        speed_col,
        unit,
        grade_src,
        gear_col,
        phase_col,
    })
}

/// One data row being read, for error context.
struct Row<'a> {
    file: &'a str,
    line: usize,
    header: &'a [String],
    fields: &'a [String],
    decimal_comma: bool,
}

impl Row<'_> {
    fn field(&self, col: usize) -> Result<&str, CycleError> {
        self.fields
            .get(col)
            .map(String::as_str)
            .ok_or_else(|| CycleError::ShortRow {
                file: self.file.to_string(),
                line: self.line,
                column: self.header[col].clone(),
                col_no: col + 1,
                fields: self.fields.len(),
            })
    }

    fn bad(&self, col: usize, expected: &'static str) -> CycleError {
        let found = self.fields.get(col).map(String::as_str).unwrap_or("");
        CycleError::BadValue {
            file: self.file.to_string(),
            line: self.line,
            column: self.header[col].clone(),
            col_no: col + 1,
            expected,
            found: shorten(found),
        }
    }

    fn number(&self, col: usize) -> Result<f64, CycleError> {
        let s = self.field(col)?;
        let parsed = if self.decimal_comma && s.contains(',') {
            s.replace(',', ".").parse::<f64>()
        } else {
            s.parse::<f64>()
        };
        match parsed {
            Ok(x) if x.is_finite() => Ok(x),
            Ok(_) => Err(self.bad(col, "a finite number")),
            Err(_) => Err(self.bad(col, "a number")),
        }
    }

    fn gear(&self, col: usize) -> Result<u8, CycleError> {
        const EXPECTED: &str = "a gear number (integer 0..=255, 0 = not prescribed)";
        let s = self.field(col)?;
        match s.parse::<f64>() {
            Ok(x) if x.fract() == 0.0 && (0.0..=255.0).contains(&x) => Ok(x as u8),
            _ => Err(self.bad(col, EXPECTED)),
        }
    }
}

/// Splits one CSV line into trimmed fields; `"` quotes (with `""` escapes)
/// are honoured, an unterminated quote runs to the end of the line.
fn split_fields(line: &str, delim: char) -> Vec<String> {
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut in_quotes = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        if in_quotes {
            if c == '"' {
                if chars.peek() == Some(&'"') {
                    cur.push('"');
                    chars.next();
                } else {
                    in_quotes = false;
                }
            } else {
                cur.push(c);
            }
        } else if c == '"' && cur.trim().is_empty() {
            cur.clear();
            in_quotes = true;
        } else if c == delim {
            out.push(cur.trim().to_string());
            cur.clear();
        } else {
            cur.push(c);
        }
    }
    out.push(cur.trim().to_string());
    out
}

fn shorten(s: &str) -> String {
    if s.chars().count() <= MAX_QUOTE {
        s.to_string()
    } else {
        let mut t: String = s.chars().take(MAX_QUOTE).collect();
        t.push('…');
        t
    }
}

/// Rows closer than this are refused: the step would be below the model's 1 ms.
pub const MIN_SPACING_S: f64 = 1e-3;
/// Longest gap between two rows; longer ones are refused (interpolating over
/// them invents a trace).
pub const MAX_GAP_S: f64 = 600.0;
/// Highest speed a road vehicle's cycle may ask for.
pub const MAX_SPEED_KMH: f64 = 400.0;
/// Largest acceleration or deceleration between two rows (1.5 g).
pub const MAX_ACCEL_MPS2: f64 = 15.0;

/// Why a row (time `t`, speed `v` in m/s) cannot follow the previous one, if it cannot.
fn implausible(prev: Option<(f64, f64)>, t: f64, v: f64) -> Option<String> {
    if v * KMH_PER_MPS > MAX_SPEED_KMH {
        return Some(format!(
            "speed {:.1} km/h is above the {MAX_SPEED_KMH} km/h a road vehicle's cycle may ask for",
            v * KMH_PER_MPS
        ));
    }
    let (t0, v0) = prev?;
    let dt = t - t0;
    if dt < MIN_SPACING_S {
        return Some(format!(
            "{t} s follows {t0} s by {dt:e} s, less than the {MIN_SPACING_S} s the model can resolve"
        ));
    }
    if dt > MAX_GAP_S {
        return Some(format!(
            "{t} s follows {t0} s: a gap of {dt} s, more than {MAX_GAP_S} s (split the cycle, or write the standstill out as rows)"
        ));
    }
    let a = (v - v0) / dt;
    if a.abs() > MAX_ACCEL_MPS2 {
        return Some(format!(
            "speed changes by {:.1} km/h in {dt:.3} s ({a:.1} m/s²), more than ±{MAX_ACCEL_MPS2} m/s²",
            (v - v0) * KMH_PER_MPS
        ));
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn split() {
        assert_eq!(split_fields("a, b ,c", ','), ["a", "b", "c"]);
        assert_eq!(
            split_fields("\"x,y\",\"he said \"\"hi\"\"\"", ','),
            ["x,y", "he said \"hi\""]
        );
        assert_eq!(split_fields("\"open", ','), ["open"]);
        assert_eq!(split_fields("", ','), [""]);
    }

    #[test]
    fn minimal_and_shift() {
        let c = parse_csv("m", "t_s,v_kmh\n5,0\n6,36\n7,36\n").unwrap();
        assert_eq!(c.time_s, vec![0.0, 1.0, 2.0]);
        assert!((c.speed_mps[1] - 10.0).abs() < 1e-12);
        assert_eq!(c.phases, vec![Phase::new("m", 0.0, 2.0)]);
        assert!(c.gear.is_none());
    }

    #[test]
    fn semicolon_decimal_comma() {
        let c = parse_csv("s", "time;speed\n0;0\n1;3,6\n").unwrap();
        assert!((c.speed_mps[1] - 1.0).abs() < 1e-12);
    }

    #[test]
    fn speed_mps_and_grade_pct() {
        let c = parse_csv(
            "x",
            "# comment\n\ntime_s,speed_mps,grade_pct,junk\n0,1,10,a\n1,2,-5,b\n",
        )
        .unwrap();
        assert_eq!(c.speed_mps, vec![1.0, 2.0]);
        assert!((c.grade_rad[0] - 0.1f64.atan()).abs() < 1e-15);
        assert!((c.grade_rad[1] + 0.05f64.atan()).abs() < 1e-15);
    }

    #[test]
    fn phases_from_column() {
        let c = parse_csv("p", "time_s,speed_kmh,phase\n0,0,A\n1,1,A\n2,2,\n3,3,B\n4,4,B\n5,5,A\n").unwrap();
        let names: Vec<_> = c.phases.iter().map(|p| p.name.as_str()).collect();
        assert_eq!(names, ["A", "B", "A"]);
        assert_eq!(c.phases[0].end_s, 3.0);
        assert_eq!(c.phases[1].end_s, 5.0);
        assert_eq!(c.phases[2].end_s, 5.0);
        c.validate().unwrap();
    }
}
