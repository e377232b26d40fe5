//! The sweep file (`SPEC.ron`): what to run, as lists and grids, expanded
//! into cases in one fixed order.

use serde::Deserialize;
use std::collections::BTreeMap;

/// `emsc sweep SPEC.ron`. Paths are relative to the spec file.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SweepSpec {
    /// Vehicle files.
    pub vehicles: Vec<String>,
    /// A strategy (`.ems`) for every vehicle instead of each one's own.
    #[serde(default)]
    pub strategy: Option<String>,
    /// Cycles: bundled names, CSV or MDF4 files, or folders of them.
    pub cycles: Vec<String>,
    /// Time step, s.
    #[serde(default = "default_dt")]
    pub dt: f64,
    /// User modes handed to the HCU (0 Hybrid, 1 EV, 2 E-Save, 3 Charge); none: 0.
    #[serde(default)]
    pub user_modes: Vec<f64>,
    /// Initial displayed SOC, %; none: each vehicle's own.
    #[serde(default)]
    pub soc0_pct: Vec<f64>,
    /// Strategy params, each over its values (in the param's declared unit).
    #[serde(default)]
    pub params: BTreeMap<String, Axis>,
    /// Strategy tables, each scaled by factors (unit "1").
    #[serde(default)]
    pub table_scales: BTreeMap<String, Axis>,
    /// How the `Range` axes are sampled, jointly.
    #[serde(default)]
    pub samples: Option<Samples>,
}

/// Joint samples of every `Range` axis.
#[derive(Clone, Debug, Deserialize, PartialEq)]
pub enum Samples {
    /// `n` points, each axis cut into `n` equal strata and each stratum
    /// used once (McKay's Latin hypercube), from a seeded generator.
    LatinHypercube { n: usize, seed: u64 },
    /// The first `n` points of an Owen-scrambled Sobol sequence (Burley's
    /// hash-based scrambling, `sobol_burley`), the scramble chosen by the
    /// seed: low-discrepancy, and balanced in every dimension at each power
    /// of two of `n`. At most 2^16 points, 256 ranges, seeds < 2^32.
    Sobol { n: usize, seed: u64 },
}

/// Limits of the Sobol generator (`sobol_burley`).
pub const SOBOL_MAX_POINTS: usize = 1 << 16;
pub const SOBOL_MAX_DIMS: usize = sobol_burley::NUM_DIMENSIONS as usize;

impl Samples {
    pub fn n(&self) -> usize {
        match *self {
            Samples::LatinHypercube { n, .. } | Samples::Sobol { n, .. } => n,
        }
    }

    /// Why these samples cannot be drawn over `dims` ranges, if they cannot.
    pub fn check(&self, dims: usize) -> Result<(), String> {
        match *self {
            Samples::LatinHypercube { n: 0, .. } => Err("a Latin hypercube of 0 points has no case".into()),
            Samples::Sobol { n: 0, .. } => Err("a Sobol sample of 0 points has no case".into()),
            Samples::Sobol { n, .. } if n > SOBOL_MAX_POINTS => Err(format!(
                "a Sobol sample has at most {SOBOL_MAX_POINTS} points (2^16), not {n}: use LatinHypercube for more"
            )),
            Samples::Sobol { .. } if dims > SOBOL_MAX_DIMS => Err(format!(
                "a Sobol sample covers at most {SOBOL_MAX_DIMS} ranges, not {dims}"
            )),
            Samples::Sobol { seed, .. } if seed > u64::from(u32::MAX) => {
                Err(format!("a Sobol seed is below 2^32 ({}), not {seed}", 1u64 << 32))
            }
            _ => Ok(()),
        }
    }

    /// The points: `dims` coordinates each in [0, 1), reproducible from the
    /// seed on any machine (the Latin hypercube's SplitMix64 is written out
    /// here, the Sobol generator's version is pinned by Cargo.lock).
    /// [`Samples::check`] first: out of its limits there are no points.
    pub fn unit_points(&self, dims: usize) -> Vec<Vec<f64>> {
        if self.check(dims).is_err() {
            return Vec::new();
        }
        match *self {
            Samples::LatinHypercube { n, seed } => latin_hypercube(n, seed, dims),
            Samples::Sobol { n, seed } => (0..n)
                .map(|i| {
                    (0..dims)
                        // Within the checked limits: i < 2^16, d < 256, seed < 2^32.
                        .map(|d| f64::from(sobol_burley::sample(i as u32, d as u32, seed as u32)))
                        .collect()
                })
                .collect(),
        }
    }
}

fn latin_hypercube(n: usize, seed: u64, dims: usize) -> Vec<Vec<f64>> {
    let mut state = seed;
    let mut next = move || {
        state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    };
    let mut pts = vec![vec![0.0; dims]; n];
    for d in 0..dims {
        // A random permutation of the strata (Fisher-Yates).
        let mut perm: Vec<usize> = (0..n).collect();
        for i in (1..n).rev() {
            let j = (next() % (i as u64 + 1)) as usize;
            perm.swap(i, j);
        }
        for (j, p) in pts.iter_mut().enumerate() {
            let u = (next() >> 11) as f64 / (1u64 << 53) as f64;
            p[d] = (perm[j] as f64 + u) / n as f64;
        }
    }
    pts
}

fn default_dt() -> f64 {
    0.1
}

/// The values of one swept quantity.
#[derive(Clone, Debug, Deserialize, PartialEq)]
pub enum Axis {
    /// These values.
    Values {
        values: Vec<f64>,
        /// The unit they are written in; must be the declared one.
        #[serde(default)]
        unit: Option<String>,
    },
    /// Sampled between `from` and `to` by the spec's `samples`, jointly
    /// with every other `Range`.
    Range {
        from: f64,
        to: f64,
        #[serde(default)]
        unit: Option<String>,
    },
    /// `steps` values from `from` to `to`, both included.
    Grid {
        from: f64,
        to: f64,
        steps: usize,
        #[serde(default)]
        unit: Option<String>,
    },
}

impl Axis {
    pub fn unit(&self) -> Option<&str> {
        match self {
            Axis::Values { unit, .. } | Axis::Grid { unit, .. } | Axis::Range { unit, .. } => unit.as_deref(),
        }
    }

    /// A `Range`'s ends (checked: finite, `from` < `to`), `None` for a list or grid.
    pub fn range(&self) -> Option<Result<(f64, f64), String>> {
        match *self {
            Axis::Range { from, to, .. } => Some(if from.is_finite() && to.is_finite() && from < to {
                Ok((from, to))
            } else {
                Err(format!(
                    "a range needs finite ends with `from` < `to`, not {from} .. {to}"
                ))
            }),
            _ => None,
        }
    }

    /// The values, in order; `Err` says what is wrong with the axis.
    pub fn values(&self) -> Result<Vec<f64>, String> {
        let v = match self {
            Axis::Range { .. } => return Err("a range is sampled, not listed".into()),
            Axis::Values { values, .. } => values.clone(),
            Axis::Grid { from, to, steps, .. } => {
                if *steps == 0 {
                    return Err("a grid of 0 steps has no value".into());
                }
                if *steps == 1 {
                    if from != to {
                        return Err("a grid of 1 step needs `from` = `to`".into());
                    }
                    vec![*from]
                } else {
                    let n = *steps - 1;
                    // Exact ends; interior points from the start (no accumulation).
                    (0..=n)
                        .map(|i| {
                            if i == n {
                                *to
                            } else {
                                from + (to - from) * (i as f64 / n as f64)
                            }
                        })
                        .collect()
                }
            }
        };
        if v.is_empty() {
            return Err("the axis has no value".into());
        }
        if let Some(x) = v.iter().find(|x| !x.is_finite()) {
            return Err(format!("{x} is not a finite number"));
        }
        Ok(v)
    }
}

/// Where the spec names `key` (a quoted name), as 1-based line and column,
/// for errors found after parsing.
pub fn locate(text: &str, key: &str) -> Option<(usize, usize)> {
    let needle = format!("\"{key}\"");
    let at = text.find(&needle)?;
    let line = text[..at].matches('\n').count() + 1;
    let col = at - text[..at].rfind('\n').map(|i| i + 1).unwrap_or(0) + 1;
    Some((line, col))
}

/// Parses the spec; a syntax error names line and column.
pub fn parse(text: &str) -> Result<SweepSpec, String> {
    // `unit: "%"` rather than `unit: Some("%")`.
    let opts = ron::Options::default().with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME);
    opts.from_str::<SweepSpec>(text)
        .map_err(|e| format!("{}:{}: {}", e.position.line, e.position.col, e.code))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grids_end_exactly_and_bad_axes_say_why() {
        let g = Axis::Grid {
            from: 0.7,
            to: 0.9,
            steps: 3,
            unit: None,
        };
        assert_eq!(g.values().unwrap(), vec![0.7, 0.7 + (0.9 - 0.7) * 0.5, 0.9]);
        let empty = Axis::Values {
            values: vec![],
            unit: None,
        };
        assert!(empty.values().unwrap_err().contains("no value"));
        let zero = Axis::Grid {
            from: 1.0,
            to: 2.0,
            steps: 0,
            unit: None,
        };
        assert!(zero.values().is_err());
        assert!(Axis::Values {
            values: vec![f64::NAN],
            unit: None
        }
        .values()
        .is_err());
    }

    #[test]
    fn a_latin_hypercube_uses_every_stratum_once_and_repeats_from_its_seed() {
        let s = Samples::LatinHypercube { n: 50, seed: 7 };
        let pts = s.unit_points(3);
        assert_eq!(pts.len(), 50);
        for d in 0..3 {
            let mut strata: Vec<usize> = pts.iter().map(|p| (p[d] * 50.0) as usize).collect();
            strata.sort_unstable();
            assert_eq!(strata, (0..50).collect::<Vec<_>>(), "dimension {d}");
            assert!(pts.iter().all(|p| (0.0..1.0).contains(&p[d])));
        }
        assert_eq!(pts, s.unit_points(3));
        assert_ne!(pts, Samples::LatinHypercube { n: 50, seed: 8 }.unit_points(3));
        // The dimensions are not the same permutation.
        assert_ne!(
            pts.iter().map(|p| (p[0] * 50.0) as usize).collect::<Vec<_>>(),
            pts.iter().map(|p| (p[1] * 50.0) as usize).collect::<Vec<_>>()
        );
    }

    #[test]
    fn a_sobol_sample_is_balanced_at_powers_of_two_and_repeats_from_its_seed() {
        let s = Samples::Sobol { n: 64, seed: 3 };
        let pts = s.unit_points(4);
        assert_eq!(pts.len(), 64);
        // (0, m, s)-net property per dimension: each of 64 equal strata holds one point.
        for d in 0..4 {
            let mut strata: Vec<usize> = pts.iter().map(|p| (p[d] * 64.0) as usize).collect();
            strata.sort_unstable();
            assert_eq!(strata, (0..64).collect::<Vec<_>>(), "dimension {d}");
        }
        // And jointly in two dimensions: 8 × 8 cells, one point each.
        let mut cells: Vec<usize> = pts
            .iter()
            .map(|p| (p[0] * 8.0) as usize * 8 + (p[1] * 8.0) as usize)
            .collect();
        cells.sort_unstable();
        assert_eq!(cells, (0..64).collect::<Vec<_>>());
        assert_eq!(pts, s.unit_points(4));
        assert_ne!(pts, Samples::Sobol { n: 64, seed: 4 }.unit_points(4));
        assert!(Samples::Sobol { n: 1 << 17, seed: 0 }.check(2).is_err());
        assert!(Samples::Sobol { n: 8, seed: 0 }.check(257).is_err());
        assert!(Samples::Sobol { n: 8, seed: 1 << 40 }.check(2).is_err());
        assert!(Samples::Sobol { n: 8, seed: 1 << 40 }.unit_points(2).is_empty());
    }

    #[test]
    fn a_syntax_error_names_its_line() {
        let e = parse("(vehicles: [\"a.ron\"],\n cycles: [\"nedc\"],\n dtt: 0.1)").unwrap_err();
        assert!(e.starts_with("3:"), "{e}");
        let s = parse(
            "(vehicles: [\"a.ron\"], cycles: [\"nedc\"], params: {\"k_hys\": Grid(from: 0.8, to: 0.9, steps: 2)})",
        )
        .unwrap();
        assert_eq!(s.params["k_hys"].values().unwrap(), vec![0.8, 0.9]);
        assert_eq!(locate("(\n  params: {\"k_hys\": x}", "k_hys"), Some((2, 12)));
    }
}
