//! `emsc._native`: the Python face of `emsc::app`, the same calls the CLI
//! makes. The GIL is released for everything that reads files, compiles or
//! simulates, so Python threads (and Dask's threaded workers) run cases in
//! parallel. Results cross as JSON text (parsed by `json.loads` in the
//! package: shortest round-trip floats, so every figure is the CLI's to the
//! bit) or as NumPy arrays (the trace); warnings come back as a list of
//! texts for the package to raise as Python warnings; errors raise
//! `emsc.EmscError` carrying the diagnostic text the CLI prints.

use emsc::app;
use emsc::sim::trace::{RowSink, Trace};
use emsc::sim::{RoadLoadSet, SimOptions, Simulation};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::path::PathBuf;

pyo3::create_exception!(
    emsc,
    EmscError,
    pyo3::exceptions::PyException,
    "An emsc error: a file, vehicle, strategy, cycle, spec or run that cannot be used; the message is emsc's diagnostic."
);

/// A miette report as plain text, as the CLI prints it (no colours): a
/// report with source spans drawn with its excerpt; a plain message (e.g.
/// diagnostics already rendered against their files) as it is, with its help.
fn render(e: &miette::Report) -> String {
    if e.labels().is_none() && e.source_code().is_none() {
        let mut s = e.to_string();
        if let Some(h) = e.help() {
            s.push_str(&format!("\nhelp: {h}"));
        }
        return s.trim_end().to_string();
    }
    let mut s = String::new();
    let handler = miette::GraphicalReportHandler::new_themed(miette::GraphicalTheme::unicode_nocolor());
    match handler.render_report(&mut s, e.as_ref()) {
        Ok(()) => s.trim_end().to_string(),
        Err(_) => format!("{e:?}"),
    }
}

fn py_err(e: miette::Report) -> PyErr {
    EmscError::new_err(render(&e))
}

fn json<T: serde::Serialize>(x: &T) -> PyResult<String> {
    serde_json::to_string(x).map_err(|e| EmscError::new_err(e.to_string()))
}

/// Collects a call's warnings (released GIL: no Python object is touched).
#[derive(Default)]
struct Warnings(Vec<String>);

impl Warnings {
    fn sink(&mut self) -> impl FnMut(&str) + '_ {
        |w: &str| self.0.push(w.trim_end().to_string())
    }
}

fn road_load(name: Option<&str>) -> PyResult<Option<RoadLoadSet>> {
    match name.map(str::to_ascii_lowercase).as_deref() {
        None => Ok(None),
        Some("nedc") => Ok(Some(RoadLoadSet::Nedc)),
        Some("wltp") => Ok(Some(RoadLoadSet::Wltp)),
        Some(other) => Err(EmscError::new_err(format!(
            "road_load `{other}`: expected \"nedc\" or \"wltp\" (or None: NEDC's for the NEDC, WLTP's otherwise)"
        ))),
    }
}

/// What a run returns before Python objects are made of it.
struct RunOut {
    summary: String,
    trace: Option<Trace>,
}

/// One run as `emsc run` does it; with `trace`, the whole trace in memory.
#[pyfunction]
#[pyo3(signature = (vehicle, cycle, *, strategy=None, soc0=None, dt=0.1, road_load=None, trace=false, cs_correction=false))]
#[allow(clippy::too_many_arguments)]
fn run(
    py: Python<'_>,
    vehicle: PathBuf,
    cycle: String,
    strategy: Option<PathBuf>,
    soc0: Option<f64>,
    dt: f64,
    road_load: Option<&str>,
    trace: bool,
    cs_correction: bool,
) -> PyResult<(String, Py<PyAny>, Vec<String>)> {
    let req = app::run::RunRequest {
        vehicle,
        cycle,
        strategy,
        soc0_pct: soc0,
        dt,
        road_load: self::road_load(road_load)?,
    };
    let mut warnings = Warnings::default();
    let out = py
        .detach(|| -> miette::Result<RunOut> {
            let p = app::run::prepare(&req, &mut warnings.sink())?;
            let grid = p.grid()?;
            let plant = &p.setup.plant;
            let mut vm = p.setup.controller();
            let mut kept = trace.then(|| Trace::new(grid.n, plant.trace_columns()));
            let mut sim = Simulation::on_grid(
                plant,
                grid,
                &SimOptions {
                    record_trace: false,
                    ..Default::default()
                },
            );
            emsc::hcu::Controller::reset(&mut vm);
            sim.run_into(&mut vm, &mut kept as &mut dyn RowSink);
            let r = sim.finish();
            let correction = if cs_correction {
                Some(app::run::cs_correction(&p, &mut vm)?)
            } else {
                None
            };
            let summary = serde_json::to_string(&app::run::summary_json(&r, correction.as_ref())?)
                .map_err(|e| miette::miette!("{e}"))?;
            Ok(RunOut { summary, trace: kept })
        })
        .map_err(py_err)?;
    let arrays = match &out.trace {
        Some(t) => trace_dict(py, t)?.into_any().unbind(),
        None => py.None(),
    };
    Ok((out.summary, arrays, warnings.0))
}

/// The trace as {column: array} in the CSV's column order, with the units
/// beside it: {"columns": {...}, "units": {...}}; `mode` as the modes' names.
fn trace_dict<'py>(py: Python<'py>, t: &Trace) -> PyResult<Bound<'py, PyDict>> {
    let columns = PyDict::new(py);
    let units = PyDict::new(py);
    let names = emsc::sim::trace::header(t.machines);
    let unit_list = emsc::sim::trace::units(t.machines);
    for (name, unit) in names.iter().zip(unit_list) {
        let data = t
            .by_name(name)
            .ok_or_else(|| EmscError::new_err(format!("internal: no trace column `{name}`")))?;
        if *name == "mode" {
            let modes: Vec<&str> = (0..t.n).map(|k| t.mode_at(k).name()).collect();
            columns.set_item(name, PyList::new(py, modes)?)?;
        } else {
            columns.set_item(name, PyArray1::from_slice(py, data))?;
        }
        units.set_item(name, unit)?;
    }
    let d = PyDict::new(py);
    d.set_item("columns", columns)?;
    d.set_item("units", units)?;
    Ok(d)
}

/// Errors and lints of a strategy (against a vehicle's calibration and
/// actuators when given), as `emsc check --format json` lists them.
#[pyfunction]
#[pyo3(signature = (strategy, *, vehicle=None, dt=0.1, pedantic=false))]
fn check(
    py: Python<'_>,
    strategy: PathBuf,
    vehicle: Option<PathBuf>,
    dt: f64,
    pedantic: bool,
) -> PyResult<(String, Vec<String>, Vec<String>)> {
    let mut warnings = Warnings::default();
    let (findings, rendered) = py
        .detach(|| -> miette::Result<_> {
            let veh = vehicle
                .as_deref()
                .map(|p| app::files::load(p, &mut warnings.sink()))
                .transpose()?;
            let src = app::files::read_source(&strategy)?;
            let input = emsc::CompileInput::new(&src, veh.as_ref().map(|v| v.context()), dt).with_pedantic(pedantic);
            let res = emsc::check(&input);
            let vfile = veh.as_ref().map(|v| &v.file);
            let findings: Vec<_> = res
                .diagnostics
                .iter()
                .map(|d| emsc::diag::to_json(d, &src, vfile, d.code.name()))
                .collect();
            let rendered: Vec<String> = res
                .diagnostics
                .iter()
                .map(|d| emsc::diag::render_plain(d, &src, vfile, 80))
                .collect();
            Ok((findings, rendered))
        })
        .map_err(py_err)?;
    Ok((json(&findings)?, rendered, warnings.0))
}

/// A strategy compiled (against a vehicle when given): its name, step and
/// the IR and bytecode listings; errors raise with every diagnostic.
#[pyfunction]
#[pyo3(signature = (strategy, *, vehicle=None, dt=0.1))]
fn compile(py: Python<'_>, strategy: PathBuf, vehicle: Option<PathBuf>, dt: f64) -> PyResult<(String, Vec<String>)> {
    let mut warnings = Warnings::default();
    let out = py
        .detach(|| -> miette::Result<serde_json::Value> {
            let veh = vehicle
                .as_deref()
                .map(|p| app::files::load(p, &mut warnings.sink()))
                .transpose()?;
            let src = app::files::read_source(&strategy)?;
            let vfile = veh.as_ref().map(|v| &v.file);
            let input = emsc::CompileInput::new(&src, veh.as_ref().map(|v| v.context()), dt);
            match emsc::compile(&input) {
                Ok(c) => {
                    for w in &c.warnings {
                        warnings
                            .0
                            .push(emsc::diag::render_plain(w, &src, vfile, 80).trim_end().to_string());
                    }
                    Ok(serde_json::json!({
                        "name": src.name,
                        "dt_s": c.chunk.dt_s,
                        "ir": emsc::lower::print::print(&c.ir, Some(&src)),
                        "bytecode": emsc::bytecode::disasm::disassemble(&c.chunk, Some(&src)),
                    }))
                }
                Err(diags) => {
                    let text: String = diags
                        .iter()
                        .map(|d| emsc::diag::render_plain(d, &src, vfile, 80))
                        .collect();
                    Err(miette::miette!("strategy {} does not compile:\n{text}", src.name))
                }
            }
        })
        .map_err(py_err)?;
    Ok((json(&out)?, warnings.0))
}

/// A sweep spec opened: its plan (every input checked), to run one case at
/// a time (e.g. on Dask workers) or write a whole folder.
#[pyclass(frozen, module = "emsc._native")]
struct Sweep {
    opened: app::sweep::Opened,
    notes: Vec<String>,
}

#[pymethods]
impl Sweep {
    #[new]
    fn new(py: Python<'_>, spec: PathBuf) -> PyResult<Sweep> {
        let mut warnings = Warnings::default();
        let opened = py
            .detach(|| app::sweep::open(&spec, &mut warnings.sink()))
            .map_err(EmscError::new_err)?;
        let mut notes = warnings.0;
        notes.extend(opened.plan.notes.iter().map(|n| format!("note: {n}")));
        Ok(Sweep { opened, notes })
    }

    /// What opening the spec found worth saying (vehicle warnings, notes).
    #[getter]
    fn notes(&self) -> Vec<String> {
        self.notes.clone()
    }

    /// The input fingerprint (as in `sweep.json`).
    #[getter]
    fn fingerprint(&self) -> String {
        self.opened.fingerprint.clone()
    }

    fn __len__(&self) -> usize {
        self.opened.plan.n_cases()
    }

    /// Case `i`'s row as its `cases.jsonl` line (JSON text).
    fn run_case(&self, py: Python<'_>, i: usize) -> PyResult<String> {
        let n = self.opened.plan.n_cases();
        if i >= n {
            return Err(pyo3::exceptions::PyIndexError::new_err(format!(
                "case {i} of a sweep of {n} cases"
            )));
        }
        Ok(py.detach(|| app::sweep::case_line(&self.opened.plan, i)))
    }

    /// Runs the cases of shard `shard` = (K, N) into `out` as `emsc sweep`
    /// does (resumed after the rows already there); returns the failed cases.
    #[pyo3(signature = (out, *, jobs=None, shard=(1, 1), progress=false))]
    fn run(
        &self,
        py: Python<'_>,
        out: PathBuf,
        jobs: Option<u16>,
        shard: (usize, usize),
        progress: bool,
    ) -> PyResult<(usize, Vec<String>)> {
        let (k, n) = shard;
        if k == 0 || k > n {
            return Err(EmscError::new_err(format!(
                "shard ({k}, {n}): expected (K, N) with 1 ≤ K ≤ N"
            )));
        }
        if jobs == Some(0) {
            return Err(EmscError::new_err(
                "jobs 0: give at least one thread (or None: every core)",
            ));
        }
        let mut warnings = Warnings::default();
        let cases: Vec<usize> = emsc::sweep::shard_cases(self.opened.plan.n_cases(), k, n).collect();
        let failed = py
            .detach(|| app::sweep::run_cases(&self.opened, &cases, &out, (k, n), jobs, progress, &mut warnings.sink()))
            .map_err(EmscError::new_err)?;
        Ok((failed, warnings.0))
    }

    /// Writes the whole sweep's folder (what `emsc sweep` writes) from
    /// rows computed elsewhere: `lines[i]` is case `i`'s [`Sweep::run_case`].
    fn write(&self, py: Python<'_>, out: PathBuf, lines: Vec<String>) -> PyResult<usize> {
        py.detach(|| app::sweep::write_rows(&self.opened, &out, &lines))
            .map_err(EmscError::new_err)
    }
}

/// `emsc sweep merge`: the shards' folders joined into `out`.
#[pyfunction]
fn merge_shards(py: Python<'_>, out: PathBuf, shards: Vec<PathBuf>) -> PyResult<usize> {
    py.detach(|| app::sweep::merge(&out, &shards))
        .map_err(EmscError::new_err)
}

/// `emsc gap`: the diagnosis as the JSON report (`--format json`).
#[pyfunction]
#[pyo3(signature = (vehicle, columns, base, target, *, holdout=Vec::new(), strategy=None, effects="all".to_string(), known_input=false, measured_split=false, dt=None))]
#[allow(clippy::too_many_arguments)]
fn gap(
    py: Python<'_>,
    vehicle: PathBuf,
    columns: PathBuf,
    base: Vec<PathBuf>,
    target: Vec<PathBuf>,
    holdout: Vec<PathBuf>,
    strategy: Option<PathBuf>,
    effects: String,
    known_input: bool,
    measured_split: bool,
    dt: Option<f64>,
) -> PyResult<(String, Vec<String>)> {
    let req = app::gap::GapRequest {
        vehicle,
        strategy,
        columns,
        base,
        target,
        holdout,
        effects,
        known_input,
        measured_split,
        dt,
    };
    let mut warnings = Warnings::default();
    let report = py
        .detach(|| app::gap::diagnose(&req, &mut warnings.sink()))
        .map_err(py_err)?;
    Ok((report.to_json(), warnings.0))
}

/// `emsc identify`: the report (`--format json`) and the identified strategy's text.
#[pyfunction]
#[pyo3(signature = (strategy, vehicle, columns, runs, *, holdout=Vec::new(), held_out_windows=Vec::new(), dt=None, first_guesses=true))]
#[allow(clippy::too_many_arguments)]
fn identify(
    py: Python<'_>,
    strategy: PathBuf,
    vehicle: PathBuf,
    columns: PathBuf,
    runs: Vec<PathBuf>,
    holdout: Vec<PathBuf>,
    held_out_windows: Vec<String>,
    dt: Option<f64>,
    first_guesses: bool,
) -> PyResult<(String, String, Vec<String>)> {
    let req = app::identify::IdentifyRequest {
        strategy,
        vehicle,
        columns,
        runs,
        holdout,
        held_out_windows,
        dt,
        first_guesses,
    };
    let mut warnings = Warnings::default();
    let found = py
        .detach(|| app::identify::identify(&req, &mut warnings.sink()))
        .map_err(py_err)?;
    Ok((json(&found.report)?, found.text, warnings.0))
}

/// The version of the emsc library this extension was built from.
#[pyfunction]
fn version() -> &'static str {
    env!("CARGO_PKG_VERSION")
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("EmscError", m.py().get_type::<EmscError>())?;
    m.add_class::<Sweep>()?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(check, m)?)?;
    m.add_function(wrap_pyfunction!(compile, m)?)?;
    m.add_function(wrap_pyfunction!(merge_shards, m)?)?;
    m.add_function(wrap_pyfunction!(gap, m)?)?;
    m.add_function(wrap_pyfunction!(identify, m)?)?;
    m.add_function(wrap_pyfunction!(version, m)?)?;
    Ok(())
}
