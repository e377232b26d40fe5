//! One case's result: a JSON Lines object (everything: the case, the whole
//! summary and its checks, or the error) and a CSV row of its figures.

use super::Case;
use crate::hcu::Mode;
use crate::sim::checks::Checks;
use crate::sim::summary::Summary;
use serde::Serialize;
use serde_json::Value;
use std::collections::BTreeMap;

#[derive(Clone, Debug, Serialize)]
pub struct Row {
    pub case: usize,
    pub vehicle: String,
    pub strategy: String,
    pub cycle: String,
    pub user_mode: f64,
    /// `null`: the vehicle's own.
    pub soc0_pct: Option<f64>,
    /// Swept params, in their declared units.
    pub params: BTreeMap<String, f64>,
    /// Factors on swept tables' data.
    pub table_scales: BTreeMap<String, f64>,
    /// Why the case has no result (`null` when it ran).
    pub error: Option<String>,
    pub summary: Option<Summary>,
    pub checks: Option<Checks>,
}

impl Row {
    pub(super) fn new(case: &Case, vehicle: &str, strategy: &str, cycle: &str) -> Row {
        Row {
            case: case.index,
            vehicle: vehicle.to_string(),
            strategy: strategy.to_string(),
            cycle: cycle.to_string(),
            user_mode: case.user_mode,
            soc0_pct: case.soc0_pct,
            params: case.params.iter().cloned().collect(),
            table_scales: case.table_scales.iter().cloned().collect(),
            error: None,
            summary: None,
            checks: None,
        }
    }

    pub(super) fn done(&mut self, s: Summary, c: Checks) {
        self.summary = Some(s);
        self.checks = Some(c);
    }

    pub(super) fn failed(&mut self, e: String) {
        self.error = Some(e);
    }

    /// The JSON Lines line (without the newline).
    pub fn json_line(&self) -> String {
        serde_json::to_string(self).unwrap_or_else(|e| format!("{{\"case\":{},\"error\":\"{e}\"}}", self.case))
    }
}

/// Summary figures in the CSV, in column order (JSON paths into the row).
const FIGURES: [&str; 14] = [
    "distance_km",
    "max_speed_error_kmh",
    "fuel_g",
    "fuel_l_per_100km",
    "co2_g_per_km",
    "elec_kwh_per_100km",
    "soc_start_pct",
    "soc_end_pct",
    "soc_true_start_pct",
    "soc_true_end_pct",
    "engine_starts",
    "limited_steps",
    "duration_s",
    "target_distance_km",
];

/// One value of a row's table (CSV or Parquet column), `None` when empty.
#[derive(Clone, Debug, PartialEq)]
pub enum Field {
    Int(i64),
    Num(Option<f64>),
    Text(Option<String>),
    Flag(Option<bool>),
}

/// The type of a column of the table.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// The case number (always present).
    Int,
    Num,
    /// Present in every row (vehicle, strategy, cycle).
    Label,
    /// Empty when there is none (the error).
    Text,
    Flag,
}

/// The table's columns for the swept `params` and `tables`: names and kinds, in order.
pub fn columns(params: &[String], tables: &[String]) -> Vec<(String, Kind)> {
    let mut c: Vec<(String, Kind)> = vec![
        ("case".into(), Kind::Int),
        ("vehicle".into(), Kind::Label),
        ("strategy".into(), Kind::Label),
        ("cycle".into(), Kind::Label),
        ("user_mode".into(), Kind::Num),
        ("soc0_pct".into(), Kind::Num),
    ];
    c.extend(params.iter().map(|p| (p.clone(), Kind::Num)));
    c.extend(tables.iter().map(|t| (format!("scale_{t}"), Kind::Num)));
    c.push(("error".into(), Kind::Text));
    c.extend(FIGURES.iter().map(|s| (s.to_string(), Kind::Num)));
    c.push(("delta_soc_pct".into(), Kind::Num));
    c.push(("audit_residual_rel".into(), Kind::Num));
    c.extend(
        Mode::ALL
            .iter()
            .map(|m| (format!("time_share_{}", m.name()), Kind::Num)),
    );
    c.push(("checks_pass".into(), Kind::Flag));
    c
}

/// A row's values from its JSON (as written to the JSON Lines file, so
/// shard files merged give the same table as the unsharded run), in
/// [`columns`] order.
pub fn fields(row: &Value, params: &[String], tables: &[String]) -> Vec<Field> {
    let num = |v: Option<&Value>| Field::Num(v.and_then(Value::as_f64));
    let text = |v: Option<&Value>| Field::Text(v.and_then(Value::as_str).map(str::to_string));
    let mut f: Vec<Field> = vec![
        Field::Int(row.get("case").and_then(Value::as_i64).unwrap_or(-1)),
        text(row.get("vehicle")),
        text(row.get("strategy")),
        text(row.get("cycle")),
        num(row.get("user_mode")),
        num(row.get("soc0_pct")),
    ];
    f.extend(params.iter().map(|p| num(row.pointer(&format!("/params/{p}")))));
    f.extend(tables.iter().map(|t| num(row.pointer(&format!("/table_scales/{t}")))));
    f.push(text(row.get("error")));
    let s = row.get("summary").filter(|s| !s.is_null());
    let at = |p: &str| s.and_then(|s| s.pointer(p));
    f.extend(FIGURES.iter().map(|k| num(at(&format!("/{k}")))));
    f.push(Field::Num(
        match (
            at("/soc_end_pct").and_then(Value::as_f64),
            at("/soc_start_pct").and_then(Value::as_f64),
        ) {
            (Some(a), Some(b)) => Some(a - b),
            _ => None,
        },
    ));
    f.push(num(at("/energy_audit/residual_rel")));
    f.extend(Mode::ALL.iter().map(|m| num(at(&format!("/time_share/{}", m.name())))));
    f.push(Field::Flag(
        row.pointer("/checks/findings")
            .and_then(Value::as_array)
            .map(|a| a.is_empty()),
    ));
    f
}

/// The CSV header for the swept `params` and `tables`.
pub fn csv_header(params: &[String], tables: &[String]) -> String {
    let names: Vec<String> = columns(params, tables).into_iter().map(|(n, _)| n).collect();
    names.join(",")
}

/// A CSV row from a row's JSON: its [`fields`], numbers in their shortest
/// round-trip form (integers without a point), empty where there is none.
pub fn csv_line(row: &Value, params: &[String], tables: &[String]) -> String {
    csv_of(&fields(row, params, tables))
}

/// The CSV line of a row's [`fields`].
pub fn csv_of(fields: &[Field]) -> String {
    let f: Vec<String> = fields
        .iter()
        .map(|x| match x {
            Field::Int(i) => i.to_string(),
            Field::Num(Some(x)) if *x == x.trunc() && x.abs() < 1e15 => format!("{}", *x as i64),
            Field::Num(Some(x)) => format!("{x}"),
            Field::Text(Some(s)) => quote(s),
            Field::Flag(Some(b)) => b.to_string(),
            Field::Num(None) | Field::Text(None) | Field::Flag(None) => String::new(),
        })
        .collect();
    f.join(",")
}

/// A CSV field: quoted when it holds a comma, a quote or a line break.
fn quote(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}
