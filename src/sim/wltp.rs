//! WLTP type-approval procedure for off-vehicle-charging hybrids (OVC-HEV),
//! simplified from UN GTR 15 Annex 8 / EU 2017/1151 Annex XXI Sub-Annex 8:
//!
//! 1. Charge-depleting test: consecutive cycles from the initial (full)
//!    battery until the break-off criterion: the relative electric energy
//!    change REEC_j = |ΔE_batt,j| / E_cycle,j falls below 0.04 (E_cycle is
//!    the positive wheel energy the cycle demands). That cycle confirms
//!    charge sustaining; the one before it is the transition cycle, the last
//!    of the n_CD charge-depleting cycles.
//! 2. Charge-sustaining test: one cycle started at the SOC the CD test ended
//!    with (no ΔSOC correction of the CS CO2 is applied; the net battery
//!    energy of that cycle is reported so the user can judge it).
//! 3. Utility factor (fractional, EU): UF(d) = 1 − exp(−Σ_{i=1..10} c_i (d/d_n)^i),
//!    d_n = 800 km, c = [26.25, −38.94, −631.05, 5964.83, −25094.60,
//!    60380.21, −87517.16, 75513.77, −35748.77, 7154.94]
//!    (Regulation (EU) 2017/1151, Annex XXI, Sub-Annex 8, Appendix 5).
//!    UF_j = UF(d_1 + … + d_j) − UF(d_1 + … + d_{j−1}).
//! 4. Weighted CO2 = Σ_j UF_j · CO2_CD,j + (1 − Σ_j UF_j) · CO2_CS;
//!    weighted electric consumption = Σ_j UF_j · EC_CD,j (DC energy at the
//!    battery terminals per km; the regulation uses AC recharge energy).
//!
//! The CD test runs as one simulation over repeated cycles, so SOC, engine
//! temperature and strategy state carry over from cycle to cycle.

use super::trace::col;
use super::{simulate, Plant, SimOptions};
use crate::cycle::Cycle;
use crate::hcu::Controller;
use serde::Serialize;

/// EU utility-factor coefficients c_1..c_10 and normalisation distance.
pub const UF_COEFFS: [f64; 10] = [
    26.25, -38.94, -631.05, 5964.83, -25094.60, 60380.21, -87517.16, 75513.77, -35748.77, 7154.94,
];
pub const UF_DN_KM: f64 = 800.0;
/// Break-off criterion on the relative electric energy change.
pub const REEC_LIMIT: f64 = 0.04;

/// Fractional utility factor at cumulative distance `d_km`.
pub fn utility_factor(d_km: f64) -> f64 {
    let x = (d_km / UF_DN_KM).max(0.0);
    let mut s = 0.0;
    let mut p = 1.0;
    for c in UF_COEFFS {
        p *= x;
        s += c * p;
    }
    (1.0 - (-s).exp()).clamp(0.0, 1.0)
}

#[derive(Clone, Debug, Serialize, PartialEq, schemars::JsonSchema)]
pub struct OvcCycle {
    pub index: usize,
    pub distance_km: f64,
    pub fuel_g: f64,
    pub co2_g_per_km: f64,
    /// Net battery energy (discharge positive), kWh.
    pub battery_kwh: f64,
    pub electric_wh_per_km: f64,
    pub wheel_energy_kwh: f64,
    pub reec: f64,
    pub soc_start_pct: f64,
    pub soc_end_pct: f64,
    pub engine_on_share: f64,
    pub utility_factor: f64,
}

#[derive(Clone, Debug, Serialize, PartialEq, schemars::JsonSchema)]
pub struct OvcReport {
    pub vehicle: String,
    pub cycle: String,
    pub dt_s: f64,
    /// Charge-depleting cycles (through the transition cycle), then the confirmation cycle.
    pub cd_test: Vec<OvcCycle>,
    pub n_cd_cycles: usize,
    pub break_off_reached: bool,
    /// R_CDC: distance of the charge-depleting cycles, km.
    pub cd_range_km: f64,
    /// Distance driven before the engine first ran, km (equivalent all-electric range).
    pub electric_range_km: f64,
    /// Displayed SOC the charge-sustaining test starts from, %.
    pub cs_soc_start_pct: f64,
    pub cs_co2_g_per_km: f64,
    pub cs_fuel_l_per_100km: f64,
    pub cs_battery_kwh: f64,
    pub uf_sum: f64,
    pub weighted_co2_g_per_km: f64,
    pub weighted_electric_wh_per_km: f64,
    pub utility_factor_formula: String,
    /// With `--cs-correction`: the CS test corrected to zero battery
    /// balance by the series method (`cs_correction`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cs_correction: Option<super::cs_correction::CsCorrection>,
    /// The weighted CO2 with the corrected CS figure in place of the raw one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub weighted_co2_corrected_g_per_km: Option<f64>,
}

/// Run the procedure with at most `max_cycles` CD cycles (including the confirmation cycle).
pub fn ovc_procedure(
    plant: &Plant,
    cycle: &Cycle,
    controller: &mut dyn Controller,
    dt_s: f64,
    soc0_cs: Option<f64>,
    max_cycles: usize,
) -> Result<OvcReport, crate::cycle::CycleError> {
    ovc_procedure_traced(plant, cycle, controller, dt_s, soc0_cs, max_cycles).map(|o| o.report)
}

/// The procedure's report with the traces of its two tests (for the HTML report).
pub struct OvcRun {
    pub report: OvcReport,
    /// The charge-depleting test: the cycle repeated `max_cycles` times (the
    /// report's cycles end at the break-off).
    pub cd_trace: crate::sim::trace::Trace,
    /// Rows of `cd_trace` up to the end of the report's last cycle.
    pub cd_rows: usize,
    /// The charge-sustaining test.
    pub cs_trace: crate::sim::trace::Trace,
}

/// [`ovc_procedure`], keeping the traces.
pub fn ovc_procedure_traced(
    plant: &Plant,
    cycle: &Cycle,
    controller: &mut dyn Controller,
    dt_s: f64,
    soc0_cs: Option<f64>,
    max_cycles: usize,
) -> Result<OvcRun, crate::cycle::CycleError> {
    let n = max_cycles.max(2);
    let base_len = cycle.duration_s();
    // Checked before the repetitions are built: they are as long as the grid.
    let steps = n as f64 * base_len / dt_s;
    if steps.is_nan() || steps >= crate::cycle::MAX_SAMPLES as f64 {
        return Err(crate::cycle::CycleError::TooManySamples {
            name: format!("{}x{n}", cycle.name),
            duration_s: n as f64 * base_len,
            dt_s,
            limit: crate::cycle::MAX_SAMPLES,
        });
    }
    let cd = cycle.repeat(n).resample(dt_s)?;
    let r = simulate(plant, &cd, controller, &SimOptions::default());
    let t = &r.trace;
    let (time, dist, fuel, e_used, soc, on) = (
        t.column(col::TIME_S),
        t.column(col::DISTANCE_M),
        t.column(col::FUEL_RATE_GPS),
        t.column(col::BATTERY_ENERGY_USED_KWH),
        t.column(col::SOC_PCT),
        t.column(col::ENGINE_ON),
    );
    let (wt, v) = (t.column(col::WHEEL_TORQUE_NM), t.column(col::SPEED_KMH));
    let r_w = plant.body.wheel_radius_m;
    let co2_per_g = plant.fuel().map(|f| f.co2_per_fuel()).unwrap_or(0.0);
    let steps = time.len();
    let mut cycles: Vec<OvcCycle> = Vec::new();
    let mut uf_prev = 0.0;
    let mut d_cum = 0.0;
    let mut break_off = None;
    let mut cd_rows = 0;
    for j in 0..n {
        let k0 = ((j as f64 * base_len) / dt_s).round() as usize;
        let k1 = (((j + 1) as f64 * base_len) / dt_s).round().min((steps - 1) as f64) as usize;
        if k1 <= k0 {
            break;
        }
        let d_km = (dist[k1] - dist[k0]) / 1000.0;
        let fuel_g: f64 = (k0..k1).map(|k| fuel[k] * dt_s).sum();
        let wheel_kwh: f64 = (k0..k1)
            .map(|k| (wt[k] * v[k] / 3.6 / r_w).max(0.0) * dt_s)
            .sum::<f64>()
            / 3.6e6;
        let e_kwh = e_used[k1] - e_used[k0];
        let reec = if wheel_kwh > 0.0 { e_kwh.abs() / wheel_kwh } else { 0.0 };
        d_cum += d_km;
        cd_rows = k1 + 1;
        let uf = utility_factor(d_cum);
        cycles.push(OvcCycle {
            index: j + 1,
            distance_km: d_km,
            fuel_g,
            co2_g_per_km: if d_km > 0.0 { fuel_g * co2_per_g / d_km } else { 0.0 },
            battery_kwh: e_kwh,
            electric_wh_per_km: if d_km > 0.0 { e_kwh * 1000.0 / d_km } else { 0.0 },
            wheel_energy_kwh: wheel_kwh,
            reec,
            soc_start_pct: soc[k0],
            soc_end_pct: soc[k1],
            engine_on_share: (k0..k1).filter(|&k| on[k] > 0.5).count() as f64 / (k1 - k0) as f64,
            utility_factor: uf - uf_prev,
        });
        uf_prev = uf;
        if j > 0 && reec < REEC_LIMIT {
            break_off = Some(j);
            break;
        }
    }
    let n_cd = break_off.unwrap_or(cycles.len());
    let cd_cycles = &cycles[..n_cd.min(cycles.len())];
    let uf_sum: f64 = cd_cycles.iter().map(|c| c.utility_factor).sum();
    let electric_range_km = match on.iter().position(|x| *x > 0.5) {
        Some(k) => dist[k] / 1000.0,
        None => dist[steps - 1] / 1000.0,
    };
    // CS test at the level the CD test ended with.
    let soc_cs = soc0_cs.unwrap_or_else(|| cycles.last().map(|c| c.soc_end_pct / 100.0).unwrap_or(0.0));
    let cs_plant = plant.with_initial_soc(soc_cs);
    let cs = simulate(&cs_plant, &cycle.resample(dt_s)?, controller, &SimOptions::default());
    let s = &cs.summary;
    let cs_co2 = s.co2_g_per_km;
    let weighted_co2 =
        cd_cycles.iter().map(|c| c.utility_factor * c.co2_g_per_km).sum::<f64>() + (1.0 - uf_sum) * cs_co2;
    let weighted_ec = cd_cycles
        .iter()
        .map(|c| c.utility_factor * c.electric_wh_per_km)
        .sum::<f64>();
    let report = OvcReport {
        vehicle: plant.name.clone(),
        cycle: cycle.name.clone(),
        dt_s,
        n_cd_cycles: n_cd,
        break_off_reached: break_off.is_some(),
        cd_range_km: cd_cycles.iter().map(|c| c.distance_km).sum(),
        cd_test: cycles,
        electric_range_km,
        cs_soc_start_pct: 100.0 * soc_cs,
        cs_co2_g_per_km: cs_co2,
        cs_fuel_l_per_100km: s.fuel_l_per_100km,
        cs_battery_kwh: cs.trace.column(col::BATTERY_ENERGY_USED_KWH).last().copied().unwrap_or(0.0),
        uf_sum,
        weighted_co2_g_per_km: weighted_co2,
        weighted_electric_wh_per_km: weighted_ec,
        utility_factor_formula: format!(
            "UF(d) = 1 - exp(-sum_i c_i (d/{UF_DN_KM} km)^i), c = {UF_COEFFS:?} (EU 2017/1151 Annex XXI Sub-Annex 8 App. 5)"
        ),
        cs_correction: None,
        weighted_co2_corrected_g_per_km: None,
    };
    Ok(OvcRun {
        report,
        cd_rows,
        cd_trace: r.trace,
        cs_trace: cs.trace,
    })
}

impl OvcReport {
    /// Correct the CS test to zero battery balance by the series method
    /// (the CS test's cycle `cycle` from its start SOC and ±1, ±2 points)
    /// and weight the corrected figure in.
    pub fn correct_cs(
        &mut self,
        plant: &Plant,
        cycle: &crate::cycle::SampledCycle,
        controller: &mut dyn Controller,
    ) -> Result<(), super::cs_correction::CsCorrectionError> {
        let c = super::cs_correction::cs_correction(plant, cycle, controller, self.cs_soc_start_pct)?;
        let cs_share = 1.0 - self.uf_sum;
        self.weighted_co2_corrected_g_per_km =
            Some(self.weighted_co2_g_per_km + cs_share * (c.co2_corrected_g_per_km - self.cs_co2_g_per_km));
        self.cs_correction = Some(c);
        Ok(())
    }

    pub fn to_text(&self) -> String {
        use std::fmt::Write;
        let mut s = String::new();
        let _ = writeln!(
            s,
            "WLTP OVC-HEV procedure: {} on {} (dt {} s)",
            self.vehicle, self.cycle, self.dt_s
        );
        let _ = writeln!(
            s,
            "  cycle  distance   CO2 g/km   battery kWh   Wh/km    REEC   SOC start→end   engine on   UF_j"
        );
        for c in &self.cd_test {
            let _ = writeln!(
                s,
                "  {:>5}  {:>6.2} km  {:>8.1}  {:>11.3}  {:>6.1}  {:>6.3}   {:>5.1} → {:>5.1}   {:>7.1} %  {:.4}",
                c.index,
                c.distance_km,
                c.co2_g_per_km,
                c.battery_kwh,
                c.electric_wh_per_km,
                c.reec,
                c.soc_start_pct,
                c.soc_end_pct,
                c.engine_on_share * 100.0,
                c.utility_factor
            );
        }
        let _ = writeln!(
            s,
            "  break-off (REEC < {REEC_LIMIT}) {}",
            if self.break_off_reached {
                format!("after {} CD cycles", self.n_cd_cycles)
            } else {
                "not reached".into()
            }
        );
        let _ = writeln!(s, "  CD range R_CDC                {:8.2} km", self.cd_range_km);
        let _ = writeln!(s, "  electric range (engine off)   {:8.2} km", self.electric_range_km);
        let _ = writeln!(
            s,
            "  CS CO2                        {:8.1} g/km ({:.2} l/100 km, battery {:+.3} kWh)",
            self.cs_co2_g_per_km, self.cs_fuel_l_per_100km, self.cs_battery_kwh
        );
        let _ = writeln!(s, "  sum of UF over CD cycles      {:8.4}", self.uf_sum);
        let _ = writeln!(
            s,
            "  UF-weighted CO2               {:8.1} g/km",
            self.weighted_co2_g_per_km
        );
        let _ = writeln!(
            s,
            "  UF-weighted electric (DC)     {:8.1} Wh/km",
            self.weighted_electric_wh_per_km
        );
        let _ = writeln!(s, "  {}", self.utility_factor_formula);
        if let (Some(c), Some(w)) = (&self.cs_correction, self.weighted_co2_corrected_g_per_km) {
            s += &c.to_text();
            let _ = writeln!(s, "  UF-weighted CO2, CS corrected  {w:8.1} g/km");
        }
        s
    }
}

impl Plant {
    /// The same plant started at displayed SOC `disp` (0..1).
    pub fn with_initial_soc(&self, disp: f64) -> Plant {
        let mut p = self.clone();
        if let Some(b) = &p.battery {
            p.soc0 = b.true_soc_from_displayed(disp.clamp(0.0, 1.0));
        }
        p
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn utility_factor_is_monotone_from_0_to_1() {
        assert_eq!(utility_factor(0.0), 0.0);
        let mut last = 0.0;
        for d in (10..=800).step_by(10) {
            let u = utility_factor(d as f64);
            assert!(u >= last && u <= 1.0);
            last = u;
        }
        // The EU curve credits a 50 km charge-depleting range with ≈ 3/4 of
        // the driving and saturates near 1 well before d_n.
        assert!((0.72..0.78).contains(&utility_factor(50.0)), "{}", utility_factor(50.0));
        assert!(utility_factor(100.0) > utility_factor(50.0) && utility_factor(400.0) > 0.99);
    }
}
