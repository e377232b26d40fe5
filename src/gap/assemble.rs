//! Step 6 of the diagnosis: the report — per-effect values, gaps before
//! and after, the verdict, and the traces to plot.

use super::base_fit::BaseCalibration;
use super::columns::Channel;
use super::effects::Effect;
use super::energy::gap_set;
use super::fit::{RunState, Sig};
use super::import::Run;
use super::r#where::Share;
use super::refine::Thetas;
use super::replay::Sim;
use super::report::*;
use super::residual;
use super::select::Selection;
use super::{Config, Input};

/// Everything the diagnosis found, for the report.
pub(super) struct Findings {
    pub base: BaseCalibration,
    pub sel: Selection,
    /// Per target / holdout run, per catalogue effect: its signature, if any.
    pub sig_t: Vec<Vec<Option<Sig>>>,
    pub sig_h: Vec<Vec<Option<Sig>>>,
    /// Replays with the base model and with the chosen effects.
    pub sims_t: Vec<Sim>,
    pub sims_h: Vec<Sim>,
    pub after_t: Vec<Sim>,
    pub after_h: Vec<Sim>,
    /// Holdout runs replayed with per-run effects predicted from covariates.
    pub forecast: Option<super::forecast::Forecast>,
    /// Effects selected but not kept, each with why.
    pub dropped: Vec<String>,
    /// Holdout runs' parameters of the chosen effects.
    pub th_h: Thetas,
    /// Holdout runs' states after the linear subtraction of the chosen effects.
    pub st_h: Vec<RunState>,
    pub where_before: Vec<Share>,
    /// Per target run, its own largest residual shares.
    pub where_per_run: Vec<super::report::RunWhere>,
    /// Where the replayed strategy's engine decisions differ from the car's.
    pub decisions: Option<super::decisions::Decisions>,
    /// The replayed battery balance against the car's (strategy's own decisions).
    pub battery_balance: Option<super::balance::BatteryBalance>,
    /// The `strategy` effect, when the strategy marks values `fit`.
    pub strategy: Option<super::strategy::StrategyEffect>,
    pub where_after: Vec<Share>,
    /// Runs left out because the model did not follow them.
    pub excluded: Vec<super::exclude::Excluded>,
    pub oscillating: Vec<super::oscillation::Oscillating>,
}

/// The report of a diagnosis.
pub(super) fn report(inp: &Input<'_>, cfg: &Config, cat: &[Box<dyn Effect>], f: Findings) -> Report {
    let eff_rep = effect_reports(inp, cat, &f);
    let Findings {
        base,
        sel,
        sims_t,
        sims_h,
        after_t,
        after_h,
        forecast,
        dropped,
        where_per_run,
        st_h,
        where_before,
        where_after,
        decisions,
        battery_balance,
        strategy,
        excluded,
        oscillating,
        ..
    } = f;
    let kept_uncalibrated = base.kept_uncalibrated;
    let (base_params, base_before, base_after, base_se) = (base.params, base.before, base.after, base.std_errors);
    let base_loose = base.undetermined;
    let chosen_names: Vec<String> = sel.chosen.iter().map(|e| cat[e.effect].name().to_string()).collect();
    let names_of = |rs: &[Run]| rs.iter().map(|r| r.name.clone()).collect::<Vec<_>>();
    let prim = residual::primary(&inp.target[0], &sims_t[0])
        .map(|c| c.name().to_string())
        .unwrap_or_default();
    let gap_t = GapPair {
        before: gap_set(&inp.target, &sims_t, inp.spec),
        after: gap_set(&inp.target, &after_t, inp.spec),
        forecast: None,
    };
    let gap_h = GapPair {
        before: gap_set(&inp.holdout, &sims_h, inp.spec),
        after: gap_set(&inp.holdout, &after_h, inp.spec),
        forecast: forecast.as_ref().map(|f| gap_set(&inp.holdout, &f.sims, inp.spec)),
    };
    let forecast_relations = forecast.map(|f| f.relations).unwrap_or_default();
    let noise = base_after.spread();
    let verdict = if chosen_names.is_empty() {
        let gap = format!(
            "the gap (target mean |error| {:.1} %, mean {:+.1} %)",
            gap_t.before.energy_rel_error_mean_abs * 100.0,
            gap_t.before.mean_rel_error * 100.0
        );
        match noise {
            Some(n) => format!(
                "no effect reduces the held-out residual by a meaningful margin: {gap} is within noise (base-run spread {:.1} %)",
                n * 100.0
            ),
            None => format!(
                "no effect reduces the held-out residual by a meaningful margin; {gap} cannot be compared with the noise: it was not estimated (fewer than two base runs)"
            ),
        }
    } else {
        format!(
            "selected {}: target held-out gap {:.1} % → {:.1} %{}",
            chosen_names.join(", "),
            gap_t.before.energy_rel_error_mean_abs * 100.0,
            gap_t.after.energy_rel_error_mean_abs * 100.0,
            if inp.holdout.is_empty() {
                String::new()
            } else {
                format!(
                    ", holdout {:.1} % → {:.1} % cross-fitted{}",
                    gap_h.before.energy_rel_error_mean_abs * 100.0,
                    gap_h.after.energy_rel_error_mean_abs * 100.0,
                    match &gap_h.forecast {
                        Some(f) => format!(", {:.1} % forecast", f.energy_rel_error_mean_abs * 100.0),
                        None => String::new(),
                    }
                )
            }
        )
    };
    // The strategy named first: the physical effects above were judged
    // around the strategy as written, so they are said to be conditional.
    let verdict = match &strategy {
        Some(st) if st.named => format!(
            "the strategy is named first{} (held-out gain {:.1} %, score {:.3} with {} identified values): its re-identified calibration takes the target held-out gap {:.1} % → {:.1} %{}; re-identify it (`emsc identify`) and diagnose again before reading the physical effects ({})",
            match st.joint.iter().find(|j| Some(&j.effect) == st.named_with.as_ref()) {
                Some(j) => format!(
                    ", together with {} (the pair's held-out gain {:.1} %, score {:.3}, gap {:.1} % linearised)",
                    j.effect,
                    j.gain * 100.0,
                    j.score,
                    j.gap_after * 100.0
                ),
                None => String::new(),
            },
            st.gain * 100.0,
            st.score,
            st.identified_values,
            st.gap_before.energy_rel_error_mean_abs * 100.0,
            st.gap_after.energy_rel_error_mean_abs * 100.0,
            match (st.disagreement_before, st.disagreement_after) {
                (Some(a), Some(b)) => format!(", engine-on disagreement {:.0} % → {:.0} %", a * 100.0, b * 100.0),
                _ => String::new(),
            },
            verdict
        ),
        _ => verdict,
    };
    // Fitted on replays that oscillate, every figure above is suspect.
    let verdict = if oscillating.is_empty() {
        verdict
    } else {
        format!(
            "caution: the closed loop oscillates at this step on {} of the runs (listed), so what follows judges the oscillation as much as the car; diagnose with a smaller --dt: {verdict}",
            oscillating.len()
        )
    };
    let traces = inp
        .target
        .iter()
        .zip(&sims_t)
        .zip(&after_t)
        .chain(inp.holdout.iter().zip(&sims_h).zip(&after_h))
        .take(6)
        .filter_map(|((r, b), a)| {
            let c = residual::primary(r, b)?;
            Some(TracePlot {
                run: r.name.clone(),
                channel: c.name().to_string(),
                dt_s: r.dt_s,
                measured: r.get(c)?.to_vec(),
                before: b.ch[&c].clone(),
                after: a.ch[&c].clone(),
            })
        })
        .collect();
    Report {
        vehicle: inp.spec.name.clone(),
        dt_s: inp.target.first().or(inp.base.first()).map_or(f64::NAN, |r| r.dt_s),
        primary_channel: prim,
        runs: RunSets {
            base: names_of(&inp.base),
            target: names_of(&inp.target),
            holdout: names_of(&inp.holdout),
        },
        import: inp
            .base
            .iter()
            .map(|r| (r, None))
            .chain(inp.target.iter().zip(&sims_t).map(|(r, s)| (r, Some(s))))
            .chain(inp.holdout.iter().zip(&sims_h).map(|(r, s)| (r, Some(s))))
            .map(|(r, sim)| ImportInfo {
                run: r.name.clone(),
                offset_s: r.offset_s,
                duration_s: r.n as f64 * r.dt_s,
                follow: sim.and_then(|s| super::follow::check(r, s)),
                warnings: r.warnings.clone(),
            })
            .collect(),
        known_input: cfg.known_aux && inp.target.iter().any(|r| r.has(Channel::AuxPower)),
        base_fit: BaseFit {
            params: base_params
                .iter()
                .enumerate()
                .flat_map(|(g, (j, v))| {
                    let range = cat[*j].base_bounds();
                    let se = base_se.get(g).cloned().unwrap_or_default();
                    cat[*j]
                        .params()
                        .iter()
                        .zip(v)
                        .zip(range)
                        .enumerate()
                        .map(move |(q, ((n, x), (lo, hi)))| BaseParam {
                            effect: cat[*j].name().to_string(),
                            name: n.to_string(),
                            value: *x,
                            at_bound: (x - lo).abs() <= 1e-9 * lo.abs().max(1.0)
                                || (hi - x).abs() <= 1e-9 * hi.abs().max(1.0),
                            std_error: se.get(q).copied().flatten(),
                            undetermined: se.get(q).copied().flatten().is_some_and(|e| e > hi - lo),
                        })
                })
                .chain(base_loose.iter().flat_map(|(j, se)| {
                    cat[*j].params().iter().zip(se).map(move |(n, e)| BaseParam {
                        effect: cat[*j].name().to_string(),
                        name: n.to_string(),
                        value: 0.0,
                        at_bound: false,
                        std_error: *e,
                        undetermined: true,
                    })
                }))
                .collect(),
            before: base_before,
            after: base_after,
            kept_uncalibrated,
        },
        r#where: where_before,
        where_per_run,
        decisions,
        battery_balance,
        strategy,
        where_after,
        effects: eff_rep,
        selected: chosen_names,
        dropped,
        gap: Gap {
            target: gap_t,
            holdout: gap_h,
        },
        // Runs that measured no energy have no relative error.
        linear_holdout_gap_after: super::select::mean_abs(st_h.iter().filter_map(|s| s.rel_error_ho_less(0.0))),
        forecast_relations,
        noise_rel: noise,
        gap_cut_floor: super::gap_cut_floor(cfg, noise, inp.target.len()),
        excluded_runs: excluded,
        oscillating_runs: oscillating,
        verdict,
        traces,
    }
}

/// [`Effect::more_values`] with owned names.
fn more(e: &dyn Effect, p: &[f64], run: &Run, sim: &Sim) -> Vec<(String, f64)> {
    e.more_values(p, run, sim)
        .into_iter()
        .map(|(n, v)| (n.to_string(), v))
        .collect()
}

/// One report per catalogue effect that was chosen or tried last.
fn effect_reports(inp: &Input<'_>, cat: &[Box<dyn Effect>], f: &Findings) -> Vec<EffectReport> {
    let (sel, sig_t, sig_h, sims_t, sims_h) = (&f.sel, &f.sig_t, &f.sig_h, &f.sims_t, &f.sims_h);
    let theta_h_in = &f.th_h.ins;
    let mut eff_rep = Vec::new();
    for (j, e) in cat.iter().enumerate() {
        let Some(ev) = sel.chosen.iter().find(|c| c.effect == j).or(sel.last[j].as_ref()) else {
            continue;
        };
        let rank = sel.chosen.iter().position(|c| c.effect == j);
        let mut per_run = Vec::new();
        for (r, run) in inp.target.iter().enumerate() {
            if sig_t[r][j].is_some() {
                per_run.push(PerRunValue {
                    run: run.name.clone(),
                    set: "target".into(),
                    value: e.value(&ev.fitted.theta_in[r], run, &sims_t[r]),
                    more: more(e.as_ref(), &ev.fitted.theta_in[r], run, &sims_t[r]),
                });
            }
        }
        if let Some(i) = rank {
            for (h, run) in inp.holdout.iter().enumerate() {
                if sig_h[h][j].is_some() {
                    per_run.push(PerRunValue {
                        run: run.name.clone(),
                        set: "holdout".into(),
                        value: e.value(&theta_h_in[i][h], run, &sims_h[h]),
                        more: more(e.as_ref(), &theta_h_in[i][h], run, &sims_h[h]),
                    });
                }
            }
        }
        eff_rep.push(EffectReport {
            name: e.name().to_string(),
            scope: e.scope(),
            params: e
                .params()
                .iter()
                .zip(&ev.fitted.theta_all)
                .map(|(n, v)| (n.to_string(), *v))
                .collect(),
            selected: rank.is_some(),
            rank: rank.map(|i| i + 1),
            cv_gain: ev.gain,
            cv_score: ev.score,
            t_stat: ev.t.filter(|t| t.is_finite()),
            cv_gap_before: ev.gap_before,
            cv_gap_after: ev.gap_after,
            value_unit: e.value_unit().to_string(),
            per_run,
        });
    }
    eff_rep
}
