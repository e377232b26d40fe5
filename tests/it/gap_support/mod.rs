//! Shared helpers of the `gap_*` tests: bundled data, vehicles, strategies.
#![allow(dead_code)]

use emsc::gap::columns::{self, ColumnMap};
use emsc::gap::import::{self, Run};
use emsc::hcu::Controller;
use emsc::vehicle::VehicleSpec;
use std::path::{Path, PathBuf};

pub const DT: f64 = 0.5;

/// The model step of a bundled vehicle's (or data folder's) gap replays:
/// the one `emsc gap` chooses for them without `--dt`, the coarsest at which
/// no replay oscillates (`gap_step.rs`). V3 and the ANL Camry oscillate at
/// 0.5 s (their strategies' one-step feedback against the driver's gain)
/// and are sound at 0.2 s; [`sound`] checks every report.
pub fn step_for(stem: &str) -> f64 {
    match stem {
        "v3_p2_phev" | "anl_camry" => 0.2,
        _ => DT,
    }
}

/// `r`, checked for replays that oscillate at its step (none may).
pub fn sound(r: emsc::gap::report::Report) -> emsc::gap::report::Report {
    let why: Vec<String> = r.oscillating_runs.iter().map(|o| o.why()).collect();
    assert!(
        why.is_empty(),
        "replayed at a step where the closed loop oscillates: {why:?}"
    );
    r
}

pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).to_path_buf()
}

pub fn spec(stem: &str) -> VehicleSpec {
    let p = root().join("vehicles").join(format!("{stem}.ron"));
    emsc::vehicle::parse(&p.display().to_string(), &std::fs::read_to_string(&p).unwrap()).unwrap()
}

/// The vehicle's strategy compiled to bytecode for its model step
/// [`step_for`] (a factory of VM controllers).
pub fn factory(stem: &str, spec: &VehicleSpec) -> impl Fn() -> Box<dyn Controller> + Sync {
    factory_dt(stem, spec, step_for(stem))
}

/// [`factory`] for a model step `dt`, s.
pub fn factory_dt(stem: &str, spec: &VehicleSpec, dt: f64) -> impl Fn() -> Box<dyn Controller> + Sync {
    let vpath = root().join("vehicles").join(format!("{stem}.ron"));
    let spath = vpath.parent().unwrap().join(&spec.strategy);
    let vfile = emsc::diag::SourceFile::new(vpath.display().to_string(), std::fs::read_to_string(&vpath).unwrap());
    let sfile = emsc::diag::SourceFile::new(spath.display().to_string(), std::fs::read_to_string(&spath).unwrap());
    let acts = spec.actuators();
    let ctx = emsc::VehicleContext {
        file: &vfile,
        calibration: &spec.calibration,
        actuators: &acts,
        architecture: spec.architecture(),
    };
    let c = emsc::compile(&emsc::CompileInput::new(&sfile, Some(ctx), dt)).unwrap_or_else(|d| panic!("{d:?}"));
    let chunk = c.chunk.clone();
    move || -> Box<dyn Controller> { Box::new(emsc::vm::Vm::new(chunk.clone()).unwrap()) }
}

pub fn map(name: &str) -> ColumnMap {
    let p = root().join("measured").join(format!("{name}.ron"));
    columns::parse(name, &std::fs::read_to_string(p).unwrap()).unwrap()
}

/// Runs of a bundled folder whose file name passes `keep`, sorted, at the
/// folder's step [`step_for`].
pub fn runs(dir: &str, map: &ColumnMap, keep: impl Fn(&str) -> bool) -> Vec<Run> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(root().join("measured").join(dir))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| keep(&p.file_name().unwrap().to_string_lossy()))
        .collect();
    files.sort();
    use rayon::prelude::*;
    let dt = step_for(dir);
    files.par_iter().map(|f| import::import(f, map, dt).unwrap()).collect()
}

/// Model step of the CO2MPAS hybrid's replays (its strategy needs ≤ 0.2 s).
pub const CO2MPAS_DT: f64 = 0.1;

/// The CO2MPAS hybrid's one run (its cold WLTC) on the `CO2MPAS_DT` grid.
pub fn co2mpas_run() -> Run {
    let f = root().join("measured/co2mpas_hev/hev_p0p2_gasoline_WLTP-H.csv.gz");
    import::import(&f, &map("co2mpas_hev"), CO2MPAS_DT).unwrap()
}

pub fn pearson(x: &[f64], y: &[f64]) -> f64 {
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for (a, b) in x.iter().zip(y) {
        sxy += (a - mx) * (b - my);
        sxx += (a - mx).powi(2);
        syy += (b - my).powi(2);
    }
    sxy / (sxx * syy).sqrt()
}

/// The base calibration is physical and never worse: every fitted value
/// within its effect's base range, and the base runs' energy error not
/// larger after the fit than before.
pub fn assert_base_fit_physical(r: &emsc::gap::report::Report) {
    let cat = emsc::gap::effects::catalogue();
    for p in &r.base_fit.params {
        let e = cat.iter().find(|e| e.name() == p.effect).unwrap();
        let q = e.params().iter().position(|n| *n == p.name).unwrap();
        let (lo, hi) = e.base_bounds()[q];
        assert!(
            (lo..=hi).contains(&p.value),
            "{} {} = {} outside {lo}..{hi}",
            p.effect,
            p.name,
            p.value
        );
        // Every fitted value carries a standard error; one wider than the
        // whole range is flagged as not determined.
        let se = p
            .std_error
            .unwrap_or_else(|| panic!("{} {}: no standard error", p.effect, p.name));
        assert!(se.is_finite() && se >= 0.0, "{} {}: se {se}", p.effect, p.name);
        assert_eq!(p.undetermined, se > hi - lo, "{} {}", p.effect, p.name);
    }
    // No kept effect widens the target's held-out gap (closed-loop re-run).
    let t = &r.gap.target;
    assert!(
        t.after.energy_rel_error_mean_abs <= t.before.energy_rel_error_mean_abs + 5e-4,
        "selected {:?} widen the target gap {} -> {}",
        r.selected,
        t.before.energy_rel_error_mean_abs,
        t.after.energy_rel_error_mean_abs
    );
    assert!(
        r.base_fit.after.energy_rel_error_mean_abs <= r.base_fit.before.energy_rel_error_mean_abs,
        "base fit made it worse: {} -> {}",
        r.base_fit.before.energy_rel_error_mean_abs,
        r.base_fit.after.energy_rel_error_mean_abs
    );
}

/// The `strategy` effect is named exactly when its score, or its best
/// pair's, clears the 3 % margin and beats every physical effect's
/// first-round score; it is named with a physical effect only when that
/// pair scores better than the strategy alone.
pub fn assert_strategy_naming_rule(r: &emsc::gap::report::Report) {
    let st = r.strategy.as_ref().expect("a strategy effect");
    let best_physical = r
        .effects
        .iter()
        .filter(|e| e.rank == Some(1))
        .map(|e| e.cv_score)
        .fold(f64::NEG_INFINITY, f64::max);
    let best = st
        .joint
        .first()
        .map(|j| j.score)
        .unwrap_or(f64::NEG_INFINITY)
        .max(st.score);
    assert_eq!(st.named, best > 0.03 && best > best_physical);
    assert_eq!(
        st.named_with.is_some(),
        st.named && st.joint.first().is_some_and(|j| j.score > st.score)
    );
    // One pair per physical effect, best score first.
    assert!(st.joint.windows(2).all(|w| w[0].score >= w[1].score));
    assert!(st.joint.iter().all(|j| j.effect != "strategy"));
}
