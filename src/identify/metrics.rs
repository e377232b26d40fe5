//! How well a replica's decisions match a log: engine-on agreement and F1
//! away from the car's starts and stops, the timing of starts and stops,
//! a confusion matrix of the observable operating classes, the machines'
//! power error, and the agreement by speed × wheel power cell.

use super::log_inputs::LogRun;
use super::replay::Decisions;
use serde::Serialize;

/// Steps within this time of a logged engine start or stop are left out
/// of the agreement (their timing is reported separately), s.
pub const GUARD_S: f64 = 1.0;
/// Half-width of the window around a logged gear change that the power
/// comparison leaves out, s.
pub const SHIFT_GUARD_S: f64 = 1.0;
/// A replica start/stop further than this from a logged one does not match it, s.
pub const MATCH_WINDOW_S: f64 = 10.0;
/// The machines' power is compared as centred moving averages over this
/// window, s: a log sampled at 1 Hz catches the one-step torque transients
/// of a strategy's split at random, and they carry nothing of its calibration.
pub const POWER_WINDOW_S: f64 = 5.0;
/// Speed bin edges of the cell grid, km/h.
pub const SPEED_EDGES_KMH: [f64; 7] = [0.5, 20.0, 40.0, 60.0, 80.0, 100.0, 130.0];
/// Wheel power bin edges of the cell grid, kW.
pub const POWER_EDGES_KW: [f64; 5] = [0.0, 5.0, 10.0, 20.0, 40.0];

/// Observable operating classes (the log has no mode channel: both sides
/// are classified the same way, from engine on/off and the machines' power).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Class {
    Standstill,
    Electric,
    Regen,
    EngineCharging,
    EngineAssisted,
}

impl Class {
    pub const ALL: [Class; 5] = [
        Class::Standstill,
        Class::Electric,
        Class::Regen,
        Class::EngineCharging,
        Class::EngineAssisted,
    ];
    /// Machine power within ±this is "no electric drive", W.
    const IDLE_W: f64 = 1000.0;

    pub fn of(v_mps: f64, engine_on: bool, machine_w: f64) -> Class {
        match (engine_on, machine_w) {
            (false, _) if v_mps < 0.5 / 3.6 => Class::Standstill,
            (false, p) if p < -Self::IDLE_W => Class::Regen,
            (false, _) => Class::Electric,
            (true, p) if p < -Self::IDLE_W => Class::EngineCharging,
            (true, _) => Class::EngineAssisted,
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            Class::Standstill => "standstill",
            Class::Electric => "electric",
            Class::Regen => "regen",
            Class::EngineCharging => "engine_charging",
            Class::EngineAssisted => "engine_assisted",
        }
    }
}

/// Timing error of starts (or stops): replica minus log, s.
#[derive(Clone, Debug, Default, Serialize, PartialEq, schemars::JsonSchema)]
pub struct Timing {
    /// Transitions in the log.
    pub logged: usize,
    /// Of those, matched by a replica transition within ±10 s.
    pub matched: usize,
    pub median_abs_s: Option<f64>,
    pub p90_abs_s: Option<f64>,
    /// Mean of the signed errors: the replica's bias (− it switches before the car).
    pub mean_s: Option<f64>,
}

/// Agreement in one speed × wheel power cell.
#[derive(Clone, Debug, Serialize, PartialEq, schemars::JsonSchema)]
pub struct Cell {
    /// The cell's edges; the outer cells are open (−∞ / +∞), which JSON
    /// writes as `null`.
    #[schemars(with = "Option<f64>")]
    pub v_lo_kmh: f64,
    #[schemars(with = "Option<f64>")]
    pub v_hi_kmh: f64,
    #[schemars(with = "Option<f64>")]
    pub p_lo_kw: f64,
    #[schemars(with = "Option<f64>")]
    pub p_hi_kw: f64,
    pub samples: usize,
    /// Share of those where the replica's engine state is the log's.
    pub agreement: f64,
    /// Share of those where the log has the engine on.
    pub logged_on: f64,
}

/// Every figure of one comparison (one run, or several pooled).
#[derive(Clone, Debug, Serialize, PartialEq, schemars::JsonSchema)]
pub struct Agreement {
    /// Samples compared (outside ±1 s of a logged start or stop).
    pub samples: usize,
    /// Share of those with the replica's engine state equal to the log's.
    pub engine_on_agreement: f64,
    /// F1 of "engine on" (replica as prediction, log as truth).
    pub engine_on_f1: f64,
    /// Share of the compared samples the log has the engine on, and the replica.
    pub logged_on_share: f64,
    pub replica_on_share: f64,
    pub starts: Timing,
    pub stops: Timing,
    /// Rows: log class, columns: replica class, in [`Class::ALL`] order (all samples).
    pub confusion: [[usize; 5]; 5],
    /// RMS error of the machines' electrical power (5 s averages) over every sample, W.
    pub machine_power_rmse_w: Option<f64>,
    /// RMS of the logged machines' power, W (the scale of the error above).
    pub machine_power_rms_w: Option<f64>,
    /// RMS error of the engine torque against the torque the log's fuel rate
    /// implies, N·m, over the compared samples with both engines on; and the
    /// RMS of the logged torque. `null` without a per-step fuel or CO2 rate.
    pub engine_torque_rmse_nm: Option<f64>,
    pub engine_torque_rms_nm: Option<f64>,
    pub cells: Vec<Cell>,
}

fn edges(e: &[f64]) -> Vec<(f64, f64)> {
    let mut out = vec![(f64::NEG_INFINITY, e[0])];
    out.extend(e.windows(2).map(|w| (w[0], w[1])));
    out.push((e[e.len() - 1], f64::INFINITY));
    out
}

/// Centred moving average over [`POWER_WINDOW_S`].
pub fn smooth(x: &[f64], dt: f64, out: &mut Vec<f64>) {
    let h = (0.5 * POWER_WINDOW_S / dt).round() as usize;
    let n = x.len();
    out.clear();
    let mut pre = Vec::with_capacity(n + 1);
    pre.push(0.0);
    for v in x {
        pre.push(pre[pre.len() - 1] + v);
    }
    for k in 0..n {
        let (a, b) = (k.saturating_sub(h), (k + h + 1).min(n));
        out.push((pre[b] - pre[a]) / (b - a) as f64);
    }
}

/// Steps within ±[`GUARD_S`] of a start or stop in `on`.
pub fn near_transitions(on: &[bool], dt: f64) -> Vec<bool> {
    let edges: Vec<usize> = transitions(on, true)
        .into_iter()
        .chain(transitions(on, false))
        .collect();
    near_steps(&edges, on.len(), dt, GUARD_S)
}

/// Steps within ±[`SHIFT_GUARD_S`] of a gear change in `log`. A log sample
/// that straddles a shift holds the mean of two gears' torque and speed and
/// the shift's interruption, which the replay (one gear per sample) cannot
/// split. Spread over a run that error is noise to a smooth split value,
/// but a threshold on the split (a regen cut-off speed) whose value lies
/// near a downshift speed is pulled to where cutting the power hides it.
pub fn near_shifts(log: &LogRun) -> Vec<bool> {
    let n = log.n();
    let edges: Vec<usize> = (1..n)
        .filter(|&k| log.inputs[k].gear != log.inputs[k - 1].gear)
        .collect();
    near_steps(&edges, n, log.dt_s, SHIFT_GUARD_S)
}

fn near_steps(edges: &[usize], n: usize, dt: f64, guard_s: f64) -> Vec<bool> {
    let guard = (guard_s / dt).round() as usize;
    let mut near = vec![false; n];
    for &k in edges {
        near[k.saturating_sub(guard)..(k + guard + 1).min(n)]
            .iter_mut()
            .for_each(|x| *x = true);
    }
    near
}

fn transitions(on: &[bool], rising: bool) -> Vec<usize> {
    (1..on.len())
        .filter(|&k| on[k] == rising && on[k - 1] != rising)
        .collect()
}

/// The `q`-quantile (0..1) of `sorted` by nearest rank.
pub fn quantile(sorted: &[f64], q: f64) -> Option<f64> {
    if sorted.is_empty() {
        return None;
    }
    let i = ((sorted.len() - 1) as f64 * q).round() as usize;
    Some(sorted[i.min(sorted.len() - 1)])
}

/// Whether step `k` counts under `mask` (`None`: every step; a step beyond
/// the mask does not).
pub fn counted(mask: Option<&[bool]>, k: usize) -> bool {
    mask.is_none_or(|m| m.get(k).copied().unwrap_or(false))
}

/// Accumulates the comparison over runs.
#[derive(Clone, Debug)]
pub struct Tally {
    compared: usize,
    agree: usize,
    tp: usize,
    fp: usize,
    fneg: usize,
    logged_on: usize,
    replica_on: usize,
    start_err: Vec<f64>,
    stop_err: Vec<f64>,
    starts_logged: usize,
    stops_logged: usize,
    confusion: [[usize; 5]; 5],
    sq_err: f64,
    sq_ref: f64,
    power_n: usize,
    /// Some counted run logs battery power (the power figures pool those runs).
    has_power: bool,
    /// Compare the engine torque (a reported figure; the search's cost
    /// does not use it, so its tallies skip it).
    torque: bool,
    /// Engine torque: squared error, squared logged torque, samples.
    trq_sq_err: f64,
    trq_sq_ref: f64,
    trq_n: usize,
    /// (samples, agree, logged on) per cell, speed-major.
    cells: Vec<(usize, usize, usize)>,
    /// Leave the samples around gear changes out of the power comparison
    /// (see [`near_shifts`]; the search sets it when it places a split
    /// threshold).
    pub shift_guard: bool,
}

impl Default for Tally {
    fn default() -> Self {
        Tally {
            compared: 0,
            agree: 0,
            tp: 0,
            fp: 0,
            fneg: 0,
            logged_on: 0,
            replica_on: 0,
            start_err: Vec::new(),
            stop_err: Vec::new(),
            starts_logged: 0,
            stops_logged: 0,
            confusion: [[0; 5]; 5],
            sq_err: 0.0,
            sq_ref: 0.0,
            power_n: 0,
            has_power: false,
            torque: true,
            trq_sq_err: 0.0,
            trq_sq_ref: 0.0,
            trq_n: 0,
            cells: vec![(0, 0, 0); (SPEED_EDGES_KMH.len() + 1) * (POWER_EDGES_KW.len() + 1)],
            shift_guard: false,
        }
    }
}

impl Tally {
    /// A tally for the search's cost: the reported-only engine torque
    /// comparison is skipped.
    pub fn for_cost() -> Tally {
        Tally {
            torque: false,
            ..Tally::default()
        }
    }

    /// Add one run (`mask`: which steps count, e.g. the held-out blocks; `None`: all).
    pub fn add(&mut self, log: &LogRun, d: &Decisions, mask: Option<&[bool]>) {
        self.add_with(log, d, mask, true)
    }

    /// [`Tally::add`]; `guard: false` also counts the steps near the log's
    /// starts and stops in the agreement (the fit's cost: they place the
    /// thresholds most precisely).
    pub fn add_with(&mut self, log: &LogRun, d: &Decisions, mask: Option<&[bool]>, guard: bool) {
        let n = log.n().min(d.engine_on.len());
        let dt = log.dt_s;
        let counts = |k: usize| mask.is_none_or(|m| m[k]);
        let near = if guard {
            near_transitions(&log.engine_on[..n], dt)
        } else {
            vec![false; n]
        };
        // 5 s averages over the counted steps only (a held-out step's power
        // must not reach a counted step's average).
        let (mut ours, mut theirs) = (Vec::new(), Vec::new());
        let shifting = if self.shift_guard {
            near_shifts(log)
        } else {
            vec![false; n]
        };
        let power_counts = |k: usize| counts(k) && !shifting[k];
        if let Some(mp) = &log.machine_power_w {
            let w: Vec<f64> = (0..n).map(|k| power_counts(k) as u8 as f64).collect();
            let (mut den, mut a, mut b) = (Vec::new(), Vec::new(), Vec::new());
            smooth(&w, dt, &mut den);
            let pick = |x: &[f64]| -> Vec<f64> { (0..n).map(|k| x[k] * w[k]).collect() };
            smooth(&pick(&d.machine_power_w[..n]), dt, &mut a);
            smooth(&pick(&mp[..n]), dt, &mut b);
            ours = a.iter().zip(&den).map(|(x, d)| x / d.max(1e-12)).collect();
            theirs = b.iter().zip(&den).map(|(x, d)| x / d.max(1e-12)).collect();
        }
        let vs = edges(&SPEED_EDGES_KMH);
        let ps = edges(&POWER_EDGES_KW);
        for k in 0..n {
            if !counts(k) {
                continue;
            }
            let i = &log.inputs[k];
            let (m_on, r_on) = (log.engine_on[k], d.engine_on[k]);
            if let Some(mp) = &log.machine_power_w {
                self.has_power = true;
                if power_counts(k) {
                    let e = ours[k] - theirs[k];
                    self.sq_err += e * e;
                    self.sq_ref += theirs[k] * theirs[k];
                    self.power_n += 1;
                }
                let a = Class::of(i.v_mps, m_on, mp[k]) as usize;
                let b = Class::of(i.v_mps, r_on, d.machine_power_w[k]) as usize;
                self.confusion[a][b] += 1;
            }
            if near[k] {
                continue;
            }
            self.compared += 1;
            if let (true, Some(t), Some(&ours)) = (self.torque, &log.engine_torque_nm, d.engine_torque_nm.get(k)) {
                if m_on && r_on && t[k].is_finite() && ours.is_finite() {
                    self.trq_sq_err += (ours - t[k]).powi(2);
                    self.trq_sq_ref += t[k] * t[k];
                    self.trq_n += 1;
                }
            }
            self.agree += (m_on == r_on) as usize;
            self.tp += (m_on && r_on) as usize;
            self.fp += (!m_on && r_on) as usize;
            self.fneg += (m_on && !r_on) as usize;
            self.logged_on += m_on as usize;
            self.replica_on += r_on as usize;
            let v_kmh = i.v_mps * 3.6;
            let p_kw = i.wheel_power_req_w / 1000.0;
            let vi = vs.iter().position(|&(a, b)| v_kmh >= a && v_kmh < b).unwrap_or(0);
            let pi = ps.iter().position(|&(a, b)| p_kw >= a && p_kw < b).unwrap_or(0);
            let c = &mut self.cells[vi * ps.len() + pi];
            c.0 += 1;
            c.1 += (m_on == r_on) as usize;
            c.2 += m_on as usize;
        }
        let win = (MATCH_WINDOW_S / dt).round() as isize;
        for (rising, errs, logged) in [
            (true, &mut self.start_err, &mut self.starts_logged),
            (false, &mut self.stop_err, &mut self.stops_logged),
        ] {
            let ours = transitions(&d.engine_on[..n], rising);
            for k in transitions(&log.engine_on[..n], rising) {
                if !counts(k) {
                    continue;
                }
                *logged += 1;
                let best = ours
                    .iter()
                    .map(|&j| j as isize - k as isize)
                    .filter(|e| e.abs() <= win)
                    .min_by_key(|e| e.abs());
                if let Some(e) = best {
                    errs.push(e as f64 * dt);
                }
            }
        }
    }

    /// The disagreement share (what the search lowers first).
    pub fn disagreement(&self) -> f64 {
        if self.compared == 0 {
            return 1.0;
        }
        1.0 - self.agree as f64 / self.compared as f64
    }

    /// Power error relative to the logged power's RMS (0 without power).
    pub fn power_error(&self) -> f64 {
        if !self.has_power || self.power_n == 0 || self.sq_ref <= 0.0 {
            return 0.0;
        }
        (self.sq_err / self.sq_ref).sqrt()
    }

    pub fn finish(&self) -> Agreement {
        let timing = |errs: &[f64], logged: usize| {
            let mut a: Vec<f64> = errs.iter().map(|e| e.abs()).collect();
            a.sort_by(f64::total_cmp);
            Timing {
                logged,
                matched: a.len(),
                median_abs_s: quantile(&a, 0.5),
                p90_abs_s: quantile(&a, 0.9),
                mean_s: (!errs.is_empty()).then(|| errs.iter().sum::<f64>() / errs.len() as f64),
            }
        };
        let share = |x: usize| {
            if self.compared > 0 {
                x as f64 / self.compared as f64
            } else {
                0.0
            }
        };
        let f1_den = 2 * self.tp + self.fp + self.fneg;
        let vs = edges(&SPEED_EDGES_KMH);
        let ps = edges(&POWER_EDGES_KW);
        let mut cells = Vec::new();
        for (vi, &(va, vb)) in vs.iter().enumerate() {
            for (pi, &(pa, pb)) in ps.iter().enumerate() {
                let (n, a, on) = self.cells[vi * ps.len() + pi];
                if n == 0 {
                    continue;
                }
                cells.push(Cell {
                    v_lo_kmh: va,
                    v_hi_kmh: vb,
                    p_lo_kw: pa,
                    p_hi_kw: pb,
                    samples: n,
                    agreement: a as f64 / n as f64,
                    logged_on: on as f64 / n as f64,
                });
            }
        }
        let has_p = self.has_power && self.power_n > 0;
        Agreement {
            samples: self.compared,
            engine_on_agreement: share(self.agree),
            engine_on_f1: if f1_den > 0 {
                2.0 * self.tp as f64 / f1_den as f64
            } else {
                1.0
            },
            logged_on_share: share(self.logged_on),
            replica_on_share: share(self.replica_on),
            starts: timing(&self.start_err, self.starts_logged),
            stops: timing(&self.stop_err, self.stops_logged),
            confusion: self.confusion,
            machine_power_rmse_w: has_p.then(|| (self.sq_err / self.power_n as f64).sqrt()),
            machine_power_rms_w: has_p.then(|| (self.sq_ref / self.power_n as f64).sqrt()),
            engine_torque_rmse_nm: (self.trq_n > 0).then(|| (self.trq_sq_err / self.trq_n as f64).sqrt()),
            engine_torque_rms_nm: (self.trq_n > 0).then(|| (self.trq_sq_ref / self.trq_n as f64).sqrt()),
            cells,
        }
    }
}
