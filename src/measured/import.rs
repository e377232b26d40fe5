//! Measured runs: CSV (optionally gzip-compressed) + column map → canonical
//! channels in SI units (battery power and current discharge positive),
//! resampled to the model step, power channels aligned to the speed trace.

use super::columns::{Channel, ChannelColumn, ColumnMap, PhaseTotals, Sign, UnitDef};

/// Length of the cross-validation blocks of a run without phases, s:
/// alternate blocks fit and judge.
pub const BLOCK_S: f64 = 60.0;
use std::collections::BTreeMap;
use std::io::Read;
use std::path::Path;

/// Longest gap between two logged samples: interpolating over a longer one
/// would invent the trace (a logger pause, a key-off).
pub const MAX_GAP_S: f64 = 600.0;

/// One measured run on the model time grid.
#[derive(Clone, Debug)]
pub struct Run {
    /// File stem (the run's name everywhere in the output).
    pub name: String,
    pub dt_s: f64,
    pub n: usize,
    pub channels: BTreeMap<Channel, Vec<f64>>,
    /// Shift applied to the power/fuel channels, s (positive: they lagged the speed).
    pub offset_s: f64,
    /// Key-off windows (soaks of the test procedure), run time in s.
    pub key_off: Vec<(f64, f64)>,
    /// First steps of the cross-validation blocks (alternate blocks fit and
    /// judge); empty: consecutive 60 s blocks. A run whose fuel or CO2 is
    /// known only per phase has its phases as blocks.
    pub blocks: Vec<usize>,
    /// Channels known only as totals per block (their steps are a spread).
    pub coarse: Vec<Channel>,
    /// Implausible values found on import (`plausibility`), one per channel.
    pub warnings: Vec<String>,
}

impl Run {
    pub fn get(&self, c: Channel) -> Option<&[f64]> {
        self.channels.get(&c).map(|v| v.as_slice())
    }
    pub fn has(&self, c: Channel) -> bool {
        self.channels.contains_key(&c)
    }
    /// The cross-validation blocks as step ranges covering the run.
    pub fn block_ranges(&self) -> Vec<(usize, usize)> {
        if self.blocks.is_empty() {
            let l = ((BLOCK_S / self.dt_s).round() as usize).max(1);
            (0..self.n).step_by(l).map(|a| (a, (a + l).min(self.n))).collect()
        } else {
            let mut out = Vec::with_capacity(self.blocks.len());
            for (i, &a) in self.blocks.iter().enumerate() {
                let b = self.blocks.get(i + 1).copied().unwrap_or(self.n).min(self.n);
                if b > a {
                    out.push((a, b));
                }
            }
            out
        }
    }
    /// Parity (0 even, 1 odd) of the block of every step.
    pub fn parities(&self) -> Vec<u8> {
        let mut p = vec![0u8; self.n];
        for (i, (a, b)) in self.block_ranges().into_iter().enumerate() {
            p[a..b].iter_mut().for_each(|x| *x = (i % 2) as u8);
        }
        p
    }
    pub fn is_coarse(&self, c: Channel) -> bool {
        self.coarse.contains(&c)
    }
    /// The part of the run from `from_s` to `to_s` (run time, s), named
    /// `stem@from-to` (`to_s` = ∞: to the end, named `stem@from-end`): e.g.
    /// the warm phases of a cold test as a base run.
    /// A coarse channel keeps only whole blocks, so a window must start and
    /// end on block boundaries when the run has one.
    pub fn window(&self, from_s: f64, to_s: f64) -> Result<Run, ImportError> {
        let a = (from_s / self.dt_s).round().max(0.0) as usize;
        let b = if to_s == f64::INFINITY {
            self.n
        } else {
            ((to_s / self.dt_s).round().max(0.0) as usize).min(self.n)
        };
        if !from_s.is_finite() || to_s.is_nan() || b < a + 3 {
            return Err(ImportError::ShortWindow {
                run: self.name.clone(),
                from_s,
                to_s,
            });
        }
        let starts = &self.blocks;
        if !self.coarse.is_empty() {
            let on_edge = |k: usize| k == self.n || starts.contains(&k);
            if !(on_edge(a) && on_edge(b)) {
                return Err(ImportError::WindowCutsPhase {
                    run: self.name.clone(),
                    from_s,
                    to_s,
                    starts: starts
                        .iter()
                        .map(|k| format!("{}", *k as f64 * self.dt_s))
                        .collect::<Vec<_>>()
                        .join(", "),
                });
            }
        }
        let blocks = starts.iter().filter(|&&k| k >= a && k < b).map(|k| k - a).collect();
        let t0 = a as f64 * self.dt_s;
        Ok(Run {
            name: if to_s == f64::INFINITY {
                format!("{}@{}-end", self.name, from_s)
            } else {
                format!("{}@{}-{}", self.name, from_s, to_s)
            },
            dt_s: self.dt_s,
            n: b - a,
            channels: self.channels.iter().map(|(c, v)| (*c, v[a..b].to_vec())).collect(),
            offset_s: self.offset_s,
            key_off: self
                .key_off
                .iter()
                .map(|&(x, y)| (x - t0, y - t0))
                .filter(|&(_, y)| y > 0.0)
                .collect(),
            blocks,
            coarse: self.coarse.clone(),
            warnings: self.warnings.clone(),
        })
    }
    /// The run on a grid `k` times coarser: each channel the mean of `k`
    /// consecutive steps (a total per block is kept), blocks and key-off
    /// windows carried over. `k` ≤ 1 is the run itself.
    pub fn decimated(&self, k: usize) -> Run {
        if k <= 1 {
            return self.clone();
        }
        let n = self.n / k;
        Run {
            name: self.name.clone(),
            dt_s: self.dt_s * k as f64,
            n,
            channels: self
                .channels
                .iter()
                .map(|(c, v)| {
                    (
                        *c,
                        (0..n)
                            .map(|i| v[i * k..(i + 1) * k].iter().sum::<f64>() / k as f64)
                            .collect(),
                    )
                })
                .collect(),
            offset_s: self.offset_s,
            key_off: self.key_off.clone(),
            blocks: self.blocks.iter().map(|b| b / k).filter(|&b| b < n).collect(),
            coarse: self.coarse.clone(),
            warnings: self.warnings.clone(),
        }
    }

    /// Mean of a channel (NaN when absent).
    pub fn mean(&self, c: Channel) -> f64 {
        self.get(c)
            .map(|v| v.iter().sum::<f64>() / v.len().max(1) as f64)
            .unwrap_or(f64::NAN)
    }
}

/// Plausible bounds of each channel in SI (outside: a warning on import),
/// with the display unit and its factor from SI.
fn plausible(c: Channel) -> Option<(f64, f64, &'static str, f64)> {
    Some(match c {
        Channel::Speed => (0.0, 300.0 / 3.6, "km/h", 3.6),
        Channel::FuelRate => (0.0, 15.0, "g/s", 1.0), // ≈ 70 l/h of gasoline
        Channel::Co2Rate => (0.0, 50.0, "g/s", 1.0),
        Channel::BatteryCurrent => (-2000.0, 2000.0, "A", 1.0),
        Channel::BatteryVoltage => (0.0, 1000.0, "V", 1.0),
        Channel::BatteryPower => (-500e3, 500e3, "kW", 1e-3),
        Channel::Soc | Channel::AccelPedal => (0.0, 1.0, "%", 100.0),
        Channel::EngineSpeed => (
            0.0,
            10000.0 * std::f64::consts::PI / 30.0,
            "rpm",
            30.0 / std::f64::consts::PI,
        ),
        Channel::CoolantTemp | Channel::BatteryTemp | Channel::CabinTemp => (-50.0, 150.0, "°C", 1.0),
        Channel::AmbientTemp => (-50.0, 60.0, "°C", 1.0),
        _ => return None,
    })
}

/// One warning per channel with a value outside its plausible bounds: the
/// run, the channel, the first such time and value, and how many steps.
/// A number for a message: one decimal, or in e-notation when huge or tiny.
fn short_number(x: f64) -> String {
    if x != 0.0 && !(1e-3..1e7).contains(&x.abs()) {
        format!("{x:.3e}")
    } else {
        format!("{x:.1}")
    }
}

fn plausibility(run: &Run) -> Vec<String> {
    let mut out = Vec::new();
    for (c, v) in &run.channels {
        let Some((lo, hi, unit, k)) = plausible(*c) else {
            continue;
        };
        let bad: Vec<usize> = (0..v.len()).filter(|&i| v[i] < lo || v[i] > hi).collect();
        if let Some(&i) = bad.first() {
            out.push(format!(
                "run `{}`: `{}` reads {} {unit} at {:.1} s, outside the plausible {:.0}..{:.0} {unit} ({} step{} out of {})",
                run.name,
                c.name(),
                short_number(v[i] * k),
                i as f64 * run.dt_s,
                lo * k,
                hi * k,
                bad.len(),
                if bad.len() == 1 { "" } else { "s" },
                v.len()
            ));
        }
    }
    out
}

/// The run name of a path: its file stem without `.csv`/`.gz`.
pub fn run_name(path: &Path) -> String {
    let f = path
        .file_name()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_default();
    let f = f.strip_suffix(".gz").unwrap_or(&f);
    let f = f.strip_suffix(".csv").unwrap_or(f);
    let f = f.strip_suffix(".mf4").or_else(|| f.strip_suffix(".mdf")).unwrap_or(f);
    f.to_string()
}

/// Why a measured file (or a window of a run) cannot be imported; each
/// names the file (line and column where there is one) or the run.
#[derive(Debug, thiserror::Error, miette::Diagnostic)]
#[diagnostic(code(emsc::gap::import))]
pub enum ImportError {
    #[error("{file}: cannot read: {source}")]
    Read { file: String, source: std::io::Error },
    #[error("{file}: MDF4: {reason}")]
    Mdf4 { file: String, reason: String },
    #[error("{file}: not a valid gzip text file: {source}")]
    Gzip { file: String, source: std::io::Error },
    #[error("{file}: not UTF-8 text: {source}")]
    Utf8 {
        file: String,
        source: std::string::FromUtf8Error,
    },
    #[error("model step {0} s is not positive")]
    Step(f64),
    #[error("{file}: empty file, expected a header line")]
    Empty { file: String },
    #[error("{file}:1: no column `{column}` (the column map `{dataset}` names it); the header has: {header}")]
    NoColumn {
        file: String,
        column: String,
        dataset: String,
        header: String,
    },
    #[error("{file}:{line}:{col}: column `{column}`: expected a number, found `{found}`")]
    NotANumber {
        file: String,
        line: usize,
        col: usize,
        column: String,
        found: String,
    },
    #[error("{file}:{line}:{col}: column `{column}`: expected a time, found an empty cell")]
    NoTime {
        file: String,
        line: usize,
        col: usize,
        column: String,
    },
    #[error("{file}:{line}:{col}: column `{column}`: time {t} s does not increase (previous {last} s)")]
    TimeNotIncreasing {
        file: String,
        line: usize,
        col: usize,
        column: String,
        t: f64,
        last: f64,
    },
    #[error("{file}:{line}:{col}: column `{column}`: time jumps from {last} s to {t} s, a gap longer than {limit_s} s; split the log around it with FILE@FROM:TO windows")]
    TimeGap {
        file: String,
        line: usize,
        col: usize,
        column: String,
        t: f64,
        last: f64,
        limit_s: f64,
    },
    #[error(
        "{file}: {duration_s} s at dt = {dt_s} s is more than {limit} steps; use a larger --dt or FILE@FROM:TO windows"
    )]
    TooLong {
        file: String,
        duration_s: f64,
        dt_s: f64,
        limit: usize,
    },
    #[error("{file}: channel `{channel}`: unit `{unit}` is not accepted")]
    Unit {
        file: String,
        channel: String,
        unit: String,
    },
    #[error("{file}: {rows} data rows; expected at least 3")]
    TooFewRows { file: String, rows: usize },
    #[error("{file}: channel `{channel}` has no valid value")]
    NoValidValue { file: String, channel: String },
    #[error("{file}: phase totals of `{channel}`: phase {index} (ends at {end_s} s) holds no sample")]
    EmptyPhase {
        file: String,
        channel: String,
        index: usize,
        end_s: f64,
    },
    #[error("{run}: window {from_s} .. {to_s} s holds fewer than 3 samples")]
    ShortWindow { run: String, from_s: f64, to_s: f64 },
    #[error(
        "{run}: window {from_s} .. {to_s} s cuts a phase of a channel known per phase (phases start at {starts} s)"
    )]
    WindowCutsPhase {
        run: String,
        from_s: f64,
        to_s: f64,
        starts: String,
    },
}

/// Read a text file, decompressing `.gz`.
pub fn read_text(path: &Path) -> Result<String, ImportError> {
    let file = || path.display().to_string();
    let bytes = std::fs::read(path).map_err(|source| ImportError::Read { file: file(), source })?;
    if path.extension().is_some_and(|e| e == "gz") {
        let mut s = String::new();
        flate2::read::GzDecoder::new(&bytes[..])
            .read_to_string(&mut s)
            .map_err(|source| ImportError::Gzip { file: file(), source })?;
        Ok(s)
    } else {
        String::from_utf8(bytes).map_err(|source| ImportError::Utf8 { file: file(), source })
    }
}

/// Import one file: CSV (`.csv`, `.csv.gz`) or MDF4 (`.mf4`, [`super::mdf4`]).
pub fn import(path: &Path, map: &ColumnMap, dt_s: f64) -> Result<Run, ImportError> {
    let text = if super::mdf4::is_mdf4(path) {
        super::mdf4::table(path, map)?
    } else {
        read_text(path)?
    };
    import_text(&run_name(path), &path.display().to_string(), &text, map, dt_s)
}

/// Import from text (`file` names it in errors).
pub fn import_text(name: &str, file: &str, text: &str, map: &ColumnMap, dt_s: f64) -> Result<Run, ImportError> {
    if !(dt_s.is_finite() && dt_s > 0.0) {
        return Err(ImportError::Step(dt_s));
    }
    let table = read_table(name, file, text, map)?;
    let (native, filled) = to_native(file, &table.entries, table.raw)?;
    let (t, totals, raw_spread) = (table.t, table.totals, table.raw_spread);
    // Resample to the model grid.
    let t0 = t[0];
    let dur = t[t.len() - 1] - t0;
    let steps = (dur / dt_s).floor();
    if steps.is_nan() || steps >= crate::cycle::MAX_SAMPLES as f64 {
        return Err(ImportError::TooLong {
            file: file.to_string(),
            duration_s: dur,
            dt_s,
            limit: crate::cycle::MAX_SAMPLES,
        });
    }
    let n = steps as usize + 1;
    let resample = |v: &[f64]| -> Vec<f64> {
        let mut out = Vec::with_capacity(n);
        let mut j = 0;
        for k in 0..n {
            let tk = t0 + k as f64 * dt_s;
            while j + 2 < t.len() && t[j + 1] < tk {
                j += 1;
            }
            let (ta, tb) = (t[j], t[j + 1]);
            let w = ((tk - ta) / (tb - ta)).clamp(0.0, 1.0);
            out.push(v[j] + w * (v[j + 1] - v[j]));
        }
        out
    };
    let mut channels = BTreeMap::new();
    for (c, v) in native {
        let mut out = resample(&v);
        if c == Channel::Speed {
            out.iter_mut().for_each(|x| *x = x.max(0.0));
        }
        channels.insert(c, out);
    }
    for rc in map.run_constants.iter().filter(|c| c.run == name) {
        let UnitDef { scale, offset, .. } = unit_def(rc.channel, &rc.unit, file)?;
        channels
            .entry(rc.channel)
            .or_insert_with(|| vec![rc.value * scale + offset; n]);
    }
    let mut run = Run {
        name: name.to_string(),
        dt_s,
        n,
        channels,
        offset_s: 0.0,
        key_off: map
            .key_off
            .iter()
            .filter(|k| k.run == name)
            .map(|k| (k.from_s - t0, k.to_s - t0))
            .collect(),
        blocks: Vec::new(),
        coarse: Vec::new(),
        warnings: Vec::new(),
    };
    // Battery power from current × voltage when it is not logged itself.
    if !run.has(Channel::BatteryPower) {
        if let (Some(i), Some(u)) = (run.get(Channel::BatteryCurrent), run.get(Channel::BatteryVoltage)) {
            let p: Vec<f64> = i.iter().zip(u).map(|(i, u)| i * u).collect();
            run.channels.insert(Channel::BatteryPower, p);
        }
    }
    if map.align_max_lag_s > 0.0 {
        align(&mut run, map.align_max_lag_s);
    }
    // Per-phase totals last: alignment must not move them across phase ends.
    let mut spread = raw_spread.into_iter();
    for p in totals {
        let weights = match &p.spread_by {
            Some(_) => {
                let v: Vec<f64> = spread.next().unwrap_or_default();
                resample(
                    &v.iter()
                        .map(|x| if x.is_finite() { x.max(0.0) } else { 0.0 })
                        .collect::<Vec<_>>(),
                )
            }
            None => vec![1.0; n],
        };
        let v = run.channels.get(&Channel::Speed).cloned().unwrap_or_default();
        let (series, starts) = spread_totals(file, p, &weights, &v, t0, dt_s)?;
        run.channels.insert(p.channel, series);
        run.coarse.push(p.channel);
        run.blocks = starts;
    }
    run.warnings = plausibility(&run);
    for f in filled {
        run.warnings.push(format!(
            "run `{name}`: `{}` has {} cell{} without a number (empty or `nan`; the first at {:.1} s), filled by linear interpolation",
            f.channel.name(),
            f.cells,
            if f.cells == 1 { "" } else { "s" },
            t.get(f.first_row).map(|x| x - t0).unwrap_or(f64::NAN)
        ));
    }
    Ok(run)
}

/// The columns of a measured file the map names, as read (before units and resampling).
struct RawTable<'m> {
    /// Time of each kept row, s.
    t: Vec<f64>,
    /// The map's channel entries found in the header, and their values per row.
    entries: Vec<&'m ChannelColumn>,
    raw: Vec<Vec<f64>>,
    /// This run's per-phase totals, and the raw columns that spread them.
    totals: Vec<&'m PhaseTotals>,
    raw_spread: Vec<Vec<f64>>,
}

/// Find the mapped columns in the header and read every data row.
fn read_table<'m>(name: &str, file: &str, text: &str, map: &'m ColumnMap) -> Result<RawTable<'m>, ImportError> {
    let file_s = || file.to_string();
    let mut lines = text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty());
    let (_, header) = lines.next().ok_or_else(|| ImportError::Empty { file: file_s() })?;
    let cols: Vec<&str> = header
        .split(map.delimiter)
        .map(|s| s.trim().trim_matches('"'))
        .collect();
    let find = |c: &str| -> Result<usize, ImportError> {
        cols.iter().position(|h| *h == c).ok_or_else(|| ImportError::NoColumn {
            file: file_s(),
            column: c.to_string(),
            dataset: map.dataset.clone(),
            header: cols.join(", "),
        })
    };
    let it = find(&map.time.column)?;
    let mut entries = Vec::new();
    // Per entry: its columns and their factors (one column with factor 1, or a sum).
    let mut idx: Vec<Vec<(usize, f64, &str)>> = Vec::new();
    for c in &map.channels {
        let terms: Vec<(&str, f64)> = if c.sum.is_empty() {
            vec![(c.column.as_str(), 1.0)]
        } else {
            c.sum.iter().map(|(col, f)| (col.as_str(), *f)).collect()
        };
        let found: Result<Vec<_>, _> = terms.iter().map(|&(col, f)| find(col).map(|i| (i, f, col))).collect();
        match found {
            Ok(t) => {
                idx.push(t);
                entries.push(c);
            }
            Err(_) if c.optional => {}
            Err(e) => return Err(e),
        }
    }
    // Columns that spread per-phase totals over time (read raw).
    let totals: Vec<&PhaseTotals> = map.phase_totals.iter().filter(|p| p.run == name).collect();
    let mut spread_idx = Vec::new();
    for p in &totals {
        if let Some(c) = &p.spread_by {
            spread_idx.push(find(c)?);
        }
    }
    let tscale = if map.time.unit == "ms" { 1e-3 } else { 1.0 };
    let mut t = Vec::new();
    let mut raw: Vec<Vec<f64>> = vec![Vec::new(); idx.len()];
    let mut raw_spread: Vec<Vec<f64>> = vec![Vec::new(); spread_idx.len()];
    for (ln, line) in lines {
        let f: Vec<&str> = line.split(map.delimiter).collect();
        let cell = |i: usize, what: &str| -> Result<f64, ImportError> {
            let s = f.get(i).map(|s| s.trim().trim_matches('"')).unwrap_or("");
            if s.is_empty() || s.eq_ignore_ascii_case("nan") {
                return Ok(f64::NAN);
            }
            s.parse::<f64>().map_err(|_| ImportError::NotANumber {
                file: file_s(),
                line: ln + 1,
                col: i + 1,
                column: what.to_string(),
                found: s.to_string(),
            })
        };
        let ti = cell(it, &map.time.column)? * tscale;
        if !ti.is_finite() {
            return Err(ImportError::NoTime {
                file: file_s(),
                line: ln + 1,
                col: it + 1,
                column: map.time.column.clone(),
            });
        }
        if ti < map.start_time_s {
            continue;
        }
        if let Some(&last) = t.last() {
            if ti - last > MAX_GAP_S {
                return Err(ImportError::TimeGap {
                    file: file_s(),
                    line: ln + 1,
                    col: it + 1,
                    column: map.time.column.clone(),
                    t: ti,
                    last,
                    limit_s: MAX_GAP_S,
                });
            }
            if ti <= last {
                return Err(ImportError::TimeNotIncreasing {
                    file: file_s(),
                    line: ln + 1,
                    col: it + 1,
                    column: map.time.column.clone(),
                    t: ti,
                    last,
                });
            }
        }
        t.push(ti);
        for (k, terms) in idx.iter().enumerate() {
            let mut v = 0.0;
            for &(i, f, col) in terms {
                v += f * cell(i, col)?;
            }
            raw[k].push(v);
        }
        for (k, &i) in spread_idx.iter().enumerate() {
            raw_spread[k].push(cell(i, cols[i])?);
        }
    }
    if t.len() < 3 {
        return Err(ImportError::TooFewRows {
            file: file_s(),
            rows: t.len(),
        });
    }
    Ok(RawTable {
        t,
        entries,
        raw,
        totals,
        raw_spread,
    })
}

/// The definition of `unit` for `channel` (`columns::parse` accepts no
/// other unit; a map built in code may).
fn unit_def(channel: Channel, unit: &str, file: &str) -> Result<UnitDef, ImportError> {
    channel.unit(unit).ok_or_else(|| ImportError::Unit {
        file: file.to_string(),
        channel: channel.name().to_string(),
        unit: unit.to_string(),
    })
}

/// Convert the raw columns to SI, summing entries of one channel, and fill
/// empty cells by linear interpolation (reported: they are not measured).
type Native = (BTreeMap<Channel, Vec<f64>>, Vec<Filled>);

fn to_native(file: &str, entries: &[&ChannelColumn], raw: Vec<Vec<f64>>) -> Result<Native, ImportError> {
    let file_s = || file.to_string();
    // Convert, sum entries of one channel.
    let mut native: BTreeMap<Channel, Vec<f64>> = BTreeMap::new();
    for (c, v) in entries.iter().zip(raw) {
        let def = unit_def(c.channel, &c.unit, file)?;
        let UnitDef {
            scale, offset, volume, ..
        } = def;
        // A volume flow in cm³/s times g/cm³ is g/s (`columns::parse` requires the density).
        let dens = c.density_g_per_cm3.unwrap_or(1.0);
        let grade_pct = c.channel == Channel::Grade && def.name == "%";
        let sign = if c.sign == Sign::Opposite { -1.0 } else { 1.0 };
        let conv: Vec<f64> = v
            .into_iter()
            .map(|x| {
                let y = if grade_pct {
                    (x * 0.01).atan()
                } else {
                    x * scale + offset
                };
                let y = if volume { y * dens } else { y };
                sign * y
            })
            .collect();
        match native.get_mut(&c.channel) {
            // A sum with an empty term is unknown there (filled below), not the other terms alone.
            Some(acc) => acc.iter_mut().zip(conv).for_each(|(a, b)| *a += b),
            None => {
                native.insert(c.channel, conv);
            }
        }
    }
    let mut filled = Vec::new();
    for (c, v) in native.iter_mut() {
        let empty: Vec<usize> = (0..v.len()).filter(|&i| !v[i].is_finite()).collect();
        if !fill_gaps(v) {
            return Err(ImportError::NoValidValue {
                file: file_s(),
                channel: c.name().to_string(),
            });
        }
        if let Some(&first) = empty.first() {
            filled.push(Filled {
                channel: *c,
                cells: empty.len(),
                first_row: first,
            });
        }
    }
    Ok((native, filled))
}

/// Empty or NaN cells of one channel, filled by interpolation on import.
struct Filled {
    channel: Channel,
    cells: usize,
    /// Data row of the first one (0 = the first row after the header).
    first_row: usize,
}

/// A rate series (g/s) from per-phase totals: each phase's total (g, or g/km
/// × the phase's distance from the speed `v`, m/s) spread over its steps in
/// proportion to `weights` (evenly where they sum to zero), so that the
/// series integrates to every phase's total exactly.
/// Also returns the first step of every phase.
fn spread_totals(
    file: &str,
    p: &PhaseTotals,
    weights: &[f64],
    v: &[f64],
    t0: f64,
    dt_s: f64,
) -> Result<(Vec<f64>, Vec<usize>), ImportError> {
    let n = weights.len();
    let mut out = vec![0.0; n];
    let mut starts = Vec::with_capacity(p.phases.len());
    let mut k0 = 0usize;
    for (i, ph) in p.phases.iter().enumerate() {
        let k1 = if i + 1 == p.phases.len() {
            n
        } else {
            (((ph.end_s - t0) / dt_s).round().max(0.0) as usize).min(n)
        };
        if k1 <= k0 {
            return Err(ImportError::EmptyPhase {
                file: file.to_string(),
                channel: p.channel.name().to_string(),
                index: i,
                end_s: ph.end_s,
            });
        }
        starts.push(k0);
        let total_g = if p.unit == "g/km" {
            ph.value * v.get(k0..k1).map(|s| s.iter().sum::<f64>()).unwrap_or(0.0) * dt_s / 1000.0
        } else {
            ph.value
        };
        let wsum: f64 = weights[k0..k1].iter().sum();
        for k in k0..k1 {
            let share = if wsum > 0.0 {
                weights[k] / wsum
            } else {
                1.0 / (k1 - k0) as f64
            };
            out[k] = total_g * share / dt_s;
        }
        k0 = k1;
    }
    Ok((out, starts))
}

/// Replace NaN by linear interpolation (ends: nearest). False when all NaN.
fn fill_gaps(v: &mut [f64]) -> bool {
    let valid: Vec<usize> = (0..v.len()).filter(|&i| v[i].is_finite()).collect();
    let Some(&first) = valid.first() else {
        return false;
    };
    let last = *valid.last().expect("non-empty");
    for i in 0..first {
        v[i] = v[first];
    }
    for i in last + 1..v.len() {
        v[i] = v[last];
    }
    for w in valid.windows(2) {
        let (a, b) = (w[0], w[1]);
        for i in a + 1..b {
            v[i] = v[a] + (v[b] - v[a]) * (i - a) as f64 / (b - a) as f64;
        }
    }
    true
}

/// Channels shifted by the alignment (those driven by the powertrain).
const SHIFTED: [Channel; 5] = [
    Channel::BatteryPower,
    Channel::BatteryCurrent,
    Channel::FuelRate,
    Channel::Co2Rate,
    Channel::MotorTorque,
];

/// A proxy of the tractive power from the speed alone (W per kg).
pub fn tractive_proxy(v: &[f64], dt: f64) -> Vec<f64> {
    let n = v.len();
    (0..n)
        .map(|k| {
            let a = (v[(k + 1).min(n - 1)] - v[k.saturating_sub(1)]) / (dt * 2.0);
            v[k] * (1.03 * a + 0.1 + 3e-4 * v[k] * v[k])
        })
        .collect()
}

/// Pearson correlation of `a[k]` with `b[k + lag]` over the overlap.
pub fn lagged_corr(a: &[f64], b: &[f64], lag: isize) -> f64 {
    let n = a.len().min(b.len()) as isize;
    let (mut sa, mut sb, mut saa, mut sbb, mut sab, mut m) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    for k in 0..n {
        let j = k + lag;
        if j < 0 || j >= n {
            continue;
        }
        let (x, y) = (a[k as usize], b[j as usize]);
        sa += x;
        sb += y;
        saa += x * x;
        sbb += y * y;
        sab += x * y;
        m += 1.0;
    }
    if m < 3.0 {
        return 0.0;
    }
    let cov = sab / m - sa / m * sb / m;
    let va = saa / m - (sa / m).powi(2);
    let vb = sbb / m - (sb / m).powi(2);
    if va <= 0.0 || vb <= 0.0 {
        0.0
    } else {
        cov / (va * vb).sqrt()
    }
}

/// Estimate the lag of the power channel behind the speed trace by
/// cross-correlation with the tractive-power proxy, and remove it.
fn align(run: &mut Run, max_lag_s: f64) {
    let Some(v) = run.get(Channel::Speed) else {
        return;
    };
    let reference = match (run.get(Channel::BatteryPower), run.get(Channel::FuelRate)) {
        (Some(p), _) => p.to_vec(),
        (None, Some(f)) => f.to_vec(),
        _ => return,
    };
    let proxy = tractive_proxy(v, run.dt_s);
    let max = (max_lag_s / run.dt_s).round() as isize;
    let mut best = (0isize, lagged_corr(&proxy, &reference, 0));
    for lag in -max..=max {
        let c = lagged_corr(&proxy, &reference, lag);
        if c > best.1 + 1e-9 {
            best = (lag, c);
        }
    }
    let lag = best.0;
    if lag == 0 {
        return;
    }
    for c in SHIFTED {
        if let Some(x) = run.channels.get_mut(&c) {
            let n = x.len() as isize;
            let src = x.clone();
            for k in 0..n {
                x[k as usize] = src[(k + lag).clamp(0, n - 1) as usize];
            }
        }
    }
    run.offset_s = lag as f64 * run.dt_s;
}
