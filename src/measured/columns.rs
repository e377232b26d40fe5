//! The column-map schema (`measured/<dataset>.ron`): which CSV column holds
//! each canonical channel, in which unit and with which sign convention.
//!
//! ```ron
//! (
//!     dataset: "jlu_bev",
//!     time: (column: "time_s", unit: "s"),
//!     channels: [
//!         (channel: speed, column: "speed_kmh", unit: "km/h"),
//!         (channel: battery_power, column: "batt_power_w", unit: "W"),
//!         (channel: battery_current, column: "batt_current_a", unit: "A", sign: opposite),
//!     ],
//! )
//! ```
//! Entries naming the same channel are summed (e.g. heater + A/C power).
//! Canonical conventions: battery power and current are **discharge
//! positive**; `sign: opposite` negates a column logged the other way.

use serde::Deserialize;

/// Canonical channels (SI inside: m/s, m, rad, W, A, V, fraction, g/s, rad/s, N·m; temperatures °C).
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq, PartialOrd, Ord, Hash)]
#[serde(rename_all = "snake_case")]
pub enum Channel {
    Speed,
    Elevation,
    Grade,
    BatteryPower,
    BatteryCurrent,
    BatteryVoltage,
    Soc,
    FuelRate,
    Co2Rate,
    EngineSpeed,
    MotorTorque,
    CoolantTemp,
    AmbientTemp,
    BatteryTemp,
    CabinTemp,
    /// A measured auxiliary (e.g. heater + A/C) electrical load, W: a known input.
    AuxPower,
    Gear,
    /// Accelerator pedal position, fraction (0 released, 1 floored).
    AccelPedal,
}

impl Channel {
    pub const ALL: [Channel; 18] = [
        Channel::Speed,
        Channel::Elevation,
        Channel::Grade,
        Channel::BatteryPower,
        Channel::BatteryCurrent,
        Channel::BatteryVoltage,
        Channel::Soc,
        Channel::FuelRate,
        Channel::Co2Rate,
        Channel::EngineSpeed,
        Channel::MotorTorque,
        Channel::CoolantTemp,
        Channel::AmbientTemp,
        Channel::BatteryTemp,
        Channel::CabinTemp,
        Channel::AuxPower,
        Channel::Gear,
        Channel::AccelPedal,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Channel::Speed => "speed",
            Channel::Elevation => "elevation",
            Channel::Grade => "grade",
            Channel::BatteryPower => "battery_power",
            Channel::BatteryCurrent => "battery_current",
            Channel::BatteryVoltage => "battery_voltage",
            Channel::Soc => "soc",
            Channel::FuelRate => "fuel_rate",
            Channel::Co2Rate => "co2_rate",
            Channel::EngineSpeed => "engine_speed",
            Channel::MotorTorque => "motor_torque",
            Channel::CoolantTemp => "coolant_temp",
            Channel::AmbientTemp => "ambient_temp",
            Channel::BatteryTemp => "battery_temp",
            Channel::CabinTemp => "cabin_temp",
            Channel::AuxPower => "aux_power",
            Channel::Gear => "gear",
            Channel::AccelPedal => "accel_pedal",
        }
    }

    /// Units accepted for the channel (the catalogue of `docs/gap.md`).
    pub fn units(self) -> &'static [UnitDef] {
        const fn u(name: &'static str, scale: f64, offset: f64) -> UnitDef {
            UnitDef {
                name,
                scale,
                offset,
                volume: false,
            }
        }
        // A volume flow: to cm³/s here, then × the density to g/s.
        const fn vol(name: &'static str, cm3_per_s: f64) -> UnitDef {
            UnitDef {
                name,
                scale: cm3_per_s,
                offset: 0.0,
                volume: true,
            }
        }
        const T: &[UnitDef] = &[
            u("degC", 1.0, 0.0),
            u("°C", 1.0, 0.0),
            u("K", 1.0, -273.15),
            u("degF", 5.0 / 9.0, -32.0 * 5.0 / 9.0),
        ];
        const P: &[UnitDef] = &[u("W", 1.0, 0.0), u("kW", 1000.0, 0.0)];
        const SPEED: &[UnitDef] = &[
            u("km/h", 1.0 / 3.6, 0.0),
            u("kph", 1.0 / 3.6, 0.0),
            u("m/s", 1.0, 0.0),
            u("mph", 0.44704, 0.0),
        ];
        const LENGTH: &[UnitDef] = &[u("m", 1.0, 0.0), u("ft", 0.3048, 0.0)];
        const GRADE: &[UnitDef] = &[u("rad", 1.0, 0.0), u("%", 0.01, 0.0)];
        const AMPERE: &[UnitDef] = &[u("A", 1.0, 0.0)];
        const VOLT: &[UnitDef] = &[u("V", 1.0, 0.0)];
        const SOC: &[UnitDef] = &[u("%", 0.01, 0.0), u("1", 1.0, 0.0)];
        const FUEL: &[UnitDef] = &[
            u("g/s", 1.0, 0.0),
            u("kg/h", 1.0 / 3.6, 0.0),
            u("g/h", 1.0 / 3600.0, 0.0),
            vol("cm3/s", 1.0),
            vol("mL/s", 1.0),
            vol("l/h", 1000.0 / 3600.0),
            vol("l/min", 1000.0 / 60.0),
        ];
        const CO2: &[UnitDef] = &[
            u("g/s", 1.0, 0.0),
            u("kg/h", 1.0 / 3.6, 0.0),
            u("g/h", 1.0 / 3600.0, 0.0),
        ];
        const ROT: &[UnitDef] = &[
            u("rpm", std::f64::consts::PI / 30.0, 0.0),
            u("1/min", std::f64::consts::PI / 30.0, 0.0),
            u("rad/s", 1.0, 0.0),
        ];
        const TORQUE: &[UnitDef] = &[u("Nm", 1.0, 0.0)];
        const ONE: &[UnitDef] = &[u("1", 1.0, 0.0)];
        match self {
            Channel::Speed => SPEED,
            Channel::Elevation => LENGTH,
            Channel::Grade => GRADE,
            Channel::BatteryPower | Channel::AuxPower => P,
            Channel::BatteryCurrent => AMPERE,
            Channel::BatteryVoltage => VOLT,
            Channel::Soc => SOC,
            Channel::FuelRate => FUEL,
            Channel::Co2Rate => CO2,
            Channel::EngineSpeed => ROT,
            Channel::MotorTorque => TORQUE,
            Channel::CoolantTemp | Channel::AmbientTemp | Channel::BatteryTemp | Channel::CabinTemp => T,
            Channel::Gear => ONE,
            Channel::AccelPedal => SOC,
        }
    }

    /// The unit `spelled` names for this channel: matched without regard to
    /// case (`L/h` is `l/h`, `KW` is `kW`) and with `cm³` for `cm3`.
    pub fn unit(self, spelled: &str) -> Option<UnitDef> {
        let norm = |x: &str| x.trim().replace('³', "3").to_lowercase();
        let want = norm(spelled);
        self.units().iter().copied().find(|u| norm(u.name) == want)
    }
}

/// One unit a channel may be logged in: SI = raw · `scale` + `offset`; a
/// volume flow (`volume`) gives cm³/s, which the import multiplies by the
/// column's density to g/s.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UnitDef {
    pub name: &'static str,
    pub scale: f64,
    pub offset: f64,
    pub volume: bool,
}

#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Sign {
    /// Logged in the canonical direction.
    #[default]
    Canonical,
    /// Logged the other way (e.g. battery current positive = charging): negated.
    Opposite,
}

#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TimeColumn {
    pub column: String,
    /// `s` or `ms`.
    pub unit: String,
}

#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ChannelColumn {
    pub channel: Channel,
    /// The column holding the channel; empty when `sum` derives it.
    #[serde(default)]
    pub column: String,
    /// A derived channel: the sum of columns times factors, all in `unit`,
    /// e.g. accessory power = battery power − motor A − motor B:
    /// `sum: [("batt_w", 1.0), ("mot_a_w", -1.0), ("mot_b_w", -1.0)]`.
    #[serde(default)]
    pub sum: Vec<(String, f64)>,
    pub unit: String,
    #[serde(default)]
    pub sign: Sign,
    /// Fuel density for a volume flow (`cm3/s`, `mL/s`, `l/h`, `l/min`), g/cm³ (= kg/l).
    #[serde(default)]
    pub density_g_per_cm3: Option<f64>,
    /// A file without this column is accepted (the channel is then absent).
    #[serde(default)]
    pub optional: bool,
}

#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ColumnMap {
    pub dataset: String,
    #[serde(default)]
    pub description: String,
    /// Field separator (one character).
    #[serde(default = "comma")]
    pub delimiter: char,
    pub time: TimeColumn,
    pub channels: Vec<ChannelColumn>,
    /// Largest shift, s, searched when aligning power channels to the speed
    /// trace by cross-correlation (0 = no alignment).
    #[serde(default = "max_lag")]
    pub align_max_lag_s: f64,
    /// Rows with time below this are dropped (pre-test rows), s.
    #[serde(default)]
    pub start_time_s: f64,
    /// Known constant conditions of named runs that the files do not log
    /// (e.g. a hot-start test's coolant temperature): a constant channel.
    #[serde(default)]
    pub run_constants: Vec<RunConstant>,
    /// Key-off windows of named runs (a soak of the test procedure, e.g. the
    /// FTP's 10 minutes between bags 2 and 3): the replay switches the
    /// vehicle off there, as the test did. File time, s.
    #[serde(default)]
    pub key_off: Vec<KeyOff>,
    /// Channels a run logs only as totals per cycle phase (a type-approval
    /// test's bag results, e.g. CO2 in g/km per WLTC phase).
    #[serde(default)]
    pub phase_totals: Vec<PhaseTotals>,
}

/// Per-phase totals of one channel of one run, turned into a time series by
/// spreading each phase's total over its steps in proportion to a logged
/// column (CO2MPAS's way with `co2_normalization_references`, an engine-load
/// reference that is zero while the engine is off), or evenly without one.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PhaseTotals {
    pub run: String,
    pub channel: Channel,
    /// `g/km` (a total per distance of the phase, from the measured speed) or `g`.
    pub unit: String,
    #[serde(default)]
    pub spread_by: Option<String>,
    pub phases: Vec<PhaseTotal>,
}

/// One phase: it ends at `end_s` (file time; it starts where the previous one ends).
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PhaseTotal {
    #[serde(default)]
    pub name: String,
    pub end_s: f64,
    pub value: f64,
}

/// A key-off window of one run (named by its file stem), file time in s.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct KeyOff {
    pub run: String,
    pub from_s: f64,
    pub to_s: f64,
}

/// A constant channel of one run (named by its file stem).
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RunConstant {
    pub run: String,
    pub channel: Channel,
    pub value: f64,
    pub unit: String,
}

fn comma() -> char {
    ','
}
fn max_lag() -> f64 {
    5.0
}

/// Why a column map is not usable.
#[derive(Debug, thiserror::Error, miette::Diagnostic)]
pub enum ColumnMapError {
    #[error("{file}:{line}:{column}: {message}")]
    #[diagnostic(code(emsc::gap::column_map_syntax))]
    Syntax {
        file: String,
        line: usize,
        column: usize,
        message: String,
    },
    #[error("{file}: {problem}")]
    #[diagnostic(code(emsc::gap::column_map))]
    Invalid { file: String, problem: ColumnProblem },
}

/// What is wrong in a (well-formed) column map; `at` names the entry
/// (a channel and its column, a run constant, a phase-total block).
#[derive(Debug, thiserror::Error)]
pub enum ColumnProblem {
    #[error("channel `{channel}`: give either `column` or `sum`, not both or neither")]
    Source { channel: String },
    #[error("channel `{channel}`: sum term (`{column}`, {factor}): expected a column name and a finite factor")]
    SumTerm {
        channel: String,
        column: String,
        factor: f64,
    },
    #[error("{at}: unit `{unit}` is not accepted; expected one of {expected}")]
    Unit { at: String, unit: String, expected: String },
    #[error("{at}: a volume flow needs `density_g_per_cm3` (a positive number, g/cm³ = kg/l)")]
    NoDensity { at: String },
    #[error("{at} is not a number")]
    NotANumber { at: String },
    #[error("{at}: channel `{channel}`: expected `fuel_rate` or `co2_rate`")]
    PhaseChannel { at: String, channel: String },
    #[error("{at}: unit `{unit}`: expected `g/km` or `g`")]
    PhaseUnit { at: String, unit: String },
    #[error("{at}, phase {index}: end_s {end_s} / value {value}: expected increasing ends and finite values ≥ 0")]
    PhaseValues {
        at: String,
        index: usize,
        end_s: f64,
        value: f64,
    },
    #[error("{at}: no phase")]
    NoPhase { at: String },
    #[error("key-off window of run `{run}`: from_s {from_s} .. to_s {to_s}: expected finite times with from_s < to_s")]
    KeyOff { run: String, from_s: f64, to_s: f64 },
    #[error("time unit `{0}`: expected `s` or `ms`")]
    TimeUnit(String),
    #[error("no `speed` channel: the replay needs the measured speed")]
    NoSpeed,
}

/// Parse a column map; errors name the file, line and column.
pub fn parse(name: &str, text: &str) -> Result<ColumnMap, ColumnMapError> {
    let opts = ron::Options::default().with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME);
    let map: ColumnMap = opts.from_str(text).map_err(|e| ColumnMapError::Syntax {
        file: name.to_string(),
        line: e.position.line,
        column: e.position.col,
        message: e.code.to_string(),
    })?;
    check(&map).map_err(|problem| ColumnMapError::Invalid {
        file: name.to_string(),
        problem,
    })?;
    Ok(map)
}

fn units_of(c: Channel) -> String {
    c.units().iter().map(|u| u.name).collect::<Vec<_>>().join(", ")
}

/// The checks of a parsed map, in file order.
fn check(map: &ColumnMap) -> Result<(), ColumnProblem> {
    for c in &map.channels {
        let at = || {
            if c.sum.is_empty() {
                format!("channel `{}` (column `{}`)", c.channel.name(), c.column)
            } else {
                format!("channel `{}` (a sum of {} columns)", c.channel.name(), c.sum.len())
            }
        };
        if c.column.is_empty() == c.sum.is_empty() {
            return Err(ColumnProblem::Source {
                channel: c.channel.name().to_string(),
            });
        }
        if let Some((col, f)) = c.sum.iter().find(|(col, f)| col.is_empty() || !f.is_finite()) {
            return Err(ColumnProblem::SumTerm {
                channel: c.channel.name().to_string(),
                column: col.clone(),
                factor: *f,
            });
        }
        let Some(unit) = c.channel.unit(&c.unit) else {
            return Err(ColumnProblem::Unit {
                at: at(),
                unit: c.unit.clone(),
                expected: units_of(c.channel),
            });
        };
        if unit.volume && !c.density_g_per_cm3.is_some_and(|d| d.is_finite() && d > 0.0) {
            return Err(ColumnProblem::NoDensity { at: at() });
        }
    }
    for c in &map.run_constants {
        let at = || format!("run constant `{}` of run `{}`", c.channel.name(), c.run);
        if c.channel.unit(&c.unit).is_none() {
            return Err(ColumnProblem::Unit {
                at: at(),
                unit: c.unit.clone(),
                expected: units_of(c.channel),
            });
        }
        if !c.value.is_finite() {
            return Err(ColumnProblem::NotANumber { at: at() });
        }
    }
    for p in &map.phase_totals {
        let at = || format!("phase totals of run `{}`", p.run);
        if !matches!(p.channel, Channel::FuelRate | Channel::Co2Rate) {
            return Err(ColumnProblem::PhaseChannel {
                at: at(),
                channel: p.channel.name().to_string(),
            });
        }
        if !matches!(p.unit.as_str(), "g/km" | "g") {
            return Err(ColumnProblem::PhaseUnit {
                at: at(),
                unit: p.unit.clone(),
            });
        }
        let mut last = f64::NEG_INFINITY;
        for (i, ph) in p.phases.iter().enumerate() {
            if !(ph.end_s.is_finite() && ph.end_s > last && ph.value.is_finite() && ph.value >= 0.0) {
                return Err(ColumnProblem::PhaseValues {
                    at: at(),
                    index: i,
                    end_s: ph.end_s,
                    value: ph.value,
                });
            }
            last = ph.end_s;
        }
        if p.phases.is_empty() {
            return Err(ColumnProblem::NoPhase { at: at() });
        }
    }
    for k in &map.key_off {
        if !(k.from_s.is_finite() && k.to_s.is_finite() && k.from_s < k.to_s) {
            return Err(ColumnProblem::KeyOff {
                run: k.run.clone(),
                from_s: k.from_s,
                to_s: k.to_s,
            });
        }
    }
    if !matches!(map.time.unit.as_str(), "s" | "ms") {
        return Err(ColumnProblem::TimeUnit(map.time.unit.clone()));
    }
    if !map.channels.iter().any(|c| c.channel == Channel::Speed) {
        return Err(ColumnProblem::NoSpeed);
    }
    Ok(())
}
