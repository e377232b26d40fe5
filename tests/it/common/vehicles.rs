//! Vehicle context for a strategy in tests: the bundled vehicle whose
//! `strategy` names the file, if any.
#![allow(dead_code)]

use emsc::diag::SourceFile;
use std::path::{Path, PathBuf};

/// A bundled vehicle, loaded as the CLI loads it.
pub type Owned = emsc::setup::Vehicle;

pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

pub fn load(path: &Path) -> Owned {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let name = format!("vehicles/{}", path.file_name().unwrap().to_string_lossy());
    emsc::setup::Vehicle::parse(SourceFile::new(name, text)).unwrap_or_else(|e| panic!("{e:?}"))
}

/// The bundled vehicle that runs this strategy by default.
pub fn context_for(src: &SourceFile) -> Option<Owned> {
    let stem = Path::new(&src.name).file_name()?.to_string_lossy().to_string();
    let dir = root().join("vehicles");
    let mut paths: Vec<_> = std::fs::read_dir(dir)
        .ok()?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .collect();
    paths.sort();
    for p in paths.into_iter().filter(|p| p.extension().is_some_and(|x| x == "ron")) {
        let v = load(&p);
        if Path::new(&v.spec.strategy)
            .file_name()
            .map(|f| f.to_string_lossy().to_string())
            == Some(stem.clone())
        {
            return Some(v);
        }
    }
    None
}

/// The bundled vehicle `stem` and its default strategy's source.
pub fn vehicle_and_strategy(stem: &str) -> (Owned, SourceFile) {
    let v = load(&root().join("vehicles").join(format!("{stem}.ron")));
    let path = root().join("vehicles").join(&v.spec.strategy);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let name = format!("strategies/{}", path.file_name().unwrap().to_string_lossy());
    (v, SourceFile::new(name, text))
}

/// Compile `src` for vehicle `v` at step `dt`, panicking with rendered diagnostics on error.
pub fn compile(v: &Owned, src: &SourceFile, dt: f64) -> emsc::vm::Vm {
    let input = emsc::CompileInput::new(src, Some(v.context()), dt);
    match emsc::compile(&input) {
        Ok(c) => c.vm(),
        Err(d) => {
            let text: String = d
                .iter()
                .map(|x| emsc::diag::render_plain(x, src, Some(&v.file), 80))
                .collect();
            panic!("{} does not compile:\n{text}", src.name)
        }
    }
}

pub struct RunOpts {
    pub road_load: emsc::sim::RoadLoadSet,
    pub soc0: Option<f64>,
    pub dt: f64,
    pub user_mode: f64,
}

impl Default for RunOpts {
    fn default() -> Self {
        RunOpts {
            road_load: emsc::sim::RoadLoadSet::Wltp,
            soc0: None,
            dt: 0.1,
            user_mode: 0.0,
        }
    }
}

/// Simulate vehicle `stem` with its compiled `.ems` strategy (or `strategy`) over `cycle`.
pub fn run_vm(
    stem: &str,
    strategy: Option<&SourceFile>,
    cycle: &emsc::cycle::Cycle,
    o: &RunOpts,
) -> emsc::sim::SimResult {
    let (v, default_src) = vehicle_and_strategy(stem);
    let src = strategy.cloned().unwrap_or(default_src);
    let opts = emsc::setup::SetupOptions {
        dt_s: o.dt,
        plant: emsc::sim::PlantOptions {
            road_load: o.road_load,
            soc0: o.soc0,
            ..Default::default()
        },
        overrides: Default::default(),
    };
    let vfile = v.file.clone();
    let setup = match emsc::setup::load(v, src.clone(), &opts) {
        Ok(s) => s,
        Err(emsc::setup::SetupError::Strategy { diagnostics, .. }) => {
            let text: String = diagnostics
                .iter()
                .map(|x| emsc::diag::render_plain(x, &src, Some(&vfile), 80))
                .collect();
            panic!("{} does not compile:\n{text}", src.name)
        }
        Err(e) => panic!("{e:?}"),
    };
    let sampled = cycle.resample(o.dt).unwrap();
    emsc::sim::simulate(
        &setup.plant,
        &sampled,
        &mut setup.controller(),
        &emsc::sim::SimOptions {
            user_mode: o.user_mode,
            ..Default::default()
        },
    )
}

/// Vehicle `stem` with its own strategy over bundled cycle `cycle`, from
/// `soc0` (the file's initial SOC when `None`), with the road-load set the
/// cycle's regulation uses (the NEDC's for `nedc`, else the WLTP's).
pub fn run_bundled(stem: &str, cycle: &str, soc0: Option<f64>) -> emsc::sim::SimResult {
    let road_load = if cycle == "nedc" {
        emsc::sim::RoadLoadSet::Nedc
    } else {
        emsc::sim::RoadLoadSet::Wltp
    };
    let o = RunOpts {
        road_load,
        soc0,
        ..Default::default()
    };
    run_vm(stem, None, &emsc::cycle::bundled(cycle).unwrap(), &o)
}

/// Engine on while slower than `v_kmh` and not kicking down: (count of steps, first time).
pub fn engine_on_below(t: &emsc::sim::trace::Trace, v_kmh: f64) -> (usize, Option<f64>) {
    let (on, v, kd, time) = (
        t.column(emsc::sim::trace::col::ENGINE_ON),
        t.column(emsc::sim::trace::col::SPEED_KMH),
        t.column(emsc::sim::trace::col::PEDAL),
        t.column(emsc::sim::trace::col::TIME_S),
    );
    let bad: Vec<usize> = (0..on.len())
        .filter(|&k| on[k] > 0.5 && v[k] < v_kmh && kd[k] < 0.95)
        .collect();
    (bad.len(), bad.first().map(|&k| time[k]))
}

/// Vehicle `stem`'s strategy with `from` replaced by `to` (exactly one
/// occurrence): a mutant a behaviour test must reject, to show the test can
/// tell the strategy from a broken one.
pub fn mutant(stem: &str, from: &str, to: &str) -> SourceFile {
    let (_, src) = vehicle_and_strategy(stem);
    assert_eq!(
        src.text.matches(from).count(),
        1,
        "`{from}` must occur once in {}",
        src.name
    );
    SourceFile::new(format!("{} (mutant)", src.name), src.text.replacen(from, to, 1))
}

/// A behaviour check passes for the shipped strategy and rejects each
/// mutant (named by what it breaks); prints what the check saw each time.
pub fn passes_and_rejects(
    check: impl Fn(Option<&SourceFile>) -> Result<String, String>,
    mutants: &[(&str, SourceFile)],
) {
    println!(
        "{}",
        check(None).unwrap_or_else(|e| panic!("the shipped strategy fails: {e}"))
    );
    for (what, m) in mutants {
        match check(Some(m)) {
            Err(e) => println!("mutant ({what}): {e}"),
            Ok(seen) => panic!("the mutant ({what}) passes the check: {seen}"),
        }
    }
}

/// A target the car cannot follow: 50 km/h for 20 s, then +5 m/s² to 150 km/h.
pub fn full_load_from_50() -> emsc::cycle::Cycle {
    let t: Vec<f64> = (0..=60).map(f64::from).collect();
    let v: Vec<f64> = t
        .iter()
        .map(|&t| if t < 20.0 { 50.0 } else { (50.0 + 18.0 * (t - 20.0)).min(150.0) } / 3.6)
        .collect();
    emsc::cycle::Cycle::from_speed_trace("kickdown", t, v)
}

/// On [`full_load_from_50`] from 30 % SOC: seconds from 50 to 110 km/h, and
/// the seconds before that with the engine on and the machine whose torque
/// is trace column `boost_col` above 20 N·m (boosting).
pub fn time_to_110(stem: &str, strategy: Option<&SourceFile>, boost_col: usize) -> (f64, f64) {
    use emsc::sim::trace::col;
    let o = RunOpts {
        soc0: Some(0.3),
        ..Default::default()
    };
    let r = run_vm(stem, strategy, &full_load_from_50(), &o);
    let tr = &r.trace;
    let (time, v, on, tm) = (
        tr.column(col::TIME_S),
        tr.column(col::SPEED_KMH),
        tr.column(col::ENGINE_ON),
        tr.column(boost_col),
    );
    let k = (0..v.len()).find(|&k| v[k] >= 110.0).expect("never reached 110 km/h");
    let boost = (0..k)
        .filter(|&j| time[j] > 21.0 && on[j] > 0.5 && tm[j] > 20.0)
        .count();
    (time[k] - 20.0, boost as f64 * 0.1)
}
