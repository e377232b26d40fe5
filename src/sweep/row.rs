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

/// The CSV header for the swept `params` and `tables`.
pub fn csv_header(params: &[String], tables: &[String]) -> String {
    let mut h: Vec<String> = ["case", "vehicle", "strategy", "cycle", "user_mode", "soc0_pct"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    h.extend(params.iter().cloned());
    h.extend(tables.iter().map(|t| format!("scale_{t}")));
    h.push("error".into());
    h.extend(FIGURES.iter().map(|s| s.to_string()));
    h.push("delta_soc_pct".into());
    h.push("audit_residual_rel".into());
    h.extend(Mode::ALL.iter().map(|m| format!("time_share_{}", m.name())));
    h.push("checks_pass".into());
    h.join(",")
}

/// A CSV row from a row's JSON (as written to the JSON Lines file, so shard
/// files merged give the same CSV as the unsharded run).
pub fn csv_line(row: &Value, params: &[String], tables: &[String]) -> String {
    let num = |v: Option<&Value>| match v {
        Some(Value::Number(n)) => match n.as_f64() {
            Some(x) if x == x.trunc() && x.abs() < 1e15 => format!("{}", x as i64),
            Some(x) => format!("{x}"),
            None => n.to_string(),
        },
        _ => String::new(),
    };
    let text = |v: Option<&Value>| match v {
        Some(Value::String(s)) => quote(s),
        _ => String::new(),
    };
    let mut f: Vec<String> = vec![
        num(row.get("case")),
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
    let d_soc = match (
        at("/soc_end_pct").and_then(Value::as_f64),
        at("/soc_start_pct").and_then(Value::as_f64),
    ) {
        (Some(a), Some(b)) => num(serde_json::Number::from_f64(a - b).map(Value::Number).as_ref()),
        _ => String::new(),
    };
    f.push(d_soc);
    f.push(num(at("/energy_audit/residual_rel")));
    f.extend(Mode::ALL.iter().map(|m| num(at(&format!("/time_share/{}", m.name())))));
    f.push(match row.pointer("/checks/findings").and_then(Value::as_array) {
        Some(a) => (if a.is_empty() { "true" } else { "false" }).into(),
        None => String::new(),
    });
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
