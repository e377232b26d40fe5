//! Least squares (nalgebra) on sufficient statistics. Global parameters are
//! cross-validated by run (leave-one-run-out; with fewer than three runs, by
//! alternate 60 s blocks); per-run parameters are fitted on the even 60 s
//! blocks of a run and judged on the odd ones, and the other way round.
//!
//! The residual tracks of a run: `e_in` (in-sample: what is left after the
//! effects fitted on all data) for fitting, `e_ho` (held-out: what is left
//! after predictions made without the data being predicted) for judging.

use super::columns::Channel;
use super::effects::Scope;
use nalgebra::{DMatrix, DVector};

pub use crate::measured::import::BLOCK_S;

/// A signature aligned with a run's fitted channels: `[channel][param][step]`
/// (an empty column is zero).
pub type Sig = Vec<Vec<Vec<f64>>>;

/// The residual state of one run.
#[derive(Clone, Debug)]
pub struct RunState {
    pub name: String,
    pub dt: f64,
    pub n: usize,
    pub chans: Vec<Channel>,
    /// 1/σ² per channel.
    pub w: Vec<f64>,
    /// Index of the primary (energy) channel in `chans`.
    pub prim: usize,
    pub e_in: Vec<Vec<f64>>,
    pub e_ho: Vec<Vec<f64>>,
    /// ∫ measured primary channel dt.
    pub meas_energy: f64,
    /// Cross-validation blocks (step ranges) and the parity of every step.
    pub blocks: Vec<(usize, usize)>,
    pub par: Vec<u8>,
    /// Per channel: known only as a total per block (compared per block).
    pub coarse: Vec<bool>,
}

impl RunState {
    /// Parity (0 even, 1 odd) of the block holding step `k`.
    pub fn parity(&self, k: usize) -> usize {
        self.par.get(k).copied().unwrap_or(0) as usize
    }
    /// Signed relative energy error of the model now (held-out track):
    /// (simulated − measured) / measured; `None` when the run measured no
    /// energy (as [`super::report::GapRun`]), with `d` J taken off the residual.
    pub fn rel_error_ho_less(&self, d: f64) -> Option<f64> {
        let e: f64 = self.e_ho[self.prim].iter().sum::<f64>() * self.dt - d;
        let r = -e / self.meas_energy;
        (self.meas_energy != 0.0 && r.is_finite()).then_some(r)
    }
}

/// Normal-equation statistics of one run and block parity.
#[derive(Clone, Debug)]
pub struct Stats {
    pub a: DMatrix<f64>,
    pub b_in: DVector<f64>,
    pub b_ho: DVector<f64>,
    pub c_ho: f64,
    /// Σ over steps of the primary-channel regressors (× dt = energy per unit θ).
    pub s_prim: DVector<f64>,
}

impl Stats {
    fn zero(p: usize) -> Stats {
        Stats {
            a: DMatrix::zeros(p, p),
            b_in: DVector::zeros(p),
            b_ho: DVector::zeros(p),
            c_ho: 0.0,
            s_prim: DVector::zeros(p),
        }
    }
    fn add(&mut self, o: &Stats) {
        self.a += &o.a;
        self.b_in += &o.b_in;
        self.b_ho += &o.b_ho;
        self.c_ho += o.c_ho;
        self.s_prim += &o.s_prim;
    }
    /// Held-out SSE with θ.
    pub fn sse(&self, th: &DVector<f64>) -> f64 {
        self.c_ho - 2.0 * th.dot(&self.b_ho) + th.dot(&(&self.a * th))
    }
}

/// Windows of `l` steps inside the blocks of a run (a window never spans
/// two blocks); a coarse channel's windows are its whole blocks.
pub fn windows(rs: &RunState, ci: usize, l: usize) -> Vec<(usize, usize)> {
    windows_in(&rs.blocks, rs.coarse.get(ci).copied().unwrap_or(false), l)
}

/// [`windows`] for block ranges and whether the channel is coarse.
pub fn windows_in(blocks: &[(usize, usize)], coarse: bool, l: usize) -> Vec<(usize, usize)> {
    let l = l.max(1);
    let mut out = Vec::new();
    for &(a, b) in blocks {
        if coarse {
            out.push((a, b));
            continue;
        }
        let mut k0 = a;
        while k0 < b {
            let k1 = (k0 + l).min(b);
            out.push((k0, k1));
            k0 = k1;
        }
    }
    out
}

/// Statistics of a run for a signature, on windows of `l` steps.
pub fn stats(rs: &RunState, sig: &Sig, p: usize, l: usize) -> [Stats; 2] {
    let mut out = [Stats::zero(p), Stats::zero(p)];
    let l = l.max(1);
    let mut x = vec![0.0; p];
    for (ci, cols) in sig.iter().enumerate() {
        let w = rs.w[ci];
        let (ein, eho) = (&rs.e_in[ci], &rs.e_ho[ci]);
        for (k0, k1) in windows(rs, ci, l) {
            let m = (k1 - k0) as f64;
            let par = rs.parity(k0);
            let st = &mut out[par];
            let mean = |v: &[f64]| v[k0..k1].iter().sum::<f64>() / m;
            for (j, xj) in x.iter_mut().enumerate() {
                *xj = if cols[j].is_empty() { 0.0 } else { mean(&cols[j]) };
            }
            let (ri, rh) = (mean(ein), mean(eho));
            // Windows weigh by their length so a short last window counts less.
            let ww = w * m / l as f64;
            for i in 0..p {
                st.b_in[i] += ww * x[i] * ri;
                st.b_ho[i] += ww * x[i] * rh;
                for j in 0..p {
                    st.a[(i, j)] += ww * x[i] * x[j];
                }
                if ci == rs.prim {
                    st.s_prim[i] += x[i] * m;
                }
            }
            st.c_ho += ww * rh * rh;
        }
    }
    out
}

/// The statistics of parity `par` summed over runs: each item is a run's
/// state, its signature and its window length. `None` without any run.
pub fn stats_sum<'a>(
    runs: impl Iterator<Item = (&'a RunState, &'a Sig, usize)>,
    p: usize,
    par: usize,
) -> Option<Stats> {
    let mut tot: Option<Stats> = None;
    for (rs, sig, l) in runs {
        let [even, odd] = stats(rs, sig, p, l);
        let s = if par == 0 { even } else { odd };
        match &mut tot {
            Some(t) => t.add(&s),
            None => tot = Some(s),
        }
    }
    tot
}

/// Bounded least squares: minimise θᵀAθ − 2bᵀθ (+ a tiny ridge) with θ
/// inside `bounds`. Active set: a parameter that leaves its bounds is fixed
/// at the bound and the others are solved again (clamping after an
/// unconstrained solve would leave the free ones fitted to the wrong
/// remainder when the columns are correlated).
pub fn solve(a: &DMatrix<f64>, b: &DVector<f64>, bounds: &[(f64, f64)]) -> DVector<f64> {
    let p = b.len();
    let tr = (0..p).map(|i| a[(i, i)]).sum::<f64>().max(1e-300);
    let mut m = a.clone();
    for i in 0..p {
        m[(i, i)] += 1e-9 * tr / p as f64 + 1e-300;
    }
    // Parameters held at a bound (None = free).
    let mut fixed: Vec<Option<f64>> = bounds
        .iter()
        .map(|&(lo, hi)| if lo == hi { Some(lo) } else { None })
        .collect();
    let mut th = DVector::zeros(p);
    for _ in 0..=p {
        let free: Vec<usize> = (0..p).filter(|&i| fixed[i].is_none()).collect();
        for i in 0..p {
            th[i] = fixed[i].unwrap_or(0.0);
        }
        if free.is_empty() {
            break;
        }
        // Reduced system on the free parameters, the fixed ones moved to the right.
        let nf = free.len();
        let mf = DMatrix::from_fn(nf, nf, |r, c| m[(free[r], free[c])]);
        let bf = DVector::from_fn(nf, |r, _| {
            b[free[r]]
                - (0..p)
                    .filter_map(|j| fixed[j].map(|x| m[(free[r], j)] * x))
                    .sum::<f64>()
        });
        let xf = mf
            .clone()
            .cholesky()
            .map(|c| c.solve(&bf))
            .or_else(|| mf.lu().solve(&bf))
            .unwrap_or_else(|| DVector::zeros(nf));
        let mut changed = false;
        for (r, &i) in free.iter().enumerate() {
            let x = if xf[r].is_finite() { xf[r] } else { 0.0 };
            let (lo, hi) = bounds[i];
            if x < lo || x > hi {
                fixed[i] = Some(x.clamp(lo, hi));
                changed = true;
            }
            th[i] = x.clamp(lo, hi);
        }
        if !changed {
            break;
        }
    }
    th
}

/// Parameters of one effect, fitted with cross-validation.
#[derive(Clone, Debug)]
pub struct Fitted {
    /// Fitted on all fit data (per-run effects: the mean of the runs).
    pub theta_all: Vec<f64>,
    /// Per run: [θ applied to even blocks, θ applied to odd blocks], never fitted on them.
    pub theta_cv: Vec<[Vec<f64>; 2]>,
    /// Per run, fitted on all of its blocks (per-run effects) or θ_all.
    pub theta_in: Vec<Vec<f64>>,
    /// Per run: held-out SSE before and after.
    pub sse_before: Vec<f64>,
    pub sse_after: Vec<f64>,
    /// Per run: predicted change of the residual energy (held-out), in the primary channel's units·s.
    pub d_energy: Vec<f64>,
}

impl Fitted {
    /// No runs fitted yet.
    pub fn empty() -> Fitted {
        Fitted {
            theta_all: vec![],
            theta_cv: vec![],
            theta_in: vec![],
            sse_before: vec![],
            sse_after: vec![],
            d_energy: vec![],
        }
    }
}

/// Fit one effect over `runs` with cross-validation. `st[r]` = stats of run r.
pub fn fit_cv(st: &[[Stats; 2]], scope: Scope, bounds: &[(f64, f64)], dts: &[f64]) -> Fitted {
    let p = bounds.len();
    let nr = st.len();
    let mut tot = [Stats::zero(p), Stats::zero(p)];
    for s in st {
        tot[0].add(&s[0]);
        tot[1].add(&s[1]);
    }
    let mut all = tot[0].clone();
    all.add(&tot[1]);
    let v = |d: &DVector<f64>| d.iter().copied().collect::<Vec<f64>>();
    let mut out = Fitted::empty();
    match scope {
        Scope::Global => {
            let th_all = solve(&all.a, &all.b_in, bounds);
            out.theta_all = v(&th_all);
            let par_th = [
                solve(&tot[1].a, &tot[1].b_in, bounds),
                solve(&tot[0].a, &tot[0].b_in, bounds),
            ];
            for s in st {
                let ths = if nr >= 3 {
                    let mut rest = all.clone();
                    rest.a -= &s[0].a + &s[1].a;
                    rest.b_in -= &s[0].b_in + &s[1].b_in;
                    let t = solve(&rest.a, &rest.b_in, bounds);
                    [t.clone(), t]
                } else {
                    // Too few runs: the other blocks of every run.
                    [par_th[0].clone(), par_th[1].clone()]
                };
                out.theta_in.push(v(&th_all));
                out.theta_cv.push([v(&ths[0]), v(&ths[1])]);
                let z = DVector::zeros(p);
                out.sse_before.push(s[0].sse(&z) + s[1].sse(&z));
                out.sse_after.push(s[0].sse(&ths[0]) + s[1].sse(&ths[1]));
                out.d_energy.push(s[0].s_prim.dot(&ths[0]) + s[1].s_prim.dot(&ths[1]));
            }
        }
        Scope::PerRun => {
            let mut mean = vec![0.0; p];
            for s in st {
                let t_even = solve(&s[0].a, &s[0].b_in, bounds);
                let t_odd = solve(&s[1].a, &s[1].b_in, bounds);
                let mut both = s[0].clone();
                both.add(&s[1]);
                let t_in = solve(&both.a, &both.b_in, bounds);
                for (m, x) in mean.iter_mut().zip(t_in.iter()) {
                    *m += x / nr as f64;
                }
                // Even blocks get the fit on the odd ones, and vice versa.
                let ths = [t_odd, t_even];
                out.theta_in.push(v(&t_in));
                let z = DVector::zeros(p);
                out.sse_before.push(s[0].sse(&z) + s[1].sse(&z));
                out.sse_after.push(s[0].sse(&ths[0]) + s[1].sse(&ths[1]));
                out.d_energy.push(s[0].s_prim.dot(&ths[0]) + s[1].s_prim.dot(&ths[1]));
                out.theta_cv.push([v(&ths[0]), v(&ths[1])]);
            }
            out.theta_all = mean;
        }
    }
    for (d, dt) in out.d_energy.iter_mut().zip(dts) {
        *d *= dt;
    }
    out
}

/// Subtract a fitted effect from a run's tracks: θ_in from `e_in`, the
/// cross-fitted θ from `e_ho`.
pub fn subtract(rs: &mut RunState, sig: &Sig, theta_in: &[f64], theta_cv: &[Vec<f64>; 2]) {
    for (ci, cols) in sig.iter().enumerate() {
        for (j, col) in cols.iter().enumerate() {
            if col.is_empty() {
                continue;
            }
            let (e_in, e_ho, pars) = (&mut rs.e_in[ci], &mut rs.e_ho[ci], &rs.par);
            for (k, x) in col.iter().enumerate().take(rs.n) {
                let par = pars.get(k).copied().unwrap_or(0) as usize;
                e_in[k] -= x * theta_in[j];
                e_ho[k] -= x * theta_cv[par][j];
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A bound that binds fixes its parameter and the others are refitted to
    /// what is left (clamping the free solution would keep x1 = −1).
    #[test]
    fn bounded_solve_refits_the_free_parameters() {
        let a = DMatrix::from_row_slice(2, 2, &[1.0, 0.9, 0.9, 1.0]);
        let b = DVector::from_row_slice(&[1.1, 0.8]); // unconstrained optimum (2, −1)
        let free = solve(&a, &b, &[(f64::NEG_INFINITY, f64::INFINITY); 2]);
        assert!((free[0] - 2.0).abs() < 1e-6 && (free[1] + 1.0).abs() < 1e-6, "{free}");
        let th = solve(&a, &b, &[(0.0, 1.0), (f64::NEG_INFINITY, f64::INFINITY)]);
        assert!((th[0] - 1.0).abs() < 1e-12, "{th}");
        assert!((th[1] + 0.1).abs() < 1e-6, "{th}");
        // A parameter with equal bounds is held there.
        let th = solve(&a, &b, &[(0.5, 0.5), (f64::NEG_INFINITY, f64::INFINITY)]);
        assert!(
            (th[0] - 0.5).abs() < 1e-12 && (th[1] - (0.8 - 0.45)).abs() < 1e-6,
            "{th}"
        );
    }
}
