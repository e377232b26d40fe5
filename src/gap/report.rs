//! The report: JSON (schema in docs/gap.md) and a text summary.

use super::effects::Scope;
use super::r#where::Share;
use serde::Serialize;
use std::fmt::Write;

#[derive(Clone, Debug, Serialize, schemars::JsonSchema)]
pub struct GapRun {
    pub run: String,
    pub measured_kwh: f64,
    pub simulated_kwh: f64,
    /// (simulated − measured) / measured; `None` (JSON `null`) when the run
    /// measured no energy (e.g. a window with zero fuel): no relative error.
    pub rel_error: Option<f64>,
}

impl GapRun {
    pub fn new(run: String, measured_kwh: f64, simulated_kwh: f64) -> GapRun {
        let e = (simulated_kwh - measured_kwh) / measured_kwh;
        GapRun {
            run,
            measured_kwh,
            simulated_kwh,
            rel_error: (measured_kwh != 0.0 && e.is_finite()).then_some(e),
        }
    }
}

#[derive(Clone, Debug, Serialize, schemars::JsonSchema)]
pub struct GapSet {
    /// Means over the runs with a relative error (the others in `excluded`).
    pub energy_rel_error_mean_abs: f64,
    pub mean_rel_error: f64,
    pub per_run: Vec<GapRun>,
    /// Runs without a relative error, left out of the means.
    pub excluded: Vec<String>,
}

impl GapSet {
    pub fn new(per_run: Vec<GapRun>) -> GapSet {
        let errs: Vec<f64> = per_run.iter().filter_map(|r| r.rel_error).collect();
        let n = errs.len().max(1) as f64;
        GapSet {
            energy_rel_error_mean_abs: errs.iter().map(|e| e.abs()).sum::<f64>() / n,
            mean_rel_error: errs.iter().sum::<f64>() / n,
            excluded: per_run
                .iter()
                .filter(|r| r.rel_error.is_none())
                .map(|r| r.run.clone())
                .collect(),
            per_run,
        }
    }
    /// Standard deviation of the relative errors; `None` with fewer than two.
    pub fn spread(&self) -> Option<f64> {
        let errs: Vec<f64> = self.per_run.iter().filter_map(|r| r.rel_error).collect();
        let n = errs.len() as f64;
        if n < 2.0 {
            return None;
        }
        let m = self.mean_rel_error;
        Some((errs.iter().map(|e| (e - m).powi(2)).sum::<f64>() / (n - 1.0)).sqrt())
    }
}

/// One target run's largest residual shares, before the effects (where
/// that run's own gap sits).
#[derive(Clone, Debug, Serialize, schemars::JsonSchema)]
pub struct RunWhere {
    pub run: String,
    /// At most three bins of the run's primary channel, those whose share of
    /// the residual differs most from their share of the time first.
    pub shares: Vec<super::r#where::Share>,
}

#[derive(Clone, Debug, Serialize, schemars::JsonSchema)]
pub struct GapPair {
    pub before: GapSet,
    /// With the chosen effects. For holdout runs this is *cross-fitted*:
    /// their per-run values are fitted on the run's own alternate blocks.
    pub after: GapSet,
    /// Holdout runs only: the *forecast*, with nothing of the run used
    /// (per-run values predicted from covariates, `forecast_relations`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub forecast: Option<GapSet>,
}

#[derive(Clone, Debug, Serialize, schemars::JsonSchema)]
pub struct Gap {
    pub target: GapPair,
    pub holdout: GapPair,
}

#[derive(Clone, Debug, Serialize, schemars::JsonSchema)]
pub struct BaseParam {
    pub effect: String,
    pub name: String,
    pub value: f64,
    /// The value sits at an end of its base range (`docs/gap.md`): the data
    /// ask for more than a healthy car explains.
    pub at_bound: bool,
    /// Standard error from the linearised fit (`null` where it cannot be estimated).
    pub std_error: Option<f64>,
    /// The base runs do not determine it (its standard error was wider than
    /// its whole base range): it is left at nominal (0) and the other base
    /// parameters are fitted without it.
    pub undetermined: bool,
}

#[derive(Clone, Debug, Serialize, schemars::JsonSchema)]
pub struct BaseFit {
    pub params: Vec<BaseParam>,
    pub before: GapSet,
    pub after: GapSet,
    /// The fit did not lower the base runs' energy error, so the
    /// uncalibrated model was kept.
    pub kept_uncalibrated: bool,
}

#[derive(Clone, Debug, Serialize, schemars::JsonSchema)]
pub struct PerRunValue {
    pub run: String,
    /// `target` or `holdout`.
    pub set: String,
    pub value: f64,
    /// Further quantities of the effect for the run, named with their unit
    /// (e.g. `charge_limit_kw` beside a discharge limit); empty for most.
    pub more: Vec<(String, f64)>,
}

#[derive(Clone, Debug, Serialize, schemars::JsonSchema)]
pub struct EffectReport {
    pub name: String,
    pub scope: Scope,
    pub params: Vec<(String, f64)>,
    pub selected: bool,
    pub rank: Option<usize>,
    /// Held-out reduction of the residual (share of the initial held-out SSE).
    pub cv_gain: f64,
    pub cv_score: f64,
    /// Consistency of the gain over runs (or blocks); `None` (JSON `null`,
    /// text `n/a`) where it cannot be computed, e.g. with fewer than 3 runs.
    pub t_stat: Option<f64>,
    /// Mean |relative energy error| of the target runs, held-out, before/after adding the effect (linearised).
    pub cv_gap_before: f64,
    pub cv_gap_after: f64,
    pub value_unit: String,
    pub per_run: Vec<PerRunValue>,
}

#[derive(Clone, Debug, Serialize, schemars::JsonSchema)]
pub struct RunSets {
    pub base: Vec<String>,
    pub target: Vec<String>,
    pub holdout: Vec<String>,
}

#[derive(Clone, Debug, Serialize, schemars::JsonSchema)]
pub struct ImportInfo {
    pub run: String,
    pub offset_s: f64,
    pub duration_s: f64,
    /// How well the base model's replay followed the logged speed (target
    /// and holdout runs; `None` for base runs).
    pub follow: Option<super::follow::Follow>,
    /// Implausible values found on import.
    pub warnings: Vec<String>,
}

#[derive(Clone, Debug, Serialize, schemars::JsonSchema)]
pub struct TracePlot {
    pub run: String,
    pub channel: String,
    pub dt_s: f64,
    pub measured: Vec<f64>,
    pub before: Vec<f64>,
    pub after: Vec<f64>,
}

#[derive(Clone, Debug, Serialize, schemars::JsonSchema)]
pub struct Report {
    pub vehicle: String,
    /// The model step the runs were imported and replayed at, s.
    pub dt_s: f64,
    pub primary_channel: String,
    pub runs: RunSets,
    pub import: Vec<ImportInfo>,
    pub known_input: bool,
    pub base_fit: BaseFit,
    pub r#where: Vec<Share>,
    pub where_per_run: Vec<RunWhere>,
    /// The decision channel: where the replayed strategy's engine on/off
    /// differs from the car's (`None` without logged engine speed, or with
    /// `--measured-split`, where the car's is imposed).
    pub decisions: Option<super::decisions::Decisions>,
    /// The battery balance of the replay against the car's, and the gap at
    /// the car's balance (`None` without logged battery power and fuel or
    /// CO2, or with `--measured-split`, where the car's is imposed).
    pub battery_balance: Option<super::balance::BatteryBalance>,
    /// The `strategy` effect (the strategy's free calibration re-identified
    /// on the target runs' blocks), when the strategy marks values `fit`.
    pub strategy: Option<super::strategy::StrategyEffect>,
    pub where_after: Vec<Share>,
    pub effects: Vec<EffectReport>,
    pub selected: Vec<String>,
    /// Effects the selection chose but the closed-loop re-runs did not keep, with why.
    pub dropped: Vec<String>,
    pub gap: Gap,
    /// Mean |relative error| on the holdout runs from the linearised predictions.
    pub linear_holdout_gap_after: f64,
    /// How the forecast predicts each per-run parameter for an unseen run.
    pub forecast_relations: Vec<super::forecast::Relation>,
    /// Spread (standard deviation) of the base runs' relative errors after
    /// the base fit; `None` with fewer than two base runs (not estimated).
    pub noise_rel: Option<f64>,
    /// The smallest cut of the target's held-out mean |energy error| that
    /// counts as real: the configured cut, or twice the base-run spread over
    /// √(target runs) when that is larger (the scatter of a mean over that
    /// many runs).
    pub gap_cut_floor: f64,
    /// Runs left out of fitting and scoring: the model did not follow them.
    pub excluded_runs: Vec<super::exclude::Excluded>,
    /// Runs whose replay with the vehicle as written oscillates at the model
    /// step (kept, but their figures are the oscillation's; `oscillation.rs`).
    pub oscillating_runs: Vec<super::oscillation::Oscillating>,
    pub verdict: String,
    #[serde(skip)]
    pub traces: Vec<TracePlot>,
}

impl Report {
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}")) + "\n"
    }

    pub fn to_text(&self) -> String {
        let mut s = String::new();
        let pct = |x: f64| x * 100.0;
        let _ = writeln!(
            s,
            "emsc gap  vehicle {}  primary channel {}  step {} s",
            self.vehicle, self.primary_channel, self.dt_s
        );
        let _ = writeln!(
            s,
            "runs: {} base, {} target, {} holdout{}",
            self.runs.base.len(),
            self.runs.target.len(),
            self.runs.holdout.len(),
            if self.known_input {
                " (measured aux power fed as a known input)"
            } else {
                ""
            }
        );
        let _ = writeln!(
            s,
            "\nbase fit ({} runs): mean |energy error| {:.1} % → {:.1} %",
            self.runs.base.len(),
            pct(self.base_fit.before.energy_rel_error_mean_abs),
            pct(self.base_fit.after.energy_rel_error_mean_abs)
        );
        for p in &self.base_fit.params {
            let flag = if p.at_bound { "  (at the end of its range)" } else { "" };
            let se = match p.std_error {
                _ if p.undetermined => {
                    "  (not determined by the base runs: standard error wider than its range; left at nominal)".into()
                }
                Some(e) => format!(" ± {e:.4}"),
                None => "  (standard error n/a)".into(),
            };
            let _ = writeln!(s, "  {:<18} {:<20} {:>10.4}{se}{flag}", p.effect, p.name, p.value);
        }
        if self.base_fit.kept_uncalibrated {
            let _ = writeln!(
                s,
                "  the fit did not lower the base runs' energy error: the uncalibrated model is kept"
            );
        }
        let _ = writeln!(
            s,
            "\ngap before effects: target mean {:+.1} % (mean |error| {:.1} %){}",
            pct(self.gap.target.before.mean_rel_error),
            pct(self.gap.target.before.energy_rel_error_mean_abs),
            if self.runs.holdout.is_empty() {
                String::new()
            } else {
                format!(
                    ", holdout mean {:+.1} % (|error| {:.1} %)",
                    pct(self.gap.holdout.before.mean_rel_error),
                    pct(self.gap.holdout.before.energy_rel_error_mean_abs)
                )
            }
        );
        let mut excluded: Vec<&str> = [&self.gap.target.before, &self.gap.holdout.before, &self.base_fit.before]
            .iter()
            .flat_map(|g| g.excluded.iter().map(String::as_str))
            .collect();
        excluded.dedup();
        if !excluded.is_empty() {
            let _ = writeln!(
                s,
                "  left out of the means (no measured energy, so no relative error): {}",
                excluded.join(", ")
            );
        }
        let lost: Vec<String> = self
            .import
            .iter()
            .filter_map(|i| i.follow.as_ref().filter(|f| !f.followed).map(|f| (i, f)))
            .map(|(i, f)| {
                format!(
                    "  {}: speed error up to {:.1} km/h, distance {:+.1} %",
                    i.run, f.max_speed_error_kmh, f.distance_error_pct
                )
            })
            .collect();
        if !lost.is_empty() {
            let _ = writeln!(
                s,
                "\nruns the calibrated model did not follow (> {} km/h or > {} % distance; their figures are not comparable):",
                super::follow::MAX_SPEED_ERROR_KMH,
                super::follow::MAX_DISTANCE_ERROR_PCT
            );
            for l in lost {
                let _ = writeln!(s, "{l}");
            }
        }
        if !self.excluded_runs.is_empty() {
            let _ = writeln!(s, "\nruns left out of fitting and scoring:");
            for e in &self.excluded_runs {
                let _ = writeln!(s, "  {}", e.why());
            }
        }
        if !self.oscillating_runs.is_empty() {
            let _ = writeln!(
                s,
                "\nruns whose closed loop oscillates at this step (their energies are the oscillation's, not the car's; diagnose with a smaller --dt):"
            );
            for o in &self.oscillating_runs {
                let _ = writeln!(s, "  {}", o.why());
            }
        }
        // Each once: the windows of one file share its warnings.
        let mut seen = std::collections::BTreeSet::new();
        let warned: Vec<&String> = self
            .import
            .iter()
            .flat_map(|i| &i.warnings)
            .filter(|w| seen.insert(w.as_str()))
            .collect();
        if !warned.is_empty() {
            let _ = writeln!(
                s,
                "\nimport warnings (implausible values, cells without a number; check the column map's units):"
            );
            for w in warned {
                let _ = writeln!(s, "  {w}");
            }
        }
        let _ = writeln!(
            s,
            "\nwhere (share of the {} residual, target runs):",
            self.primary_channel
        );
        let mut dims: Vec<&str> = self
            .r#where
            .iter()
            .filter(|w| w.channel == self.primary_channel)
            .map(|w| w.dimension.as_str())
            .collect();
        dims.dedup();
        for d in dims {
            let mut v: Vec<&Share> = self
                .r#where
                .iter()
                .filter(|w| w.channel == self.primary_channel && w.dimension == d)
                .collect();
            v.sort_by(|a, b| b.share_of_error.abs().total_cmp(&a.share_of_error.abs()));
            let parts: Vec<String> = v
                .iter()
                .take(4)
                .map(|w| {
                    format!(
                        "{} {:+.0} % (time {:.0} %)",
                        w.bin,
                        w.share_of_error * 100.0,
                        w.share_of_time * 100.0
                    )
                })
                .collect();
            let _ = writeln!(s, "  {:<20} {}", d, parts.join("; "));
        }
        // Per run: the runs with the largest gaps first, at most 12 (all in the JSON).
        let mut runs: Vec<(&RunWhere, f64)> = self
            .where_per_run
            .iter()
            .map(|w| {
                let e = self
                    .gap
                    .target
                    .before
                    .per_run
                    .iter()
                    .find(|g| g.run == w.run)
                    .and_then(|g| g.rel_error)
                    .unwrap_or(0.0);
                (w, e)
            })
            .filter(|(w, _)| !w.shares.is_empty())
            .collect();
        runs.sort_by(|a, b| b.1.abs().total_cmp(&a.1.abs()));
        if !runs.is_empty() {
            let _ = writeln!(
                s,
                "\nwhere, per run (largest gaps first{}; each run's own residual):",
                if runs.len() > 12 {
                    format!(", 12 of {}, all in the JSON", runs.len())
                } else {
                    String::new()
                }
            );
            for (w, e) in runs.iter().take(12) {
                let parts: Vec<String> = w
                    .shares
                    .iter()
                    .map(|x| {
                        format!(
                            "{} {}: {:+.0} % of it in {:.0} % of the time",
                            x.dimension,
                            x.bin.trim(),
                            x.share_of_error * 100.0,
                            x.share_of_time * 100.0
                        )
                    })
                    .collect();
                let _ = writeln!(s, "  {:<20} gap {:+5.1} %: {}", w.run, e * 100.0, parts.join("; "));
            }
        }
        if let Some(b) = &self.battery_balance {
            let _ = writeln!(
                s,
                "\nbattery balance (target runs): mean |gap| {:.1} % as replayed, {:.1} % at the car's balance",
                pct(b.gap_mean_abs),
                pct(b.gap_at_car_balance_mean_abs)
            );
            for r in &b.runs {
                let kept = (r.car_drawn_kwh - r.model_drawn_kwh) * 1000.0;
                let _ = writeln!(
                    s,
                    "  {:<20} battery drawn {:+.0} Wh car / {:+.0} Wh model: the model {} {:.0} Wh, worth {:+.0} Wh of fuel (marginal engine {:.0} %, machines {:.0} %); gap {:+.1} % → {:+.1} % at the car's balance",
                    r.run,
                    r.car_drawn_kwh * 1000.0,
                    r.model_drawn_kwh * 1000.0,
                    if kept >= 0.0 { "kept" } else { "drew" },
                    kept.abs(),
                    r.fuel_worth_kwh * 1000.0,
                    pct(r.engine_marginal_eff),
                    pct(r.machine_eff),
                    pct(r.gap),
                    pct(r.gap_at_car_balance)
                );
            }
        }
        if let Some(d) = &self.decisions {
            let _ = writeln!(
                s,
                "\nwhere the engine decisions differ (target runs): engine on {:.0} % of the time in the car, {:.0} % in the model; they disagree {:.0} % of the time; starts {} car / {} model (median offset {})",
                pct(d.car_on_share),
                pct(d.model_on_share),
                pct(d.disagreement),
                d.car_starts,
                d.model_starts,
                d.start_offset_median_s.map(|x| format!("{x:.1} s")).unwrap_or_else(|| "n/a".into())
            );
            let mut dims: Vec<&str> = d.shares.iter().map(|w| w.dimension.as_str()).collect();
            dims.dedup();
            for dim in dims {
                let mut v: Vec<_> = d.shares.iter().filter(|w| w.dimension == dim).collect();
                v.sort_by(|a, b| b.share_of_disagreement.total_cmp(&a.share_of_disagreement));
                let parts: Vec<String> = v
                    .iter()
                    .take(4)
                    .filter(|w| w.share_of_disagreement > 0.0)
                    .map(|w| {
                        format!(
                            "{} {:.0} % of it ({} {:.0} s, disagree {:.0} % of the bin)",
                            w.bin,
                            pct(w.share_of_disagreement),
                            if w.car_minus_model_on_s >= 0.0 {
                                "car on more"
                            } else {
                                "model on more"
                            },
                            w.car_minus_model_on_s.abs(),
                            pct(w.disagreement_rate)
                        )
                    })
                    .collect();
                if !parts.is_empty() {
                    let _ = writeln!(s, "  {:<20} {}", dim, parts.join("; "));
                }
            }
        }
        let _ = writeln!(
            s,
            "\neffects (held-out: gain = share of residual removed, gap = mean |energy error| before → after;\n         t = consistency of the gain over runs, n/a with fewer than 3 runs: not tested;\n         a cut of the gap counts from {:.1} %{}):",
            self.gap_cut_floor * 100.0,
            if self.noise_rel.is_some() { ", the base runs' scatter over the target runs" } else { "" }
        );
        if let Some(st) = &self.strategy {
            let _ = writeln!(
                s,
                "  {} {:<22} gain {:>6.1} %  score {:.3} ({} values)  gap {:>5.1} → {:>5.1} %{}",
                if st.named { "#1" } else { "  " },
                "strategy",
                st.gain * 100.0,
                st.score,
                st.identified_values,
                st.gap_before.energy_rel_error_mean_abs * 100.0,
                st.gap_after.energy_rel_error_mean_abs * 100.0,
                match (st.disagreement_before, st.disagreement_after) {
                    (Some(a), Some(b)) => format!("  engine-on disagreement {:.0} → {:.0} %", a * 100.0, b * 100.0),
                    _ => String::new(),
                }
            );
            for v in &st.values {
                let _ = writeln!(
                    s,
                    "       {:<26} {} → {} (even blocks) / {} (odd blocks) {}",
                    v.name,
                    crate::identify::emit::short(v.prior),
                    crate::identify::emit::short(v.fitted_even),
                    crate::identify::emit::short(v.fitted_odd),
                    v.unit
                );
            }
            // The pairs that do better than the strategy alone, best first.
            for j in st.joint.iter().filter(|j| j.score > st.score).take(3) {
                let th = |v: &[f64]| {
                    v.iter()
                        .map(|x| crate::identify::emit::short(*x))
                        .collect::<Vec<_>>()
                        .join(", ")
                };
                let _ = writeln!(
                    s,
                    "     {} strategy + {:<11} gain {:>6.1} %  score {:.3}  gap {:>5.1} → {:>5.1} %  {} = {} (even blocks) / {} (odd blocks)",
                    if st.named_with.as_deref() == Some(j.effect.as_str()) { "#1" } else { "  " },
                    j.effect,
                    j.gain * 100.0,
                    j.score,
                    st.gap_before.energy_rel_error_mean_abs * 100.0,
                    j.gap_after * 100.0,
                    j.params.join(", "),
                    th(&j.fitted_even),
                    th(&j.fitted_odd),
                );
            }
        }
        let mut eff: Vec<&EffectReport> = self.effects.iter().collect();
        eff.sort_by(|a, b| {
            a.rank
                .unwrap_or(99)
                .cmp(&b.rank.unwrap_or(99))
                .then(b.cv_score.total_cmp(&a.cv_score))
        });
        for e in eff {
            let params: Vec<String> = e.params.iter().map(|(n, v)| format!("{n}={v:.4}")).collect();
            let _ = writeln!(
                s,
                "  {} {:<22} gain {:>6.1} %  t {:>6}  gap {:>5.1} → {:>5.1} %  {}",
                if let Some(r) = e.rank {
                    format!("#{r}")
                } else {
                    "  ".into()
                },
                e.name,
                e.cv_gain * 100.0,
                e.t_stat.map(|t| format!("{t:.1}")).unwrap_or_else(|| "n/a".into()),
                pct(e.cv_gap_before),
                pct(e.cv_gap_after),
                params.join(" ")
            );
            // A selected per-run effect's value in every run, in its unit.
            if e.rank.is_some() && e.scope == Scope::PerRun {
                for v in &e.per_run {
                    let more: Vec<String> = v.more.iter().map(|(n, x)| format!("  {n} {x:.4}")).collect();
                    let _ = writeln!(
                        s,
                        "       {:<30} {:>10.4} {}{}",
                        format!("{} ({})", v.run, v.set),
                        v.value,
                        e.value_unit,
                        more.join("")
                    );
                }
            }
        }
        let _ = writeln!(s, "\nhow much (closed-loop re-run with the selected effects):");
        let g = &self.gap;
        let _ = writeln!(
            s,
            "  target (held-out runs/blocks): mean |error| {:.1} % → {:.1} %  (mean {:+.1} % → {:+.1} %)",
            pct(g.target.before.energy_rel_error_mean_abs),
            pct(g.target.after.energy_rel_error_mean_abs),
            pct(g.target.before.mean_rel_error),
            pct(g.target.after.mean_rel_error)
        );
        if !self.runs.holdout.is_empty() {
            let _ = writeln!(
                s,
                "  holdout, cross-fitted:         mean |error| {:.1} % → {:.1} %  (mean {:+.1} % → {:+.1} %; per-run values fitted on each run's own alternate blocks)",
                pct(g.holdout.before.energy_rel_error_mean_abs),
                pct(g.holdout.after.energy_rel_error_mean_abs),
                pct(g.holdout.before.mean_rel_error),
                pct(g.holdout.after.mean_rel_error)
            );
            if let Some(f) = &g.holdout.forecast {
                let _ = writeln!(
                    s,
                    "  holdout, forecast:             mean |error| {:.1} % → {:.1} %  (mean {:+.1} % → {:+.1} %; nothing of the run used)",
                    pct(g.holdout.before.energy_rel_error_mean_abs),
                    pct(f.energy_rel_error_mean_abs),
                    pct(g.holdout.before.mean_rel_error),
                    pct(f.mean_rel_error)
                );
                for r in &self.forecast_relations {
                    let _ = writeln!(s, "    {}", r.text);
                }
            }
        }
        for d in &self.dropped {
            let _ = writeln!(s, "  {d}");
        }
        let _ = writeln!(s, "\n{}", self.verdict);
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_run_without_measured_energy_is_left_out_of_the_means_not_made_nan() {
        let g = GapSet::new(vec![
            GapRun::new("a".into(), 1.0, 1.1),
            GapRun::new("zero_fuel".into(), 0.0, 0.2),
            GapRun::new("b".into(), 2.0, 1.9),
        ]);
        assert_eq!(g.excluded, vec!["zero_fuel".to_string()]);
        assert!(g.per_run[1].rel_error.is_none());
        assert!((g.mean_rel_error - 0.025).abs() < 1e-12, "{}", g.mean_rel_error);
        assert!((g.energy_rel_error_mean_abs - 0.075).abs() < 1e-12);
        assert!(g.spread().is_some_and(f64::is_finite));
        assert!(GapSet::new(vec![GapRun::new("one".into(), 1.0, 1.1)])
            .spread()
            .is_none());
        let json = serde_json::to_value(&g).unwrap();
        assert!(json["per_run"][1]["rel_error"].is_null());
    }
}
