//! What the identification report draws: the logged samples with the
//! car's and the replica's engine state, the free tables before and after,
//! and the agreement per speed × wheel-power cell.

use super::free::{Free, Target};
use super::log_inputs::LogRun;
use super::replay::Decisions;
use crate::sema::hir::Program;

/// One sample of a run (every second), in display units.
#[derive(Clone, Debug)]
pub struct Sample {
    pub t_s: f64,
    pub v_kmh: f64,
    pub trq_nm: f64,
    pub p_kw: f64,
    pub soc_pct: f64,
    pub log_on: bool,
    pub replica_on: bool,
}

/// One run's samples.
#[derive(Clone, Debug)]
pub struct RunSamples {
    pub name: String,
    /// `fit` or `holdout`.
    pub set: &'static str,
    pub samples: Vec<Sample>,
}

/// A free table before and after, in its declared units.
#[derive(Clone, Debug)]
pub struct TableCurves {
    pub name: String,
    pub axis_names: Vec<String>,
    pub axis_units: Vec<String>,
    pub out_unit: String,
    pub axes: Vec<Vec<f64>>,
    pub prior: Vec<f64>,
    pub fitted: Vec<f64>,
    /// Cells the runs determined.
    pub identified: Vec<bool>,
}

/// A free param's value, when its unit is a speed, a power, a torque or a
/// SOC (drawn as a line on the matching plot).
#[derive(Clone, Debug)]
pub struct ParamLine {
    pub name: String,
    pub unit: String,
    pub prior: f64,
    pub fitted: f64,
}

#[derive(Clone, Debug, Default)]
pub struct Pictures {
    pub runs: Vec<RunSamples>,
    pub tables: Vec<TableCurves>,
    pub params: Vec<ParamLine>,
}

/// Samples of `log` every second with the replica's decisions `d`.
pub fn samples(log: &LogRun, d: &Decisions, set: &'static str) -> RunSamples {
    let every = ((1.0 / log.dt_s).round() as usize).max(1);
    let samples = (0..log.n().min(d.engine_on.len()))
        .step_by(every)
        .map(|k| {
            let i = &log.inputs[k];
            Sample {
                t_s: i.time_s,
                v_kmh: i.v_mps * 3.6,
                trq_nm: i.wheel_torque_req_nm,
                p_kw: i.wheel_power_req_w / 1000.0,
                soc_pct: i.soc * 100.0,
                log_on: log.engine_on[k],
                replica_on: d.engine_on[k],
            }
        })
        .collect();
    RunSamples {
        name: log.name.clone(),
        set,
        samples,
    }
}

/// The free tables and params at the prior and at `x`.
pub fn calibration(p: &Program, free: &[Free], x: &[f64], identified: &[bool]) -> (Vec<TableCurves>, Vec<ParamLine>) {
    let mut tables: Vec<TableCurves> = Vec::new();
    let mut params = Vec::new();
    for (k, f) in free.iter().enumerate() {
        match f.target {
            Target::Param(_) => params.push(ParamLine {
                name: f.name.clone(),
                unit: f.unit.clone(),
                prior: f.shown(f.prior),
                fitted: f.shown(x[k]),
            }),
            Target::Cell { table, cell } => {
                let tab = &p.tables[table];
                if tables.last().is_none_or(|t| t.name != tab.name) {
                    tables.push(TableCurves {
                        name: tab.name.clone(),
                        axis_names: tab.axes.iter().map(|a| a.name.clone()).collect(),
                        axis_units: tab.axes.iter().map(|a| a.unit.text.clone()).collect(),
                        out_unit: tab.out_unit.text.clone(),
                        axes: tab
                            .axes
                            .iter()
                            .map(|a| a.points.iter().map(|v| v / a.unit.scale).collect())
                            .collect(),
                        prior: tab.data.iter().map(|v| v / tab.out_unit.scale).collect(),
                        fitted: tab.data.iter().map(|v| v / tab.out_unit.scale).collect(),
                        identified: vec![false; tab.data.len()],
                    });
                }
                if let Some(t) = tables.last_mut() {
                    t.fitted[cell] = f.shown(x[k]);
                    t.identified[cell] = identified[k];
                }
            }
        }
    }
    (tables, params)
}
