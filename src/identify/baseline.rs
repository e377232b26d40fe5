//! The baseline every agreement figure on real data is set beside: a small
//! classification tree (depth ≤ 4, Gini splits) predicting engine on from
//! speed, wheel power request and SOC, fitted on the same steps the
//! strategy was fitted on and judged on the same held-out ones. A strategy
//! replica that does not beat it has not learnt more than a stateless rule.

use super::log_inputs::LogRun;
use super::metrics::near_transitions;

pub const MAX_DEPTH: usize = 4;
/// Candidate thresholds per feature and node (quantiles of the node's data).
const CANDIDATES: usize = 48;
const MIN_LEAF: usize = 20;

#[derive(Clone, Debug)]
enum Node {
    Leaf(bool),
    Split {
        feature: usize,
        threshold: f64,
        below: Box<Node>,
        above: Box<Node>,
    },
}

/// A fitted tree.
#[derive(Clone, Debug)]
pub struct Tree {
    root: Node,
}

fn features(l: &LogRun, k: usize) -> [f64; 3] {
    let i = &l.inputs[k];
    [i.v_mps, i.wheel_power_req_w, i.soc]
}

fn gini(on: usize, n: usize) -> f64 {
    if n == 0 {
        return 0.0;
    }
    let p = on as f64 / n as f64;
    2.0 * p * (1.0 - p) * n as f64
}

// `f` indexes the feature of each sample inside the sort and the scan.
#[allow(clippy::needless_range_loop)]
fn grow(x: &[[f64; 3]], y: &[bool], idx: &mut [usize], depth: usize) -> Node {
    let n = idx.len();
    let on = idx.iter().filter(|&&i| y[i]).count();
    let leaf = Node::Leaf(2 * on >= n && n > 0);
    if depth == 0 || n < 2 * MIN_LEAF || on == 0 || on == n {
        return leaf;
    }
    let mut best: Option<(f64, usize, f64)> = None;
    let parent = gini(on, n);
    for f in 0..3 {
        idx.sort_by(|&a, &b| x[a][f].total_cmp(&x[b][f]));
        // Prefix counts of "on" along the sorted order.
        let mut ons = Vec::with_capacity(n + 1);
        ons.push(0usize);
        for &i in idx.iter() {
            ons.push(ons[ons.len() - 1] + y[i] as usize);
        }
        for c in 1..CANDIDATES {
            let cut = c * n / CANDIDATES;
            if cut < MIN_LEAF || n - cut < MIN_LEAF {
                continue;
            }
            let (a, b) = (x[idx[cut - 1]][f], x[idx[cut]][f]);
            if a == b {
                continue;
            }
            let g = gini(ons[cut], cut) + gini(on - ons[cut], n - cut);
            if g < parent - 1e-9 && best.is_none_or(|(bg, _, _)| g < bg) {
                best = Some((g, f, 0.5 * (a + b)));
            }
        }
    }
    let Some((_, feature, threshold)) = best else {
        return leaf;
    };
    let (mut lo, mut hi): (Vec<usize>, Vec<usize>) = idx.iter().partition(|&&i| x[i][feature] < threshold);
    Node::Split {
        feature,
        threshold,
        below: Box::new(grow(x, y, &mut lo, depth - 1)),
        above: Box::new(grow(x, y, &mut hi, depth - 1)),
    }
}

impl Tree {
    /// Fit on the steps of `runs` where `mask` holds (all when `None`).
    pub fn fit(runs: &[LogRun], masks: &[Option<Vec<bool>>]) -> Tree {
        let (mut x, mut y) = (Vec::new(), Vec::new());
        for (l, m) in runs.iter().zip(masks) {
            for k in 0..l.n() {
                if m.as_ref().is_none_or(|m| m[k]) {
                    x.push(features(l, k));
                    y.push(l.engine_on[k]);
                }
            }
        }
        let mut idx: Vec<usize> = (0..x.len()).collect();
        Tree {
            root: grow(&x, &y, &mut idx, MAX_DEPTH),
        }
    }

    pub fn predict(&self, f: [f64; 3]) -> bool {
        let mut n = &self.root;
        loop {
            match n {
                Node::Leaf(v) => return *v,
                Node::Split {
                    feature,
                    threshold,
                    below,
                    above,
                } => {
                    n = if f[*feature] < *threshold { below } else { above };
                }
            }
        }
    }

    /// Engine-on agreement on the steps of `runs` where `mask` holds, outside
    /// ±1 s of the log's starts and stops (as for the strategy).
    pub fn agreement(&self, runs: &[LogRun], masks: &[Option<Vec<bool>>]) -> f64 {
        let (mut n, mut ok) = (0usize, 0usize);
        for (l, m) in runs.iter().zip(masks) {
            let near = near_transitions(&l.engine_on, l.dt_s);
            for k in 0..l.n() {
                if near[k] || !m.as_ref().is_none_or(|m| m[k]) {
                    continue;
                }
                n += 1;
                ok += (self.predict(features(l, k)) == l.engine_on[k]) as usize;
            }
        }
        if n == 0 {
            0.0
        } else {
            ok as f64 / n as f64
        }
    }
}
