//! `emsc sweep`: many runs from one spec - vehicles × cycles × user modes ×
//! initial SOC × strategy params and table scales - as independent cases in
//! one fixed order, each a deterministic run, so the results do not depend
//! on how many threads or shards ran them (`docs/sweep.md`).
//!
//! The library reads no file: the caller hands in the parsed vehicles, the
//! strategy texts and the loaded cycles ([`Plan::new`]); [`Plan::run_case`]
//! runs case `i` and returns its row ([`row`]).

pub mod parquet;
pub mod report;
pub mod row;
pub mod spec;

use crate::compile::{compile, CompileInput, Compiled};
use crate::cycle::{Cycle, Grid};
use crate::diag::{render_plain, SourceFile};
use crate::hcu::{Calibration, TableCal};
use crate::setup::Vehicle;
use crate::sim::{Plant, PlantOptions, RoadLoadSet, SimOptions, Simulation};
pub use row::Row;
use spec::SweepSpec;
use std::collections::BTreeMap;

/// At most this many cases in one sweep.
pub const MAX_CASES: usize = 10_000_000;

/// A vehicle of the sweep, with the strategy it runs.
pub struct VehicleInput {
    /// As the spec names it.
    pub label: String,
    pub vehicle: Vehicle,
    pub strategy: SourceFile,
}

/// A cycle of the sweep.
pub struct CycleInput {
    /// As the spec names it (a file of a folder by its path).
    pub label: String,
    pub cycle: Cycle,
}

/// One case: indices into the plan's axes.
#[derive(Clone, Debug, PartialEq)]
pub struct Case {
    pub index: usize,
    pub vehicle: usize,
    pub cycle: usize,
    pub user_mode: f64,
    pub soc0_pct: Option<f64>,
    /// (param, value in its declared unit), in name order.
    pub params: Vec<(String, f64)>,
    /// (table, factor on its data), in name order.
    pub table_scales: Vec<(String, f64)>,
}

/// One sampled point: (param values, table factors), each by name.
type Spoint = (Vec<(String, f64)>, Vec<(String, f64)>);

/// A sweep ready to run: inputs checked, plants built.
pub struct Plan {
    pub dt_s: f64,
    vehicles: Vec<VehicleInput>,
    cycles: Vec<CycleInput>,
    /// The case axes (each list, grid and the Latin-hypercube points).
    axes: CaseAxes,
    /// Per vehicle: its strategy compiled with its own calibration (the
    /// declared params and tables, their units and prior data).
    base: Vec<Compiled>,
    /// Per vehicle: the strategy compiled once with the swept params as
    /// slots, when that gives the same program as a compile per value
    /// (checked at the plan); `None`: each case compiles.
    tunable: Vec<Option<Compiled>>,
    /// What the plan found worth saying (e.g. why a vehicle compiles per case).
    pub notes: Vec<String>,
    /// Compile every case even where the swept values could be set in
    /// place (the reference the fast path is tested against).
    pub recompile_every_case: bool,
    /// Per vehicle, per (road-load set, SOC index): its plant.
    plants: Vec<BTreeMap<(u8, usize), Plant>>,
}

/// Why a sweep cannot start; `key` is the spec entry it is about (to locate it).
#[derive(Clone, Debug, PartialEq)]
pub struct PlanError {
    pub key: Option<String>,
    pub message: String,
}

fn plan_err(key: Option<&str>, message: String) -> PlanError {
    PlanError {
        key: key.map(str::to_string),
        message,
    }
}

/// NEDC cycles run on the NEDC road load, all others on WLTP's (as `emsc run`).
fn road_load_for(c: &Cycle) -> RoadLoadSet {
    if c.name.eq_ignore_ascii_case("nedc") {
        RoadLoadSet::Nedc
    } else {
        RoadLoadSet::Wltp
    }
}

fn rl_code(r: RoadLoadSet) -> u8 {
    match r {
        RoadLoadSet::Nedc => 0,
        RoadLoadSet::Wltp => 1,
    }
}

impl Plan {
    /// Checks everything a case could fail on before anything runs: every
    /// axis has values, every param and table exists in every vehicle's
    /// strategy with the unit given, every value compiles (the compiler's
    /// range and unit checks), every plant builds and every cycle fits the
    /// step and the gearbox.
    pub fn new(spec: &SweepSpec, vehicles: Vec<VehicleInput>, cycles: Vec<CycleInput>) -> Result<Plan, PlanError> {
        if !crate::sim::STEP_RANGE_S.contains(&spec.dt) {
            return Err(plan_err(Some("dt"), format!("dt {} s is outside 0.001..=1 s", spec.dt)));
        }
        if vehicles.is_empty() {
            return Err(plan_err(Some("vehicles"), "no vehicle to run".into()));
        }
        if cycles.is_empty() {
            return Err(plan_err(Some("cycles"), "no cycle to run".into()));
        }
        let axes = case_axes(spec)?;
        let mut base = Vec::new();
        let mut tunable = Vec::new();
        let mut notes = Vec::new();
        let mut plants = Vec::new();
        for v in &vehicles {
            let compiled = compile_with(v, &v.vehicle.spec.calibration, spec.dt).map_err(|e| plan_err(None, e))?;
            check_names(v, &compiled, spec)?;
            match tunable_compile(v, &compiled, &axes.checked_params, &axes.checked_tables, spec.dt) {
                Ok(t) => tunable.push(Some(t)),
                Err(why) => {
                    notes.push(format!("{}: every case compiles its strategy ({why})", v.label));
                    tunable.push(None);
                }
            }
            check_values(v, &axes.checked_params, spec.dt)?;
            plants.push(plants_of(v, &cycles, &axes.soc0, spec.dt)?);
            base.push(compiled);
        }
        let plan = Plan {
            dt_s: spec.dt,
            vehicles,
            cycles,
            axes,
            base,
            tunable,
            notes,
            recompile_every_case: false,
            plants,
        };
        let n = plan.n_cases_checked();
        match n {
            Some(n) if n <= MAX_CASES => Ok(plan),
            _ => Err(plan_err(
                None,
                format!("the sweep has more than {MAX_CASES} cases; split it into several specs"),
            )),
        }
    }

    fn radices(&self) -> Vec<usize> {
        let mut r = vec![
            self.vehicles.len(),
            self.cycles.len(),
            self.axes.user_modes.len(),
            self.axes.soc0.len(),
        ];
        r.extend(self.axes.params.iter().map(|(_, v)| v.len()));
        r.extend(self.axes.tables.iter().map(|(_, v)| v.len()));
        r.push(self.axes.samples.len().max(1));
        r
    }

    fn n_cases_checked(&self) -> Option<usize> {
        self.radices().iter().try_fold(1usize, |a, b| a.checked_mul(*b))
    }

    /// Whether vehicle `v`'s cases set the swept values in place (one
    /// compile) rather than compiling each case.
    pub fn in_place(&self, v: usize) -> bool {
        self.tunable.get(v).is_some_and(Option::is_some)
    }

    /// Number of cases.
    pub fn n_cases(&self) -> usize {
        self.n_cases_checked().unwrap_or(0)
    }

    /// The names of the swept params and tables (the rows' extra columns).
    pub fn swept(&self) -> (Vec<String>, Vec<String>) {
        let c = self.case(0);
        (
            c.params.into_iter().map(|(n, _)| n).collect(),
            c.table_scales.into_iter().map(|(n, _)| n).collect(),
        )
    }

    /// Case `i` (< `n_cases`): the last axis varies fastest.
    pub fn case(&self, i: usize) -> Case {
        let r = self.radices();
        let mut digits = vec![0; r.len()];
        let mut k = i;
        for (d, n) in digits.iter_mut().zip(&r).rev() {
            *d = k % n.max(&1);
            k /= n.max(&1);
        }
        let (np, nt) = (self.axes.params.len(), self.axes.tables.len());
        let mut params: Vec<(String, f64)> = self
            .axes
            .params
            .iter()
            .zip(&digits[4..4 + np])
            .map(|((n, v), d)| (n.clone(), v[*d]))
            .collect();
        let mut table_scales: Vec<(String, f64)> = self
            .axes
            .tables
            .iter()
            .zip(&digits[4 + np..4 + np + nt])
            .map(|((n, v), d)| (n.clone(), v[*d]))
            .collect();
        if let Some((p, t)) = self.axes.samples.get(digits[4 + np + nt]) {
            params.extend(p.iter().cloned());
            table_scales.extend(t.iter().cloned());
        }
        params.sort_by(|a, b| a.0.cmp(&b.0));
        table_scales.sort_by(|a, b| a.0.cmp(&b.0));
        Case {
            index: i,
            vehicle: digits[0],
            cycle: digits[1],
            user_mode: self.axes.user_modes[digits[2]],
            soc0_pct: self.axes.soc0[digits[3]],
            params,
            table_scales,
        }
    }

    /// Runs case `i`: its calibration compiled, its cycle's grid walked, no
    /// trace. A failure is the row's error, not a panic or an abort.
    pub fn run_case(&self, i: usize) -> Row {
        let case = self.case(i);
        let v = &self.vehicles[case.vehicle];
        let c = &self.cycles[case.cycle];
        let mut row = Row::new(&case, &v.label, &v.strategy.name, &c.label);
        let result = (|| -> Result<(crate::sim::summary::Summary, crate::sim::checks::Checks), String> {
            let mut vm = match (&self.tunable[case.vehicle], self.recompile_every_case) {
                (Some(t), false) => t.tuned_vm(
                    &case.params,
                    &scaled_tables(&self.base[case.vehicle], &case.table_scales),
                )?,
                _ => compile_with(v, &self.calibration(&case), self.dt_s)?.vm(),
            };
            let si = self.axes.soc0.iter().position(|s| *s == case.soc0_pct).unwrap_or(0);
            let plant = self.plants[case.vehicle]
                .get(&(rl_code(road_load_for(&c.cycle)), si))
                .ok_or("no plant for the case")?;
            let grid = Grid::new(&c.cycle, self.dt_s).map_err(|e| e.to_string())?;
            vm.reset();
            let opts = SimOptions {
                user_mode: case.user_mode,
                record_trace: false,
                ..Default::default()
            };
            let mut sim = Simulation::on_grid(plant, grid, &opts);
            sim.run(&mut vm);
            let s = sim.summary();
            let checks = s.checks();
            Ok((s, checks))
        })();
        match result {
            Ok((s, checks)) => row.done(s, checks),
            Err(e) => row.failed(e),
        }
        row
    }

    /// The vehicle's calibration with the case's params and scaled tables.
    fn calibration(&self, case: &Case) -> Calibration {
        let v = &self.vehicles[case.vehicle];
        with_case(
            &v.vehicle.spec.calibration,
            &self.base[case.vehicle],
            &case.params,
            &case.table_scales,
        )
    }
}

/// The case axes of a spec, checked; the values the compiler must accept
/// (each list, each range's ends); the Latin-hypercube points.
struct CaseAxes {
    user_modes: Vec<f64>,
    soc0: Vec<Option<f64>>,
    params: Vec<(String, Vec<f64>)>,
    tables: Vec<(String, Vec<f64>)>,
    checked_params: Vec<(String, Vec<f64>)>,
    checked_tables: Vec<(String, Vec<f64>)>,
    samples: Vec<Spoint>,
}

fn case_axes(spec: &SweepSpec) -> Result<CaseAxes, PlanError> {
    let user_modes = if spec.user_modes.is_empty() {
        vec![0.0]
    } else {
        spec.user_modes.clone()
    };
    if let Some(m) = user_modes.iter().find(|m| ![0.0, 1.0, 2.0, 3.0].contains(*m)) {
        return Err(plan_err(
            Some("user_modes"),
            format!("user mode {m} is not one of 0 (Hybrid), 1 (EV), 2 (E-Save), 3 (Charge)"),
        ));
    }
    if let Some(s) = spec
        .soc0_pct
        .iter()
        .find(|s| !(s.is_finite() && (0.0..=100.0).contains(*s)))
    {
        return Err(plan_err(
            Some("soc0_pct"),
            format!("initial SOC {s} % is outside 0..100"),
        ));
    }
    let soc0: Vec<Option<f64>> = if spec.soc0_pct.is_empty() {
        vec![None]
    } else {
        spec.soc0_pct.iter().map(|s| Some(*s)).collect()
    };
    let axis = |name: &str, a: &spec::Axis| a.values().map_err(|e| plan_err(Some(name), format!("`{name}`: {e}")));
    // Ranges: sampled jointly; their ends stand for them in the checks.
    let mut ranges: Vec<(String, bool, f64, f64)> = Vec::new();
    let mut ends = |name: &str, a: &spec::Axis, table: bool| -> Result<Option<Vec<f64>>, PlanError> {
        match a.range() {
            None => Ok(None),
            Some(Err(e)) => Err(plan_err(Some(name), format!("`{name}`: {e}"))),
            Some(Ok((lo, hi))) => {
                if spec.samples.is_none() {
                    return Err(plan_err(
                        Some(name),
                        format!("`{name}` is a Range: say how to sample it, e.g. `samples: LatinHypercube(n: 100, seed: 1)`"),
                    ));
                }
                ranges.push((name.to_string(), table, lo, hi));
                Ok(Some(vec![lo, hi]))
            }
        }
    };
    // Per axis kind: the listed values (a case axis each) and the values
    // the compiler checks (the lists, and each range's ends).
    type Axes = Vec<(String, Vec<f64>)>;
    let mut split = |name: &str, a: &spec::Axis, table: bool, listed: &mut Axes, checked: &mut Axes| {
        match ends(name, a, table)? {
            Some(e) => checked.push((name.to_string(), e)),
            None => {
                let v = axis(name, a)?;
                checked.push((name.to_string(), v.clone()));
                listed.push((name.to_string(), v));
            }
        }
        Ok::<(), PlanError>(())
    };
    let (mut params, mut checked_params) = (Vec::new(), Vec::new());
    for (name, a) in &spec.params {
        split(name, a, false, &mut params, &mut checked_params)?;
    }
    let (mut tables, mut checked_tables) = (Vec::new(), Vec::new());
    for (name, a) in &spec.table_scales {
        if a.unit().is_some_and(|u| u != "1") {
            return Err(plan_err(
                Some(name),
                format!(
                    "table `{name}` is scaled by plain factors: its unit is \"1\", not \"{}\"",
                    a.unit().unwrap_or("")
                ),
            ));
        }
        split(name, a, true, &mut tables, &mut checked_tables)?;
    }
    let samples = match &spec.samples {
        None => Vec::new(),
        Some(s) => {
            if ranges.is_empty() {
                return Err(plan_err(
                    Some("samples"),
                    "`samples` given, but no axis is a Range".into(),
                ));
            }
            s.check(ranges.len()).map_err(|m| plan_err(Some("samples"), m))?;
            s.unit_points(ranges.len())
                .into_iter()
                .map(|u| {
                    let mut point: Spoint = (Vec::new(), Vec::new());
                    for ((name, table, lo, hi), x) in ranges.iter().zip(u) {
                        let v = lo + (hi - lo) * x;
                        if *table { &mut point.1 } else { &mut point.0 }.push((name.clone(), v));
                    }
                    point
                })
                .collect()
        }
    };

    Ok(CaseAxes {
        user_modes,
        soc0,
        params,
        tables,
        checked_params,
        checked_tables,
        samples,
    })
}

/// Every value of every param axis compiled on its own, through the compiler's checks.
fn check_values(v: &VehicleInput, checked: &[(String, Vec<f64>)], dt: f64) -> Result<(), PlanError> {
    for (name, values) in checked {
        for x in values {
            let mut cal = v.vehicle.spec.calibration.clone();
            cal.params.insert(name.clone(), *x);
            compile_with(v, &cal, dt).map_err(|e| {
                plan_err(
                    Some(name),
                    format!("`{name}` = {x} does not compile for {}: {e}", v.label),
                )
            })?;
        }
    }
    Ok(())
}

/// The plants vehicle `v` needs: one per road-load set of its cycles and
/// start SOC; every cycle checked against the step and its gearbox.
fn plants_of(
    v: &VehicleInput,
    cycles: &[CycleInput],
    soc0: &[Option<f64>],
    dt: f64,
) -> Result<BTreeMap<(u8, usize), Plant>, PlanError> {
    let mut by = BTreeMap::new();
    for c in cycles {
        let rl = road_load_for(&c.cycle);
        let grid = Grid::new(&c.cycle, dt).map_err(|e| plan_err(Some(&c.label), format!("cycle {}: {e}", c.label)))?;
        grid.check_gears(v.vehicle.spec.transmission.gear_ratios.len())
            .map_err(|e| plan_err(Some(&c.label), format!("cycle {} on {}: {e}", c.label, v.label)))?;
        for (si, s) in soc0.iter().enumerate() {
            if by.contains_key(&(rl_code(rl), si)) {
                continue;
            }
            let opts = PlantOptions {
                road_load: rl,
                soc0: s.map(|p| p / 100.0),
                ambient_c: None,
            };
            let p = Plant::from_spec(&v.vehicle.spec, &opts)
                .map_err(|e| plan_err(None, format!("vehicle {}: {e}", v.label)))?;
            by.insert((rl_code(rl), si), p);
        }
    }
    Ok(by)
}

/// `cal` with `params` (declared units) and the tables of `base` scaled.
fn with_case(cal: &Calibration, base: &Compiled, params: &[(String, f64)], tables: &[(String, f64)]) -> Calibration {
    let mut cal = cal.clone();
    for (name, x) in params {
        cal.params.insert(name.clone(), *x);
    }
    for (name, t) in scaled_tables(base, tables) {
        cal.tables.insert(name, t);
    }
    cal
}

/// The tables of `base` (calibration values) with their data times each factor.
fn scaled_tables(base: &Compiled, tables: &[(String, f64)]) -> Vec<(String, TableCal)> {
    tables
        .iter()
        .filter_map(|(name, f)| {
            let mut t = base.table_calibration(name)?;
            t.data.iter_mut().for_each(|d| *d *= f);
            Some((name.clone(), t))
        })
        .collect()
}

/// The strategy compiled once with the swept params as slots. It stands
/// for a compile per value only if nothing but those values depends on
/// them: compiled with every param and table at the far end of its axis,
/// the program must be the same but for them (`Compiled::same_but_tunables`).
fn tunable_compile(
    v: &VehicleInput,
    base: &Compiled,
    params: &[(String, Vec<f64>)],
    tables: &[(String, Vec<f64>)],
    dt: f64,
) -> Result<Compiled, String> {
    let names: Vec<String> = params.iter().map(|(n, _)| n.clone()).collect();
    let compile_t = |cal: &Calibration| {
        let input = CompileInput::new(&v.strategy, Some(v.vehicle.context_with(cal)), dt).with_tunable(&names);
        compile(&input).map_err(|_| "the tunable compile failed".to_string())
    };
    let own = &v.vehicle.spec.calibration;
    let t = compile_t(own)?;
    let farthest = |vals: &[f64], from: f64| {
        vals.iter()
            .copied()
            .max_by(|a, b| (a - from).abs().total_cmp(&(b - from).abs()))
    };
    let probe_params: Vec<(String, f64)> = params
        .iter()
        .filter_map(|(n, vals)| Some((n.clone(), farthest(vals, base.param_declared(n)?)?)))
        .collect();
    let probe_tables: Vec<(String, f64)> = tables
        .iter()
        .filter_map(|(n, f)| Some((n.clone(), farthest(f, 1.0)?)))
        .collect();
    let probe = compile_t(&with_case(own, base, &probe_params, &probe_tables))?;
    let table_names: Vec<String> = tables.iter().map(|(n, _)| n.clone()).collect();
    if !t.same_but_tunables(&probe, &table_names) {
        return Err(format!(
            "a swept param ({}) is used where the compiler needs its value: a timer, an initial value or another param",
            names.join(", ")
        ));
    }
    Ok(t)
}

/// The strategy compiled for `v` with `cal`; errors rendered as text.
fn compile_with(v: &VehicleInput, cal: &Calibration, dt: f64) -> Result<Compiled, String> {
    let input = CompileInput::new(&v.strategy, Some(v.vehicle.context_with(cal)), dt);
    compile(&input).map_err(|diags| {
        diags
            .iter()
            .filter(|d| d.severity == crate::diag::Severity::Error)
            .map(|d| render_plain(d, &v.strategy, Some(&v.vehicle.file), 100))
            .collect::<String>()
    })
}

/// Every swept param and table is declared by the strategy, with the unit given.
fn check_names(v: &VehicleInput, c: &Compiled, spec: &SweepSpec) -> Result<(), PlanError> {
    let prog = &c.program;
    for (name, a) in &spec.params {
        let Some(p) = prog.params.iter().find(|p| &p.name == name) else {
            let declared: Vec<&str> = prog.params.iter().map(|p| p.name.as_str()).collect();
            return Err(plan_err(
                Some(name),
                format!(
                    "unknown param `{name}`: strategy {} declares {}",
                    v.strategy.name,
                    declared.join(", ")
                ),
            ));
        };
        let declared = p.unit.as_ref().map(|u| u.text.as_str()).unwrap_or("1");
        if let Some(u) = a.unit() {
            if u != declared {
                return Err(plan_err(
                    Some(name),
                    format!(
                        "`{name}` is declared in {declared}, the sweep gives \"{u}\": write its values in {declared}"
                    ),
                ));
            }
        }
    }
    for name in spec.table_scales.keys() {
        if !prog.tables.iter().any(|t| &t.name == name) {
            let declared: Vec<&str> = prog.tables.iter().map(|t| t.name.as_str()).collect();
            return Err(plan_err(
                Some(name),
                format!(
                    "unknown table `{name}`: strategy {} declares {}",
                    v.strategy.name,
                    declared.join(", ")
                ),
            ));
        }
    }
    Ok(())
}

/// The cases of shard `k` of `n` (1-based): every n-th case from the k-th.
pub fn shard_cases(n_cases: usize, k: usize, n: usize) -> impl Iterator<Item = usize> {
    (k.saturating_sub(1)..n_cases).step_by(n.max(1))
}
