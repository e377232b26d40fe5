//! `emsc identify`: read a hybrid's strategy calibration off its logs. The
//! strategy file marks which values are free (`fit`); the compiled strategy
//! is replayed open loop on the logs (`replay`), its engine decisions and
//! machine power compared with the log's (`metrics`), and the free values
//! searched for the best agreement on the fitting runs (`search`); held-out
//! runs are only judged. The result is the input file with the fitted
//! numbers written in (`emit`). Method and limits: `docs/identify.md`.

pub mod baseline;
pub mod emit;
pub mod error;
pub mod free;
pub mod guess;
pub mod html;
pub mod listing;
pub mod log_inputs;
pub mod metrics;
pub mod pictures;
pub mod replay;
pub mod search;

pub use error::IdentifyError;
pub use metrics::Agreement;

use crate::measured::import::Run;
use crate::setup::Setup;
use free::{Free, Target};
use log_inputs::LogRun;
use metrics::Tally;
use replay::{replay, Decisions};
use search::{Problem, Role};
use serde::Serialize;

/// One free value before and after.
#[derive(Clone, Debug, Serialize, schemars::JsonSchema)]
pub struct ValueReport {
    pub name: String,
    /// Declared unit; values below are in it.
    pub unit: String,
    pub prior: f64,
    pub fitted: f64,
    pub lo: Option<f64>,
    pub hi: Option<f64>,
    pub role: Role,
    /// Ended on a bound of its range (the range may be too narrow).
    pub at_bound: bool,
    /// Decision values: the part of the range that fits as well (within
    /// 0.1 % of the decisions), the values it trades with scanned again
    /// (a profile, docs/identify.md); a wide one means the runs
    /// do not pin the value. Split values: ± one standard error.
    pub plausible: Option<(f64, f64)>,
    /// Decision values: the values that moved to make up for this one where
    /// the profile widened its `plausible` range beyond what fits with the
    /// others held (e.g. a hysteresis factor and the threshold it scales).
    pub trades_with: Vec<String>,
    /// Split values: how far the fitting runs disagree on the value, as a
    /// leave-one-run-out jackknife (four blocks of time with fewer than
    /// three runs; cross-fitted within the fitting data, in the value's
    /// unit; `None` with fewer than three groups informing it).
    /// A misfit between model and car shows here and not in the standard
    /// error, which assumes the residual is noise.
    pub run_spread: Option<f64>,
}

/// " (trading with a, b)" after a range that fits as well, or nothing.
pub fn trading(with: &[String]) -> String {
    if with.is_empty() {
        String::new()
    } else {
        format!(" (trading with {})", with.join(", "))
    }
}

impl ValueReport {
    /// A split value's standard error (half its `plausible` range), in its unit.
    pub fn std_error(&self) -> Option<f64> {
        match (self.role, self.plausible) {
            (Role::Split, Some((a, b))) => Some(0.5 * (b - a)),
            _ => None,
        }
    }
}

/// Agreement of one run, before and after.
#[derive(Clone, Debug, Serialize, schemars::JsonSchema)]
pub struct RunReport {
    pub name: String,
    /// `fit` or `holdout`.
    pub set: &'static str,
    pub prior: Agreement,
    pub identified: Agreement,
}

/// Everything `emsc identify` found.
#[derive(Clone, Debug, Serialize, schemars::JsonSchema)]
pub struct Report {
    pub strategy: String,
    pub vehicle: String,
    pub fit_runs: Vec<String>,
    pub holdout_runs: Vec<String>,
    pub values: Vec<ValueReport>,
    /// Pooled over the fitting runs.
    pub fit_prior: Agreement,
    pub fit_identified: Agreement,
    /// Pooled over the held-out runs (nothing of them was used to fit).
    pub holdout_prior: Option<Agreement>,
    pub holdout_identified: Option<Agreement>,
    /// Held-out windows of the fitting runs: (from, to) s; `to` open (to the
    /// end of the run) is JSON `null`.
    #[schemars(with = "Vec<(f64, Option<f64>)>")]
    pub held_windows: Vec<(f64, f64)>,
    pub held_windows_prior: Option<Agreement>,
    pub held_windows_identified: Option<Agreement>,
    /// A depth-4 decision tree on speed, wheel power and SOC, fitted on the
    /// same steps: what a stateless rule reaches.
    pub baseline: Baseline,
    pub runs: Vec<RunReport>,
    /// Inputs the logs do not hold and what was assumed for them.
    pub assumptions: Vec<String>,
    /// Strategy compiles + replays the search made.
    pub evaluations: usize,
    /// What the search started from instead of the prior, read off the
    /// logs (`guess`; empty when no guess fitted better).
    pub first_guesses: Vec<FirstGuess>,
}

/// A first guess read off the fitting runs that the search started from.
#[derive(Clone, Debug, Serialize, schemars::JsonSchema)]
pub struct FirstGuess {
    /// The param or table.
    pub name: String,
    /// Where the numbers come from.
    pub source: String,
    /// The values in their declared unit: a param's, or the free cells of a
    /// table the guess set, in the table's order (`cells` names them).
    pub values: Vec<f64>,
    pub cells: Vec<String>,
    pub unit: String,
}

/// The identified strategy and its report.
#[derive(Clone, Debug)]
pub struct Identified {
    /// The strategy text with the fitted values.
    pub text: String,
    pub report: Report,
    /// What `html::page` draws.
    pub pictures: pictures::Pictures,
}

/// What to identify on.
pub struct Input<'a> {
    /// The strategy compiled for the vehicle (with the step the logs were imported at).
    pub setup: &'a Setup,
    pub fit: &'a [Run],
    pub holdout: &'a [Run],
    /// Time windows (s) of the fitting runs held out: the replay runs
    /// through them (the strategy's state carries over) but the fit never
    /// counts their steps; they are judged like held-out runs.
    pub held_windows: &'a [(f64, f64)],
    /// Steps of each fitting run held out the same way (empty: none), e.g.
    /// the other parity of its cross-validation blocks (`emsc gap`).
    pub held_steps: &'a [Vec<bool>],
    /// Start the search from first guesses read off the fitting runs
    /// where they fit better than the prior (`guess`), instead of from the
    /// prior alone (the CLI's default; `--from-prior` is `false`).
    /// docs/identify.md says what it gives and costs.
    pub first_guesses: bool,
}

/// The depth-4 tree's engine-on agreement on the same steps.
#[derive(Clone, Debug, Serialize, schemars::JsonSchema)]
pub struct Baseline {
    pub fit: f64,
    pub holdout: Option<f64>,
    pub held_windows: Option<f64>,
}

fn logs(setup: &Setup, runs: &[Run]) -> Result<Vec<LogRun>, IdentifyError> {
    let dt = setup.compiled.chunk.dt_s;
    if let Some(r) = runs.iter().find(|r| (r.dt_s - dt).abs() > 1e-9 * dt) {
        return Err(IdentifyError::StepMismatch {
            run: r.name.clone(),
            run_dt_s: r.dt_s,
            strategy_dt_s: dt,
        });
    }
    let read: Vec<usize> = setup.compiled.program.inputs.iter().map(|i| i.signal).collect();
    runs.iter()
        .map(|r| log_inputs::prepare(r, &setup.plant, &read))
        .collect()
}

/// The free values of the setup's strategy, refusing any the vehicle file
/// calibrates (the fitted value would not take effect).
pub fn free_values(setup: &Setup) -> Result<Vec<Free>, IdentifyError> {
    let p = &setup.compiled.program;
    let free = free::free_values(p);
    if free.is_empty() {
        return Err(IdentifyError::NothingFree {
            strategy: setup.strategy.name.clone(),
        });
    }
    for f in &free {
        let (name, calibrated) = match f.target {
            Target::Param(i) => (&p.params[i].name, p.params[i].from_calibration),
            Target::Cell { table, .. } => (&p.tables[table].name, p.tables[table].from_calibration),
        };
        if calibrated {
            return Err(IdentifyError::CalibratedByVehicle {
                vehicle: setup.vehicle.file.name.clone(),
                name: name.clone(),
            });
        }
    }
    Ok(free)
}

/// Open-loop replay of the setup's strategy as it is (no fitting): per run
/// and pooled agreement.
pub fn replay_runs(setup: &Setup, runs: &[Run]) -> Result<(Vec<(String, Agreement)>, Agreement), IdentifyError> {
    if runs.is_empty() {
        return Err(IdentifyError::NoRuns);
    }
    let logs = logs(setup, runs)?;
    let decisions = replay_logs(&mut setup.controller(), &setup.plant, &logs);
    let (pooled, each) = tally(&logs, &decisions, &vec![None; logs.len()]);
    Ok((logs.iter().map(|l| l.name.clone()).zip(each).collect(), pooled))
}

/// Every log replayed through `vm`.
fn replay_logs(vm: &mut crate::vm::Vm, plant: &crate::sim::Plant, logs: &[LogRun]) -> Vec<Decisions> {
    logs.iter()
        .map(|l| {
            let mut d = Decisions::with_capacity(l.n());
            replay(vm, plant, l, &mut d);
            d
        })
        .collect()
}

/// The replays of `pb`'s runs at the free values `x`.
fn decisions_at(pb: &Problem, x: &[f64]) -> Result<Vec<Decisions>, IdentifyError> {
    let mut vm = pb.vm_at(x).ok_or_else(|| IdentifyError::Prior {
        reason: "the values judged do not compile".into(),
    })?;
    Ok(replay_logs(&mut vm, pb.plant, pb.runs))
}

/// Pooled and per-run agreement of the replays `d` on the steps `masks` count.
fn tally(logs: &[LogRun], d: &[Decisions], masks: &[Option<Vec<bool>>]) -> (Agreement, Vec<Agreement>) {
    let mut pooled = Tally::default();
    let mut each = Vec::new();
    for ((l, d), m) in logs.iter().zip(d).zip(masks) {
        let mut t = Tally::default();
        t.add(l, d, m.as_deref());
        pooled.add(l, d, m.as_deref());
        each.push(t.finish());
    }
    (pooled.finish(), each)
}

/// One report row per run, before and after.
fn run_reports(
    logs: &[LogRun],
    prior: Vec<Agreement>,
    identified: Vec<Agreement>,
    set: &'static str,
    suffix: &str,
) -> Vec<RunReport> {
    logs.iter()
        .zip(prior.into_iter().zip(identified))
        .map(|(l, (p, i))| RunReport {
            name: format!("{}{suffix}", l.name),
            set,
            prior: p,
            identified: i,
        })
        .collect()
}

/// Per step of `l`: inside one of `windows` (s)?
fn in_windows(l: &LogRun, windows: &[(f64, f64)]) -> Vec<bool> {
    (0..l.n())
        .map(|k| {
            let t = k as f64 * l.dt_s;
            windows.iter().any(|&(a, b)| t >= a && t < b)
        })
        .collect()
}

fn pct(x: f64) -> String {
    format!("{:.1} %", 100.0 * x)
}

/// Identify the free values on `input.fit`, judge on `input.holdout`.
pub fn identify(input: &Input) -> Result<Identified, IdentifyError> {
    let setup = input.setup;
    if input.fit.is_empty() {
        return Err(IdentifyError::NoRuns);
    }
    let free = free_values(setup)?;
    let fit_logs = logs(setup, input.fit)?;
    let hold_logs = logs(setup, input.holdout)?;
    let program = &setup.compiled.program;
    let base = setup.vehicle.spec.calibration.clone();
    let dt_s = setup.compiled.chunk.dt_s;
    let windows = input.held_windows;
    if !input.held_steps.is_empty() {
        let bad = input.held_steps.len() != fit_logs.len()
            || input.held_steps.iter().zip(&fit_logs).any(|(h, l)| h.len() != l.n());
        if bad {
            return Err(IdentifyError::HeldSteps {
                runs: fit_logs.len(),
                given: input.held_steps.len(),
            });
        }
    }
    // Per fitting run, the held-out steps: in a window, or marked.
    let held: Vec<Option<Vec<bool>>> = fit_logs
        .iter()
        .enumerate()
        .map(|(r, l)| {
            let steps = input.held_steps.get(r);
            (!windows.is_empty() || steps.is_some()).then(|| {
                let w = in_windows(l, windows);
                (0..l.n())
                    .map(|k| w[k] || steps.is_some_and(|s| s.get(k).copied().unwrap_or(false)))
                    .collect()
            })
        })
        .collect();
    let masks: Vec<Option<Vec<bool>>> = held
        .iter()
        .map(|h| h.as_ref().map(|h| h.iter().map(|x| !x).collect()))
        .collect();
    let counted: usize = fit_logs
        .iter()
        .zip(&masks)
        .map(|(l, m)| m.as_ref().map(|m| m.iter().filter(|x| **x).count()).unwrap_or(l.n()))
        .sum();
    if counted == 0 {
        return Err(IdentifyError::NothingToFit);
    }
    let pb = Problem::new(
        &setup.strategy,
        &setup.vehicle,
        &base,
        &setup.plant,
        program,
        &free,
        dt_s,
        &fit_logs,
        masks.clone(),
    );
    let found = search::search(&pb, input.first_guesses);
    let prior_x: Vec<f64> = free.iter().map(|f| f.prior).collect();
    // Each point replayed once; the fit, the held-out parts and the
    // pictures are tallies of the same replays.
    let (fit_d_prior, fit_d) = (decisions_at(&pb, &prior_x)?, decisions_at(&pb, &found.x)?);
    let (fit_prior, fit_prior_each) = tally(&fit_logs, &fit_d_prior, &masks);
    let (fit_identified, fit_each) = tally(&fit_logs, &fit_d, &masks);
    let tree = baseline::Tree::fit(&fit_logs, &masks);
    let mut base_line = Baseline {
        fit: tree.agreement(&fit_logs, &masks),
        holdout: None,
        held_windows: None,
    };
    let mut runs = run_reports(&fit_logs, fit_prior_each, fit_each, "fit", "");
    let (mut held_windows_prior, mut held_windows_identified) = (None, None);
    if held.iter().any(|h| h.is_some()) {
        // Judged: the held-out steps (a run with none held has none judged).
        let inside: Vec<Option<Vec<bool>>> = held
            .iter()
            .zip(&fit_logs)
            .map(|(h, l)| Some(h.clone().unwrap_or_else(|| vec![false; l.n()])))
            .collect();
        let (p, pe) = tally(&fit_logs, &fit_d_prior, &inside);
        let (i, ie) = tally(&fit_logs, &fit_d, &inside);
        runs.extend(run_reports(&fit_logs, pe, ie, "holdout", " (held-out part)"));
        base_line.held_windows = Some(tree.agreement(&fit_logs, &inside));
        held_windows_prior = Some(p);
        held_windows_identified = Some(i);
    }
    let (mut holdout_prior, mut holdout_identified) = (None, None);
    let mut hold_d = Vec::new();
    if !hold_logs.is_empty() {
        let all = vec![None; hold_logs.len()];
        let hp = Problem::new(
            &setup.strategy,
            &setup.vehicle,
            &base,
            &setup.plant,
            program,
            &free,
            dt_s,
            &hold_logs,
            all.clone(),
        );
        hold_d = decisions_at(&hp, &found.x)?;
        let (p, pe) = tally(&hold_logs, &decisions_at(&hp, &prior_x)?, &all);
        let (i, ie) = tally(&hold_logs, &hold_d, &all);
        runs.extend(run_reports(&hold_logs, pe, ie, "holdout", ""));
        base_line.holdout = Some(tree.agreement(&hold_logs, &all));
        holdout_prior = Some(p);
        holdout_identified = Some(i);
    }
    let values: Vec<ValueReport> = free
        .iter()
        .zip(&found.x)
        .zip(&found.roles)
        .enumerate()
        .map(|(k, ((f, &x), &role))| {
            let tol = 1e-9 * (f.hi - f.lo).abs().max(1.0);
            ValueReport {
                name: f.name.clone(),
                unit: f.unit.clone(),
                prior: f.shown(f.prior),
                fitted: f.shown(x),
                lo: f.lo.is_finite().then(|| f.shown(f.lo)),
                hi: f.hi.is_finite().then(|| f.shown(f.hi)),
                role,
                at_bound: role != Role::Unidentified && ((x - f.lo).abs() < tol || (x - f.hi).abs() < tol),
                plausible: match (role, found.plausible[k], found.std_error[k]) {
                    (Role::Unidentified, _, _) => None,
                    (_, Some((a, b)), _) => Some((f.shown(a), f.shown(b))),
                    (Role::Split, None, se) if se.is_finite() => Some((f.shown(x - se), f.shown(x + se))),
                    _ => None,
                },
                trades_with: found.trades_with[k].iter().map(|&j| free[j].name.clone()).collect(),
                run_spread: match (role, found.run_spread[k]) {
                    (Role::Split, d) if d.is_finite() => Some(f.shown(x + d) - f.shown(x)),
                    _ => None,
                },
            }
        })
        .collect();
    let mut assumptions: Vec<String> = input
        .fit
        .iter()
        .chain(input.holdout)
        .flat_map(|r| r.warnings.iter().map(|w| format!("implausible: {w}")))
        .collect();
    for l in fit_logs.iter().chain(&hold_logs) {
        for a in &l.assumed {
            let s = format!("{}: {a}", l.name);
            if !assumptions.contains(&s) {
                assumptions.push(s);
            }
        }
    }
    let fit_names: Vec<String> = fit_logs.iter().map(|l| l.name.clone()).collect();
    let hold_names: Vec<String> = hold_logs.iter().map(|l| l.name.clone()).collect();
    let mut block = vec![
        format!(
            "fitted on {} (vehicle {})",
            fit_names.join(", "),
            setup.vehicle.file.name
        ),
        format!(
            "engine-on agreement on them {} -> {} ({} free values, {} not identifiable from these runs)",
            pct(fit_prior.engine_on_agreement),
            pct(fit_identified.engine_on_agreement),
            free.len(),
            found.roles.iter().filter(|r| **r == Role::Unidentified).count()
        ),
    ];
    if let (Some(p), Some(i)) = (&held_windows_prior, &held_windows_identified) {
        let w: Vec<String> = windows
            .iter()
            .map(|(a, b)| {
                if b.is_finite() {
                    format!("{a}-{b} s")
                } else {
                    format!("{a} s-end")
                }
            })
            .collect();
        block.push(format!(
            "held-out {}: engine-on agreement {} -> {}",
            if w.is_empty() {
                "steps".to_string()
            } else {
                format!("windows {}", w.join(", "))
            },
            pct(p.engine_on_agreement),
            pct(i.engine_on_agreement)
        ));
    }
    if let (Some(p), Some(i)) = (&holdout_prior, &holdout_identified) {
        block.push(format!(
            "held out {}: engine-on agreement {} -> {}",
            hold_names.join(", "),
            pct(p.engine_on_agreement),
            pct(i.engine_on_agreement)
        ));
    }
    let text = emit::rewrite(&setup.strategy.text, &setup.compiled.ast, &free, &found.x, &block);
    let mut pics = pictures::Pictures::default();
    for (logs, d, set) in [(&fit_logs, &fit_d, "fit"), (&hold_logs, &hold_d, "holdout")] {
        pics.runs
            .extend(logs.iter().zip(d.iter()).map(|(l, d)| pictures::samples(l, d, set)));
    }
    let identified: Vec<bool> = found.roles.iter().map(|r| *r != Role::Unidentified).collect();
    (pics.tables, pics.params) = pictures::calibration(program, &free, &found.x, &identified);
    Ok(Identified {
        text,
        report: Report {
            strategy: setup.strategy.name.clone(),
            vehicle: setup.vehicle.file.name.clone(),
            fit_runs: fit_names,
            holdout_runs: hold_names,
            values,
            fit_prior,
            fit_identified,
            holdout_prior,
            holdout_identified,
            held_windows: windows.to_vec(),
            held_windows_prior,
            held_windows_identified,
            baseline: base_line,
            runs,
            assumptions,
            evaluations: found.evaluations,
            first_guesses: found
                .first_guesses
                .iter()
                .map(|t| FirstGuess {
                    name: t.name.clone(),
                    source: t.source.clone(),
                    values: t.values.iter().map(|&(i, v)| free[i].shown(v)).collect(),
                    cells: t.values.iter().map(|&(i, _)| free[i].name.clone()).collect(),
                    unit: t.values.first().map(|&(i, _)| free[i].unit.clone()).unwrap_or_default(),
                })
                .collect(),
        },
        pictures: pics,
    })
}
