//! Charge-sustaining CO2 corrected to a zero battery balance, by the series
//! method of the regulations for hybrids (UN ECE R101 Annex 8 and UN GTR 15
//! Annex 8 Appendix 2): CS tests of the same cycle with different battery
//! balances, the CO2 regressed on the electric energy balance per km
//! (EC_DC, Wh/km, discharge positive), and the run's CO2 corrected along
//! that line: CO2_corrected = CO2 − K_CO2 · EC_DC, with K_CO2 the slope of
//! the line (g/km per Wh/km). The regulations leave the series to the
//! manufacturer's tests; emsc drives it: the run itself and runs from its
//! start SOC ± 1 and ± 2 displayed points, everything else the same.
//!
//! Not modelled: the regulations' criterion for when a correction is
//! required (and that WLTP applies it only to a discharging test); emsc
//! reports both figures and leaves the choice to the user.

use super::{simulate, Plant, SimOptions};
use crate::cycle::SampledCycle;
use crate::hcu::Controller;
use serde::Serialize;

/// Start-SOC offsets of the series around the run's own, displayed points.
pub const SERIES_OFFSETS_PCT: [f64; 5] = [-2.0, -1.0, 0.0, 1.0, 2.0];
/// The series must spread its balances by at least this much for a slope,
/// Wh/km (a battery too small to matter, or a strategy that restores the
/// same balance from every start).
pub const MIN_EC_SPREAD_WH_PER_KM: f64 = 0.5;

/// One CS test of the series.
#[derive(Clone, Debug, PartialEq, Serialize, schemars::JsonSchema)]
pub struct SeriesPoint {
    pub soc_start_pct: f64,
    pub soc_end_pct: f64,
    /// Battery energy drawn per km, Wh/km (negative when charged).
    pub ec_dc_wh_per_km: f64,
    pub co2_g_per_km: f64,
}

/// The correction of one run (`docs/wltp.md`, "Battery balance").
#[derive(Clone, Debug, PartialEq, Serialize, schemars::JsonSchema)]
pub struct CsCorrection {
    /// The run's own CO2 and balance.
    pub co2_uncorrected_g_per_km: f64,
    pub ec_dc_wh_per_km: f64,
    /// Slope of CO2 over EC_DC, g/km per Wh/km (negative: drawing on the
    /// battery saves fuel).
    pub k_co2: f64,
    /// CO2 at zero balance on the line through the run: CO2 − K_CO2 · EC_DC.
    pub co2_corrected_g_per_km: f64,
    /// Coefficient of determination of the line over the series.
    pub r2: f64,
    /// Largest distance of a series point from the line, g/km.
    pub max_residual_g_per_km: f64,
    /// The series holds a charging and a discharging test (otherwise the
    /// corrected figure is an extrapolation).
    pub straddles_zero: bool,
    pub series: Vec<SeriesPoint>,
}

/// Why a run cannot be corrected.
#[derive(Clone, Debug, PartialEq)]
pub enum CsCorrectionError {
    NoBattery,
    /// Without an engine the CO2 is zero at any balance.
    NoEngine,
    NoDistance,
    /// A test of the series gave no finite CO2 or balance.
    NonFinite {
        soc_start_pct: f64,
    },
    /// The series' balances spread less than [`MIN_EC_SPREAD_WH_PER_KM`].
    FlatSeries {
        spread_wh_per_km: f64,
    },
}

impl std::fmt::Display for CsCorrectionError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            CsCorrectionError::NoBattery => write!(f, "the vehicle has no traction battery: there is no battery balance to correct"),
            CsCorrectionError::NoEngine => write!(f, "the vehicle has no engine: its CO2 is zero at any battery balance"),
            CsCorrectionError::NoDistance => write!(f, "the cycle covers no distance: CO2 per km is undefined"),
            CsCorrectionError::NonFinite { soc_start_pct } => write!(
                f,
                "the series' test from {soc_start_pct:.1} % gave no finite CO2 or battery balance"
            ),
            CsCorrectionError::FlatSeries { spread_wh_per_km } => write!(
                f,
                "the series' battery balances spread only {spread_wh_per_km:.2} Wh/km (from start SOCs ±2 points): no slope to correct along (at least {MIN_EC_SPREAD_WH_PER_KM} Wh/km needed; a charge-depleting run that never starts the engine draws the same per km from any start)"
            ),
        }
    }
}

/// Whether `plant` has a battery balance whose CO2 can be corrected (a
/// traction battery and an engine): checked before anything runs.
pub fn applicable(plant: &Plant) -> Result<(), CsCorrectionError> {
    if plant.battery.is_none() {
        return Err(CsCorrectionError::NoBattery);
    }
    if plant.engine.is_none() {
        return Err(CsCorrectionError::NoEngine);
    }
    Ok(())
}

/// Run the series around displayed start SOC `soc0_pct` on `cycle` and
/// correct the run from `soc0_pct` to zero balance.
pub fn cs_correction(
    plant: &Plant,
    cycle: &SampledCycle,
    controller: &mut dyn Controller,
    soc0_pct: f64,
) -> Result<CsCorrection, CsCorrectionError> {
    applicable(plant)?;
    let opts = SimOptions {
        record_trace: false,
        ..Default::default()
    };
    let mut series = Vec::with_capacity(SERIES_OFFSETS_PCT.len());
    for d in SERIES_OFFSETS_PCT {
        let s0 = (soc0_pct + d).clamp(0.0, 100.0);
        let r = simulate(&plant.with_initial_soc(s0 / 100.0), cycle, controller, &opts);
        let s = &r.summary;
        if s.distance_km.is_nan() || s.distance_km <= 0.0 {
            return Err(CsCorrectionError::NoDistance);
        }
        if !(s.co2_g_per_km.is_finite() && s.elec_kwh_per_100km.is_finite()) {
            return Err(CsCorrectionError::NonFinite { soc_start_pct: s0 });
        }
        series.push(SeriesPoint {
            soc_start_pct: s.soc_start_pct,
            soc_end_pct: s.soc_end_pct,
            ec_dc_wh_per_km: 10.0 * s.elec_kwh_per_100km,
            co2_g_per_km: s.co2_g_per_km,
        });
    }
    let own = series[SERIES_OFFSETS_PCT.iter().position(|&d| d == 0.0).unwrap_or(0)].clone();
    let line = fit_line(&series)?;
    let residual = series
        .iter()
        .map(|p| (p.co2_g_per_km - (line.a + line.b * p.ec_dc_wh_per_km)).abs())
        .fold(0.0, f64::max);
    Ok(CsCorrection {
        co2_uncorrected_g_per_km: own.co2_g_per_km,
        ec_dc_wh_per_km: own.ec_dc_wh_per_km,
        k_co2: line.b,
        co2_corrected_g_per_km: own.co2_g_per_km - line.b * own.ec_dc_wh_per_km,
        r2: line.r2,
        max_residual_g_per_km: residual,
        straddles_zero: series.iter().any(|p| p.ec_dc_wh_per_km <= 0.0)
            && series.iter().any(|p| p.ec_dc_wh_per_km > 0.0),
        series,
    })
}

struct Line {
    a: f64,
    b: f64,
    r2: f64,
}

/// Least-squares line CO2 = a + b · EC_DC over the series.
fn fit_line(series: &[SeriesPoint]) -> Result<Line, CsCorrectionError> {
    let n = series.len() as f64;
    let mx = series.iter().map(|p| p.ec_dc_wh_per_km).sum::<f64>() / n;
    let my = series.iter().map(|p| p.co2_g_per_km).sum::<f64>() / n;
    let (lo, hi) = series.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
        (lo.min(p.ec_dc_wh_per_km), hi.max(p.ec_dc_wh_per_km))
    });
    let spread = hi - lo;
    if spread.is_nan() || spread < MIN_EC_SPREAD_WH_PER_KM {
        return Err(CsCorrectionError::FlatSeries {
            spread_wh_per_km: if spread.is_finite() { spread } else { 0.0 },
        });
    }
    let sxx: f64 = series.iter().map(|p| (p.ec_dc_wh_per_km - mx).powi(2)).sum();
    let sxy: f64 = series
        .iter()
        .map(|p| (p.ec_dc_wh_per_km - mx) * (p.co2_g_per_km - my))
        .sum();
    let syy: f64 = series.iter().map(|p| (p.co2_g_per_km - my).powi(2)).sum();
    let b = sxy / sxx;
    let r2 = if syy > 0.0 { (sxy * sxy) / (sxx * syy) } else { 1.0 };
    Ok(Line { a: my - b * mx, b, r2 })
}

impl CsCorrection {
    pub fn to_text(&self) -> String {
        let mut s = String::from("  charge-sustaining CO2 at zero battery balance (series method):\n");
        for p in &self.series {
            s += &format!(
                "    from {:>5.1} %  → {:>5.1} %   EC_DC {:>+7.2} Wh/km   CO2 {:>6.1} g/km\n",
                p.soc_start_pct, p.soc_end_pct, p.ec_dc_wh_per_km, p.co2_g_per_km
            );
        }
        s += &format!(
            "    K_CO2 {:+.3} g/km per Wh/km (r² {:.4}, points within {:.2} g/km of the line)\n",
            self.k_co2, self.r2, self.max_residual_g_per_km
        );
        s += &format!(
            "    CO2 uncorrected {:.1} g/km (EC_DC {:+.2} Wh/km) → corrected {:.1} g/km\n",
            self.co2_uncorrected_g_per_km, self.ec_dc_wh_per_km, self.co2_corrected_g_per_km
        );
        if !self.straddles_zero {
            s += "    warning: every test of the series charges (or every one discharges): the corrected figure extrapolates the line\n";
        }
        s
    }
}
