//! Fixed-step, forward-facing simulation loop (`docs/physics.md`, "Simulation loop").
//!
//! ```text
//! let plant = Plant::from_spec(&spec, &PlantOptions::default())?;
//! let cycle = emsc::cycle::bundled("wltc3b")?.resample(0.1)?;
//! let result = simulate(&plant, &cycle, &mut controller, &SimOptions::default());
//! ```
//! Per step: cycle sample → driver → `controller.step` (once) → component
//! controllers clamp the requests → physics → trace row. [`Simulation`]
//! separates allocation ([`Simulation::new`]) from the step loop
//! ([`Simulation::run`], which does not allocate) and the summary
//! ([`Simulation::finish`]). For repeated runs (benchmarks, parameter
//! sweeps) [`Simulation::reset`] and [`Simulation::with_trace`] reuse the
//! trace storage, so a re-run does not page-fault 6.6 MB in again.
//! [`Simulation::on_grid`] walks the cycle's grid instead of a stored
//! resampling, and [`Simulation::run_into`] hands each trace row to a
//! [`trace::RowSink`] (e.g. [`trace::CsvRows`], a file): a run's memory then
//! does not grow with its length.

pub mod audit;
pub mod checks;
pub mod cs_correction;
pub mod effects;

pub mod plant;
mod step;
pub mod summary;
pub mod trace;
pub mod wltp;

use crate::cycle::{Grid, GridCursor, Phase, Sample, SampledCycle};
use crate::hcu::{Controller, HcuInputs, HcuOutputs, Mode};
use audit::{EnergyAudit, Flows};
pub use effects::Effects;
pub use plant::{Plant, PlantError, PlantFault, PlantOptions, RoadLoadSet};
pub use step::{InitialState, State};
use step::{Prep, Tally};
use summary::{ModeEnergy, PhaseSummary, Summary};
use trace::{RowSink, Trace};

/// The steps a run may use, s: the range the model is tested to converge
/// over (`tests/it/sim_dt.rs`). `emsc run` and `emsc gap` refuse others.
pub const STEP_RANGE_S: std::ops::RangeInclusive<f64> = 0.001..=1.0;

#[derive(Clone, Debug, PartialEq)]
pub struct SimOptions {
    /// User-selected drive mode handed to the HCU: 0 Hybrid, 1 EV, 2 E-Save, 3 Charge.
    pub user_mode: f64,
    /// Keep the per-step trace (≈ 400 bytes a step). Off, a run's memory does
    /// not grow with its length: the summary is built from running tallies,
    /// bit-identical either way.
    pub record_trace: bool,
    /// Speed and engine state at the first step (standing, engine off, by default).
    pub initial: InitialState,
}

impl Default for SimOptions {
    fn default() -> Self {
        SimOptions {
            user_mode: 0.0,
            record_trace: true,
            initial: InitialState::default(),
        }
    }
}

#[derive(Clone, Debug)]
pub struct SimResult {
    pub trace: Trace,
    pub summary: Summary,
    /// Plant state at the end.
    pub end: State,
}

/// The cycle a run steps through: every sample stored, or a grid walked in order.
enum Source<'a> {
    Stored(&'a SampledCycle),
    Grid { grid: Grid<'a>, cursor: GridCursor<'a> },
}

impl Source<'_> {
    fn n(&self) -> usize {
        match self {
            Source::Stored(c) => {
                c.n.min(c.v_mps.len())
                    .min(c.a_mps2.len())
                    .min(c.grade_rad.len())
                    .min(c.gear.len())
                    .min(c.phase.len())
            }
            Source::Grid { grid, .. } => grid.n,
        }
    }

    fn dt_s(&self) -> f64 {
        match self {
            Source::Stored(c) => c.dt_s,
            Source::Grid { grid, .. } => grid.dt_s,
        }
    }

    fn name(&self) -> &str {
        match self {
            Source::Stored(c) => &c.name,
            Source::Grid { grid, .. } => grid.name(),
        }
    }

    fn phases(&self) -> &[Phase] {
        match self {
            Source::Stored(c) => &c.phases,
            Source::Grid { grid, .. } => grid.phases(),
        }
    }

    fn duration_s(&self) -> f64 {
        match self {
            Source::Stored(c) => c.duration_s(),
            Source::Grid { grid, .. } => grid.duration_s(),
        }
    }

    fn distance_m(&self) -> f64 {
        match self {
            Source::Stored(c) => c.distance_m(),
            // The walk has summed it; a run stopped early walks the grid again.
            Source::Grid { grid, cursor } => cursor.walked_distance_m().unwrap_or_else(|| grid.distance_m()),
        }
    }

    /// Sample `k` (k < n; a grid is walked in order, so `k` counts up by one).
    #[inline]
    fn sample(&mut self, k: usize) -> Sample {
        match self {
            Source::Stored(c) => c.sample(k),
            Source::Grid { cursor, .. } => cursor.next_sample().unwrap_or(Sample {
                v_mps: 0.0,
                a_mps2: 0.0,
                grade_rad: 0.0,
                gear: 0,
                phase: 0,
                key_on: true,
            }),
        }
    }

    /// Back to the first sample.
    fn rewind(&mut self) {
        if let Source::Grid { grid, cursor } = self {
            *cursor = grid.cursor();
        }
    }
}

/// One run: preallocated trace and accumulators.
pub struct Simulation<'a> {
    plant: &'a Plant,
    cycle: Source<'a>,
    opts: SimOptions,
    /// Per-run constants derived from the plant.
    prep: Prep,
    state: State,
    trace: Trace,
    flows: Flows,
    tally: Tally,
    inputs: HcuInputs,
    outputs: HcuOutputs,
    /// Steps of the run (the trace's rows when it is recorded).
    steps: usize,
    done: usize,
}

impl<'a> Simulation<'a> {
    /// Allocates everything the run needs.
    pub fn new(plant: &'a Plant, cycle: &'a SampledCycle, opts: &SimOptions) -> Simulation<'a> {
        Self::with_trace(plant, cycle, opts, Trace::default())
    }

    /// Like [`Simulation::new`], writing into `trace`'s storage (e.g. the
    /// trace of an earlier result) instead of a fresh allocation when it is
    /// large enough.
    pub fn with_trace(plant: &'a Plant, cycle: &'a SampledCycle, opts: &SimOptions, trace: Trace) -> Simulation<'a> {
        Self::from_source(plant, Source::Stored(cycle), opts, trace)
    }

    /// A run that walks `grid` in order instead of reading a stored
    /// resampling: O(1) memory for the cycle, bit-identical results.
    pub fn on_grid(plant: &'a Plant, grid: Grid<'a>, opts: &SimOptions) -> Simulation<'a> {
        let cursor = grid.cursor();
        Self::from_source(plant, Source::Grid { grid, cursor }, opts, Trace::default())
    }

    fn from_source(plant: &'a Plant, cycle: Source<'a>, opts: &SimOptions, mut trace: Trace) -> Simulation<'a> {
        let n = cycle.n();
        trace.reshape(if opts.record_trace { n } else { 0 }, plant.trace_columns());
        let phases = cycle.phases().len();
        Simulation {
            plant,
            cycle,
            opts: opts.clone(),
            prep: Prep::new(plant),
            state: State::initial(plant, &opts.initial),
            trace,
            flows: Flows::default(),
            tally: Tally::new(phases.max(1)),
            inputs: HcuInputs::default(),
            outputs: HcuOutputs::default(),
            steps: n,
            done: 0,
        }
    }

    /// Back to step 0 (plant state, accumulators), keeping the storage: the
    /// next [`Simulation::run`] repeats the run (reset the controller too).
    /// Does not allocate.
    pub fn reset(&mut self) {
        self.state = State::initial(self.plant, &self.opts.initial);
        self.flows = Flows::default();
        self.tally.clear();
        self.inputs = HcuInputs::default();
        self.outputs = HcuOutputs::default();
        self.cycle.rewind();
        self.done = 0;
    }

    /// Runs every remaining step, rows into the run's own trace when it
    /// records one. Does not allocate.
    pub fn run(&mut self, controller: &mut dyn Controller) {
        self.run_with(controller, None);
    }

    /// Runs every remaining step, each trace row handed to `sink` as it is
    /// produced (the run's own trace is left as it is). Does not allocate.
    pub fn run_into(&mut self, controller: &mut dyn Controller, sink: &mut dyn RowSink) {
        self.run_with(controller, Some(sink));
    }

    fn run_with(&mut self, controller: &mut dyn Controller, mut sink: Option<&mut dyn RowSink>) {
        let dt = self.cycle.dt_s();
        if !(dt.is_finite() && dt > 0.0) {
            // No step runs: a reused trace must not show an earlier run.
            self.trace.clear();
            return;
        }
        let user_mode = self.opts.user_mode;
        let record = self.opts.record_trace;
        for k in self.done..self.steps {
            let smp = self.cycle.sample(k);
            let trace: Option<&mut dyn RowSink> = match sink.as_deref_mut() {
                Some(s) => Some(s),
                None if record => Some(&mut self.trace),
                None => None,
            };
            let io = step::StepIo {
                st: &mut self.state,
                inputs: &mut self.inputs,
                outputs: &mut self.outputs,
                trace,
                flows: &mut self.flows,
                tally: &mut self.tally,
            };
            self.plant.step(&self.prep, k, &smp, dt, controller, user_mode, io);
        }
        self.done = self.steps;
    }

    /// The trace so far (rows of the steps run).
    pub fn trace(&self) -> &Trace {
        &self.trace
    }

    /// The plant state after the steps run.
    pub fn state(&self) -> &State {
        &self.state
    }

    /// Summary and trace.
    pub fn finish(self) -> SimResult {
        SimResult {
            summary: self.summary(),
            end: self.state,
            trace: self.trace,
        }
    }

    /// Builds the summary of the steps run.
    pub fn summary(&self) -> Summary {
        let p = self.plant;
        let c = &self.cycle;
        let st = self.state;
        let t = &self.tally;
        let dist_km = st.s / 1000.0;
        let per_km = |x: f64| if dist_km > 0.0 { x / dist_km } else { 0.0 };
        let co2f = p.fuel().map(|f| f.co2_per_fuel()).unwrap_or(0.0);
        let dens = p.fuel().map(|f| f.density_g_per_l()).unwrap_or(1.0);
        let (soc_d0, soc_d1, d_chem) = match &p.battery {
            Some(b) => (
                b.displayed_soc(p.soc0),
                b.displayed_soc(st.bat.soc),
                b.chemical_energy_j(st.bat.soc) - b.chemical_energy_j(p.soc0),
            ),
            None => (0.0, 0.0, 0.0),
        };
        let v0 = self.opts.initial.v_mps;
        let d_kin = 0.5 * p.body.m_eq_kg * (st.v * st.v - v0 * v0);
        let audit = EnergyAudit::from_flows(
            &self.flows,
            d_chem,
            -st.deficit12_j,
            d_kin,
            [p.p3.is_some(), p.p4.is_some()],
        );
        let dur = self.steps as f64 * c.dt_s();
        let mut time_share = std::collections::BTreeMap::new();
        let mut energy_by_mode = std::collections::BTreeMap::new();
        for m in Mode::ALL {
            let i = m as usize;
            time_share.insert(
                m.name().to_string(),
                if dur > 0.0 { t.mode_time_s[i] / dur } else { 0.0 },
            );
            energy_by_mode.insert(
                m.name().to_string(),
                ModeEnergy {
                    battery_kwh: t.mode_batt_j[i] / 3.6e6,
                    fuel_kwh: t.mode_fuel_j[i] / 3.6e6,
                },
            );
        }
        let phases = c
            .phases()
            .iter()
            .enumerate()
            .map(|(i, ph)| {
                let d = t.phase_dist_m.get(i).copied().unwrap_or(0.0) / 1000.0;
                let f = t.phase_fuel_g.get(i).copied().unwrap_or(0.0);
                PhaseSummary {
                    name: ph.name.clone(),
                    distance_km: d,
                    fuel_g: f,
                    co2_g_per_km: if d > 0.0 { f * co2f / d } else { 0.0 },
                    battery_energy_kwh: t.phase_batt_j.get(i).copied().unwrap_or(0.0) / 3.6e6,
                }
            })
            .collect();
        Summary {
            vehicle: p.name.clone(),
            cycle: c.name().to_string(),
            dt_s: c.dt_s(),
            // The cycle's duration; the last sample's step runs past its end (`dur`).
            duration_s: c.duration_s(),
            distance_km: dist_km,
            target_distance_km: c.distance_m() / 1000.0,
            max_speed_error_kmh: t.max_err_mps * 3.6,
            fuel_g: t.fuel_g,
            fuel_l_per_100km: per_km(t.fuel_g / dens) * 100.0,
            co2_g_per_km: per_km(t.fuel_g * co2f),
            elec_kwh_per_100km: per_km(st.batt_used_j / 3.6e6) * 100.0,
            soc_start_pct: soc_d0 * 100.0,
            soc_end_pct: soc_d1 * 100.0,
            soc_true_start_pct: p.soc0 * 100.0,
            soc_true_end_pct: st.bat.soc * 100.0,
            engine_starts: st.starts,
            limited_steps: t.limited_steps,
            request_alternation_share: f64::from(t.request_alternations) / self.done.max(1) as f64,
            time_share,
            energy_by_mode,
            phases,
            energy_audit: audit,
        }
    }
}

/// Simulate `plant` over `cycle` with `controller` (reset first).
pub fn simulate(plant: &Plant, cycle: &SampledCycle, controller: &mut dyn Controller, opts: &SimOptions) -> SimResult {
    controller.reset();
    let mut sim = Simulation::new(plant, cycle, opts);
    sim.run(controller);
    sim.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Engine on, a fixed share of the request on the P2 (enough to exercise
    /// every component); the HCU logic itself does not matter here.
    struct Fixed;

    impl Controller for Fixed {
        fn reset(&mut self) {}
        fn step(&mut self, i: &HcuInputs, o: &mut HcuOutputs) {
            let t_in = if i.ratio_total > 0.0 {
                i.wheel_torque_req_nm / i.ratio_total
            } else {
                0.0
            };
            *o = HcuOutputs {
                engine_on_req: i.v_mps > 8.0,
                clutch_closed_req: i.engine_on,
                engine_torque_req_nm: 0.6 * t_in,
                p2_torque_req_nm: if i.engine_on { 0.4 * t_in } else { t_in },
                ..HcuOutputs::default()
            };
        }
    }

    fn bits(t: &Trace) -> Vec<u64> {
        (0..trace::col::N)
            .flat_map(|c| t.column(c).iter().map(|x| x.to_bits()))
            .collect()
    }

    /// A log that starts at 100 km/h with the engine running: the run starts
    /// there (no launch from standstill, no engine start, a settled gear), and
    /// the energy audit counts only the kinetic energy it changes.
    #[test]
    fn a_run_can_start_on_the_move_with_the_engine_running() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/vehicles/v3_p2_phev.ron");
        let spec = crate::vehicle::parse("v3_p2_phev", &std::fs::read_to_string(path).unwrap()).unwrap();
        let plant = Plant::from_spec(&spec, &PlantOptions::default()).unwrap();
        // 100 km/h for 30 s, then down to 50 km/h over 20 s.
        let t: Vec<f64> = (0..=50).map(f64::from).collect();
        let v: Vec<f64> = t.iter().map(|t| (100.0 - 2.5 * (t - 30.0).max(0.0)) / 3.6).collect();
        let cyc = crate::cycle::Cycle::from_speed_trace("cruise", t, v)
            .resample(0.1)
            .unwrap();
        let opts = SimOptions {
            initial: InitialState {
                v_mps: 100.0 / 3.6,
                engine_on: true,
            },
            ..SimOptions::default()
        };
        let r = simulate(&plant, &cyc, &mut Fixed, &opts);
        let speed = r.trace.column(trace::col::SPEED_KMH);
        assert!((speed[0] - 100.0).abs() < 0.5, "first step at {} km/h", speed[0]);
        assert!(r.summary.max_speed_error_kmh < 1.0, "{}", r.summary.max_speed_error_kmh);
        assert_eq!(r.summary.engine_starts, 0);
        assert!(
            r.trace.column(trace::col::GEAR)[0] >= 4.0,
            "gear {}",
            r.trace.column(trace::col::GEAR)[0]
        );
        let a = &r.summary.energy_audit;
        let half_mv2 = |v_kmh: f64| 0.5 * plant.body.m_eq_kg * (v_kmh / 3.6).powi(2) / 1000.0;
        let expected = half_mv2(50.0) - half_mv2(100.0);
        assert!((a.kinetic_change_kj - expected).abs() < 0.02 * expected.abs(), "{a:?}");
        assert!(a.residual_rel < 0.005, "{a:?}");
        // Standing start, the same cycle: a launch the driver cannot make.
        let from_rest = simulate(&plant, &cyc, &mut Fixed, &SimOptions::default());
        assert!(from_rest.summary.max_speed_error_kmh > 50.0);
    }

    /// The cycle's grid walked in order gives the run of the stored
    /// resampling to the bit (summary and trace), on a bundled cycle and on
    /// one with irregular times, grade, gears, phases and a key-off window;
    /// streamed CSV rows are the bytes `Trace::write_csv` writes.
    #[test]
    fn a_run_on_the_grid_is_the_run_on_the_stored_cycle() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/vehicles/v3_p2_phev.ron");
        let spec = crate::vehicle::parse("v3_p2_phev", &std::fs::read_to_string(path).unwrap()).unwrap();
        let plant = Plant::from_spec(&spec, &PlantOptions::default()).unwrap();
        let mut awkward = crate::cycle::bundled("wltc3b").unwrap();
        awkward.grade_rad = (0..awkward.time_s.len())
            .map(|i| 0.03 * (i as f64 * 0.01).sin())
            .collect();
        awkward.key_off = vec![(600.0, 700.0)];
        for (cyc, dt) in [(crate::cycle::bundled("nedc").unwrap(), 0.1), (awkward, 0.05)] {
            let stored = cyc.resample(dt).unwrap();
            let r = simulate(&plant, &stored, &mut Fixed, &SimOptions::default());
            let mut sim = Simulation::on_grid(
                &plant,
                crate::cycle::Grid::new(&cyc, dt).unwrap(),
                &SimOptions::default(),
            );
            sim.run(&mut Fixed);
            let g = sim.finish();
            assert_eq!(g.summary, r.summary, "{}", cyc.name);
            assert_eq!(bits(&g.trace), bits(&r.trace), "{}", cyc.name);
            assert!(r.summary.energy_audit.residual_rel < 0.005);

            let mut whole = Vec::new();
            r.trace.write_csv(&mut whole).unwrap();
            let opts = SimOptions {
                record_trace: false,
                ..SimOptions::default()
            };
            for every in [1, 7] {
                let mut sim = Simulation::on_grid(&plant, crate::cycle::Grid::new(&cyc, dt).unwrap(), &opts);
                let mut rows = trace::CsvRows::new(Vec::new(), plant.trace_columns(), every).unwrap();
                sim.run_into(&mut Fixed, &mut rows);
                let streamed = rows.finish().unwrap();
                assert_eq!(sim.finish().summary, r.summary);
                let want: Vec<&[u8]> = whole
                    .split(|b| *b == b'\n')
                    .enumerate()
                    .filter(|(i, l)| *i == 0 || (!l.is_empty() && (i - 1) % every == 0))
                    .map(|(_, l)| l)
                    .collect();
                let got: Vec<&[u8]> = streamed.split(|b| *b == b'\n').filter(|l| !l.is_empty()).collect();
                assert_eq!(got.len(), 1 + stored.n.div_ceil(every), "every {every}");
                assert!(got == want, "{} every {every}: streamed rows differ", cyc.name);
            }
        }
    }

    #[test]
    fn reset_and_reused_trace_repeat_the_run_exactly() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/vehicles/v3_p2_phev.ron");
        let spec = crate::vehicle::parse("v3_p2_phev", &std::fs::read_to_string(path).unwrap()).unwrap();
        let plant = Plant::from_spec(&spec, &PlantOptions::default()).unwrap();
        let cyc = crate::cycle::bundled("wltc3b").unwrap().resample(0.5).unwrap();
        let short = crate::cycle::bundled("nedc").unwrap().resample(0.5).unwrap();
        let opts = SimOptions::default();
        let r = simulate(&plant, &cyc, &mut Fixed, &opts);

        let mut sim = Simulation::new(&plant, &cyc, &opts);
        for _ in 0..2 {
            sim.reset();
            sim.run(&mut Fixed);
            assert_eq!(sim.summary(), r.summary);
            assert_eq!(bits(sim.trace()), bits(&r.trace));
        }
        // A trace from a longer and a shorter run is reshaped, not reallocated.
        let rs = simulate(&plant, &short, &mut Fixed, &opts);
        let mut sim = Simulation::with_trace(&plant, &short, &opts, sim.finish().trace);
        sim.run(&mut Fixed);
        let again = sim.finish();
        assert_eq!(again.summary, rs.summary);
        assert_eq!(bits(&again.trace), bits(&rs.trace));
        let mut sim = Simulation::with_trace(&plant, &cyc, &opts, again.trace);
        sim.run(&mut Fixed);
        assert_eq!(bits(sim.trace()), bits(&r.trace));
    }
}
