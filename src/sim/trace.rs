//! The per-step trace: one preallocated `f64` column per signal, and a CSV
//! writer whose header names carry units.
//!
//! The first columns are fixed (scripts rely on them): `time_s,
//! target_speed_kmh, speed_kmh, grade_pct, gear, wheel_torque_req_nm,
//! engine_on, engine_speed_rpm, engine_torque_nm, coolant_temp_c,
//! motor_torque_nm` (or `p0_torque_nm, p2_torque_nm` for a vehicle with both
//! machines), `battery_current_a, battery_voltage_v, battery_power_w,
//! battery_energy_used_kwh, soc_pct, fuel_rate_gps, co2_rate_gps, mode`, then
//! the others; then the four `p4_…` columns, only for a vehicle with a P4
//! e-axle, and the four `p3_…` columns, only for one with a P3 machine.
//! `mode` is written as its name.

use crate::hcu::Mode;
use std::io::{self, Write};

/// Column indices.
pub mod col {
    pub const TIME_S: usize = 0;
    pub const TARGET_SPEED_KMH: usize = 1;
    pub const SPEED_KMH: usize = 2;
    pub const GRADE_PCT: usize = 3;
    pub const GEAR: usize = 4;
    pub const WHEEL_TORQUE_REQ_NM: usize = 5;
    pub const ENGINE_ON: usize = 6;
    pub const ENGINE_SPEED_RPM: usize = 7;
    pub const ENGINE_TORQUE_NM: usize = 8;
    pub const COOLANT_TEMP_C: usize = 9;
    pub const P0_TORQUE_NM: usize = 10;
    pub const P2_TORQUE_NM: usize = 11;
    pub const BATTERY_CURRENT_A: usize = 12;
    pub const BATTERY_VOLTAGE_V: usize = 13;
    pub const BATTERY_POWER_W: usize = 14;
    pub const BATTERY_ENERGY_USED_KWH: usize = 15;
    pub const SOC_PCT: usize = 16;
    pub const FUEL_RATE_GPS: usize = 17;
    pub const CO2_RATE_GPS: usize = 18;
    pub const MODE: usize = 19;
    pub const WHEEL_TORQUE_NM: usize = 20;
    pub const FRICTION_BRAKE_TORQUE_NM: usize = 21;
    pub const PEDAL: usize = 22;
    pub const BRAKE_PEDAL: usize = 23;
    pub const CLUTCH_CLOSED: usize = 24;
    pub const ENGINE_CRANKING: usize = 25;
    pub const P0_SPEED_RPM: usize = 26;
    pub const P2_SPEED_RPM: usize = 27;
    pub const P0_ELEC_POWER_W: usize = 28;
    pub const P2_ELEC_POWER_W: usize = 29;
    pub const BATTERY_OCV_V: usize = 30;
    pub const BATTERY_R_OHM: usize = 31;
    pub const BATTERY_LOSS_W: usize = 32;
    pub const BATTERY_TEMP_C: usize = 33;
    pub const SOC_TRUE_PCT: usize = 34;
    pub const BATTERY_P_DIS_MAX_W: usize = 35;
    pub const BATTERY_P_CHG_MAX_W: usize = 36;
    pub const ACCEL_MPS2: usize = 37;
    pub const DISTANCE_M: usize = 38;
    pub const BLOCK_TEMP_C: usize = 39;
    pub const OIL_TEMP_C: usize = 40;
    pub const TC_LOCKED: usize = 41;
    pub const SHIFT_FACTOR: usize = 42;
    pub const ENGINE_REQ_TORQUE_NM: usize = 43;
    pub const P0_REQ_TORQUE_NM: usize = 44;
    pub const P2_REQ_TORQUE_NM: usize = 45;
    pub const P4_TORQUE_NM: usize = 46;
    pub const P4_SPEED_RPM: usize = 47;
    pub const P4_ELEC_POWER_W: usize = 48;
    pub const P4_REQ_TORQUE_NM: usize = 49;
    pub const P3_TORQUE_NM: usize = 50;
    pub const P3_SPEED_RPM: usize = 51;
    pub const P3_ELEC_POWER_W: usize = 52;
    pub const P3_REQ_TORQUE_NM: usize = 53;
    pub const N: usize = 54;
    /// The first P4 column: a vehicle without an e-axle shows none of the four from here.
    pub const FIRST_P4: usize = P4_TORQUE_NM;
    /// The first P3 column: a vehicle without a P3 shows none from here.
    pub const FIRST_P3: usize = P3_TORQUE_NM;
}

/// Header names, in column order (`p0_torque_nm`/`p2_torque_nm` are renamed
/// `motor_torque_nm` by the writer for a single-machine vehicle).
pub const NAMES: [&str; col::N] = [
    "time_s",
    "target_speed_kmh",
    "speed_kmh",
    "grade_pct",
    "gear",
    "wheel_torque_req_nm",
    "engine_on",
    "engine_speed_rpm",
    "engine_torque_nm",
    "coolant_temp_c",
    "p0_torque_nm",
    "p2_torque_nm",
    "battery_current_a",
    "battery_voltage_v",
    "battery_power_w",
    "battery_energy_used_kwh",
    "soc_pct",
    "fuel_rate_gps",
    "co2_rate_gps",
    "mode",
    "wheel_torque_nm",
    "friction_brake_torque_nm",
    "pedal",
    "brake_pedal",
    "clutch_closed",
    "engine_cranking",
    "p0_speed_rpm",
    "p2_speed_rpm",
    "p0_elec_power_w",
    "p2_elec_power_w",
    "battery_ocv_v",
    "battery_r_ohm",
    "battery_loss_w",
    "battery_temp_c",
    "soc_true_pct",
    "battery_p_dis_max_w",
    "battery_p_chg_max_w",
    "accel_mps2",
    "distance_m",
    "block_temp_c",
    "oil_temp_c",
    "tc_locked",
    "shift_factor",
    "engine_torque_req_nm",
    "p0_torque_req_nm",
    "p2_torque_req_nm",
    "p4_torque_nm",
    "p4_speed_rpm",
    "p4_elec_power_w",
    "p4_torque_req_nm",
    "p3_torque_nm",
    "p3_speed_rpm",
    "p3_elec_power_w",
    "p3_torque_req_nm",
];

/// Each column's unit, in [`NAMES`] order, as `docs/outputs.md` gives it
/// (`0/1` a flag, `0–1` a fraction, `–` a count, `name` the mode's name).
pub const UNITS: [&str; col::N] = [
    "s", "km/h", "km/h", "%", "–", "N·m", "0/1", "rpm", "N·m", "°C", "N·m", "N·m", "A", "V", "W", "kWh", "%", "g/s",
    "g/s", "name", "N·m", "N·m", "0–1", "0–1", "0/1", "0/1", "rpm", "rpm", "W", "W", "V", "Ω", "W", "°C", "%", "W",
    "W", "m/s²", "m", "°C", "°C", "0/1", "0–1", "N·m", "N·m", "N·m", "N·m", "rpm", "W", "N·m", "N·m", "rpm", "W",
    "N·m",
];

/// Which machine columns a vehicle shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MachineColumns {
    pub pair: MachinePair,
    /// A P3 machine: the `p3_…` columns are written.
    pub p3: bool,
    /// A P4 e-axle: the `p4_…` columns are written.
    pub p4: bool,
}

/// The machines on the engine and gearbox side.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MachinePair {
    /// One (or no) machine: `motor_torque_nm` holds it.
    Single { p2: bool },
    /// P0 and P2: `p0_torque_nm`, `p2_torque_nm`.
    Both,
}

impl MachineColumns {
    /// Whether column `c` is written (the P4 columns only with an e-axle,
    /// the P3 columns only with a P3).
    fn shows(self, c: usize) -> bool {
        if c >= col::FIRST_P3 {
            self.p3
        } else {
            c < col::FIRST_P4 || self.p4
        }
    }
}

/// One step's values, in column order.
pub type Row = [f64; col::N];

#[derive(Clone, Debug, PartialEq)]
pub struct Trace {
    pub n: usize,
    pub machines: MachineColumns,
    /// Column-major: column `c` is `data[c * n..(c + 1) * n]` (one allocation).
    data: Vec<f64>,
}

impl Default for Trace {
    /// An empty trace (no steps), e.g. a buffer to hand to [`super::Simulation::with_trace`].
    fn default() -> Self {
        Trace::new(
            0,
            MachineColumns {
                pair: MachinePair::Single { p2: true },
                p3: false,
                p4: false,
            },
        )
    }
}

impl Trace {
    /// All columns allocated (zeroed) for `n` steps.
    pub fn new(n: usize, machines: MachineColumns) -> Trace {
        Trace {
            n,
            machines,
            data: vec![0.0; col::N * n],
        }
    }

    /// Reshape for `n` steps, keeping the allocation when it is large enough
    /// (a re-run then writes into memory that is already mapped). Values are
    /// left as they were: the step loop overwrites every row it runs.
    pub fn reshape(&mut self, n: usize, machines: MachineColumns) {
        if self.data.capacity() < col::N * n {
            // Fresh zeroed pages (calloc) beat growing and zero-filling.
            *self = Trace::new(n, machines);
            return;
        }
        self.n = n;
        self.machines = machines;
        self.data.resize(col::N * n, 0.0);
    }

    /// Zero every value.
    pub fn clear(&mut self) {
        self.data.fill(0.0);
    }

    #[inline]
    pub fn set(&mut self, c: usize, k: usize, x: f64) {
        self.data[c * self.n + k] = x;
    }

    /// Write row `k`: one store per column (the step loop's hot path).
    #[inline]
    pub fn set_row(&mut self, k: usize, row: &Row) {
        let n = self.n;
        assert!(k < n && self.data.len() == col::N * n);
        let p = self.data.as_mut_ptr();
        for (c, x) in row.iter().enumerate() {
            // SAFETY: c < N and k < n (asserted), so c·n + k < N·n = data.len().
            // (Checked indexing costs 4-5 instructions per column, ~8 % of a step.)
            unsafe { *p.add(c * n + k) = *x };
        }
    }

    pub fn column(&self, c: usize) -> &[f64] {
        &self.data[c * self.n..(c + 1) * self.n]
    }

    /// A column by header name (including `motor_torque_nm`).
    pub fn by_name(&self, name: &str) -> Option<&[f64]> {
        if name == "motor_torque_nm" {
            return match self.machines.pair {
                MachinePair::Single { p2: true } => Some(self.column(col::P2_TORQUE_NM)),
                MachinePair::Single { p2: false } => Some(self.column(col::P0_TORQUE_NM)),
                MachinePair::Both => None,
            };
        }
        NAMES
            .iter()
            .position(|n| *n == name)
            .filter(|&i| self.machines.shows(i))
            .map(|i| self.column(i))
    }

    pub fn mode_at(&self, k: usize) -> Mode {
        Mode::from_code(self.column(col::MODE)[k]).unwrap_or_default()
    }

    /// Header names in output order.
    pub fn header(&self) -> Vec<&'static str> {
        header(self.machines)
    }

    /// Write CSV (header + one row per step).
    pub fn write_csv<W: Write>(&self, w: &mut W) -> io::Result<()> {
        write_header(w, self.machines)?;
        for k in 0..self.n {
            write_row(w, self.machines, |c| self.data[c * self.n + k])?;
        }
        Ok(())
    }

    /// First non-finite value as (step, column name).
    pub fn first_non_finite(&self) -> Option<(usize, &'static str)> {
        for k in 0..self.n {
            for (i, name) in NAMES.iter().enumerate() {
                if !self.data[i * self.n + k].is_finite() {
                    return Some((k, name));
                }
            }
        }
        None
    }
}

/// Header names in output order for a vehicle's machines.
pub fn header(machines: MachineColumns) -> Vec<&'static str> {
    let mut h = Vec::with_capacity(col::N);
    for (i, n) in NAMES.iter().enumerate().filter(|(i, _)| machines.shows(*i)) {
        match (machines.pair, i) {
            (MachinePair::Single { .. }, col::P0_TORQUE_NM) => h.push("motor_torque_nm"),
            (MachinePair::Single { .. }, col::P2_TORQUE_NM) => {}
            _ => h.push(n),
        }
    }
    h
}

/// The unit of each column of [`header`], in the same order.
pub fn units(machines: MachineColumns) -> Vec<&'static str> {
    let mut u = Vec::with_capacity(col::N);
    for (i, x) in UNITS.iter().enumerate().filter(|(i, _)| machines.shows(*i)) {
        if !(matches!(machines.pair, MachinePair::Single { .. }) && i == col::P2_TORQUE_NM) {
            u.push(*x);
        }
    }
    u
}

/// The CSV header line.
fn write_header<W: Write>(w: &mut W, machines: MachineColumns) -> io::Result<()> {
    writeln!(w, "{}", header(machines).join(","))
}

/// One CSV line; `value(c)` is column `c` of the row.
fn write_row<W: Write>(w: &mut W, machines: MachineColumns, value: impl Fn(usize) -> f64) -> io::Result<()> {
    let single_src = match machines.pair {
        MachinePair::Single { p2 } => Some(if p2 { col::P2_TORQUE_NM } else { col::P0_TORQUE_NM }),
        MachinePair::Both => None,
    };
    for i in (0..col::N).filter(|&i| machines.shows(i)) {
        let c = match (single_src, i) {
            (Some(src), col::P0_TORQUE_NM) => src,
            (Some(_), col::P2_TORQUE_NM) => continue,
            _ => i,
        };
        if i > 0 {
            w.write_all(b",")?;
        }
        let x = value(c);
        if c == col::MODE {
            w.write_all(Mode::from_code(x).unwrap_or_default().name().as_bytes())?;
        } else if x == x.trunc() && x.abs() < 1e15 {
            // Shortest round-trip representation; integers without ".0".
            write!(w, "{}", x as i64)?;
        } else {
            write!(w, "{x}")?;
        }
    }
    w.write_all(b"\n")
}

/// Where a run's trace rows go as they are produced: the in-memory
/// [`Trace`], or [`CsvRows`], which streams them to a writer.
pub trait RowSink {
    /// Row `k`; rows arrive in order, once each.
    fn row(&mut self, k: usize, row: &Row);
}

impl RowSink for Trace {
    #[inline]
    fn row(&mut self, k: usize, row: &Row) {
        self.set_row(k, row);
    }
}

/// No sink: rows are dropped.
impl<S: RowSink> RowSink for Option<S> {
    #[inline]
    fn row(&mut self, k: usize, row: &Row) {
        if let Some(s) = self {
            s.row(k, row);
        }
    }
}

/// Both sinks get every row (e.g. a CSV file and a trace kept for a plot).
impl<A: RowSink, B: RowSink> RowSink for (A, B) {
    #[inline]
    fn row(&mut self, k: usize, row: &Row) {
        self.0.row(k, row);
        self.1.row(k, row);
    }
}

/// Streams trace rows as CSV, byte for byte what [`Trace::write_csv`]
/// writes for the same run, so a run's memory does not grow with its trace.
/// With `every` > 1 only every `every`-th row (from the first) is written.
pub struct CsvRows<W: Write> {
    w: W,
    machines: MachineColumns,
    every: usize,
    /// The first write error; nothing more is written after it.
    error: Option<io::Error>,
}

impl<W: Write> CsvRows<W> {
    /// Writes the header line.
    pub fn new(mut w: W, machines: MachineColumns, every: usize) -> io::Result<CsvRows<W>> {
        write_header(&mut w, machines)?;
        Ok(CsvRows {
            w,
            machines,
            every: every.max(1),
            error: None,
        })
    }

    /// Flushes; the first error of any row write, if one failed.
    pub fn finish(mut self) -> io::Result<W> {
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        self.w.flush()?;
        Ok(self.w)
    }
}

impl<W: Write> RowSink for CsvRows<W> {
    fn row(&mut self, k: usize, row: &Row) {
        if self.error.is_some() || !k.is_multiple_of(self.every) {
            return;
        }
        if let Err(e) = write_row(&mut self.w, self.machines, |c| row[c]) {
            self.error = Some(e);
        }
    }
}
