//! HV battery: one OCV–R equivalent circuit for the pack (docs/physics.md,
//! "Battery").
//!
//! * OCV_cell(SOC) = a + b·(−ln SOC)^m + c·SOC + d·e^(n·(SOC−1)), pack = cell · n_series.
//! * R_pack = R_cell(SOC, T, charge|discharge) · n_series / n_parallel.
//! * i = (U_ocv − √(U_ocv² − 4PR)) / 2R (P > 0 discharge), U = U_ocv − iR, loss = i²R.
//! * SOC by coulomb counting on n_parallel · C_cell; charge current × coulombic efficiency.
//! * P_max = (OCV − I_max·R) · I_max, from peak/continuous current limits, the
//!   cell voltage limits and the SOC window (the current that would leave the
//!   window within the step is not allowed).
//!
//! The OCV equation is evaluated once, at build time, onto a fine uniform grid
//! (`OCV_POINTS`), together with its exact running integral Q·∫OCV dSOC, which
//! the energy audit uses as the battery's chemical energy.

use super::map::{Table1, Table2};

/// Grid points of the precomputed OCV curve over [SOC_GRID_MIN, 1].
pub const OCV_POINTS: usize = 2001;
/// Lowest SOC of the precomputed grid (the equation diverges at 0).
pub const SOC_GRID_MIN: f64 = 1e-3;

/// Parameters of the cell OCV equation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OcvParams {
    pub a: f64,
    pub b: f64,
    pub c: f64,
    pub d: f64,
    pub m: f64,
    pub n: f64,
}

impl OcvParams {
    /// Cell open-circuit voltage (the equation of docs/physics.md, "Battery"), V.
    pub fn cell_ocv_v(&self, soc: f64) -> f64 {
        let s = soc.clamp(SOC_GRID_MIN, 1.0);
        self.a + self.b * (-s.ln()).powf(self.m) + self.c * s + self.d * (self.n * (s - 1.0)).exp()
    }
}

/// Current limits (A, magnitudes) and how long the peak may be held.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CurrentLimits {
    pub discharge_peak_a: f64,
    pub discharge_cont_a: f64,
    pub charge_peak_a: f64,
    pub charge_cont_a: f64,
    pub peak_time_s: f64,
    /// Time to recover the full peak budget from empty while at or below the continuous current.
    pub recovery_time_s: f64,
}

/// Lumped battery thermal model: C·dT/dt = i²R − h·(T − T_ref).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BatteryThermal {
    pub heat_capacity_j_per_k: f64,
    pub h_w_per_k: f64,
    /// Coolant (or cooling air) temperature; the loop passes ambient when `None`.
    pub coolant_temp_c: Option<f64>,
}

#[derive(Clone, Debug)]
pub struct Battery {
    pub n_series: f64,
    pub n_parallel: f64,
    /// Pack capacity, C (A·s).
    pub capacity_as: f64,
    pub ocv_params: OcvParams,
    /// Pack OCV over SOC on a uniform grid.
    ocv_pack: Table1,
    /// Q·∫OCV dSOC from SOC_GRID_MIN, J, at the same grid points (exact for the piecewise-linear OCV).
    energy_j: Vec<f64>,
    /// Cell resistance over (SOC, T °C), Ω.
    pub r_discharge: Table2,
    pub r_charge: Table2,
    pub coulombic_eff: f64,
    pub limits: CurrentLimits,
    pub u_min_v: f64,
    pub u_max_v: f64,
    /// Optional caps on the power limits, W.
    pub p_dis_cap_w: f64,
    pub p_chg_cap_w: f64,
    /// True-SOC window the BMS keeps.
    pub soc_min: f64,
    pub soc_max: f64,
    /// Displayed SOC = (SOC − disp_zero) / (disp_full − disp_zero), clamped to [0, 1].
    pub disp_zero: f64,
    pub disp_full: f64,
    pub thermal: BatteryThermal,
}

/// State of the pack.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BatteryState {
    /// True SOC, 0..1.
    pub soc: f64,
    pub temp_c: f64,
    /// Remaining peak-current time, s.
    pub peak_budget_s: f64,
}

/// Power limits at the terminals for the coming step (magnitudes, W).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PowerLimits {
    pub discharge_w: f64,
    pub charge_w: f64,
    /// Discharge for an engine start: as `discharge_w` but for the SOC
    /// window's floor. A pack keeps a reserve below its usable window for
    /// cranking, so an engine whose only starter is on the HV battery can
    /// start at the bottom of the window (it would never start again there).
    pub crank_discharge_w: f64,
}

/// What a step needs from the OCV and resistance maps at the state of the
/// step start: looked up once, shared by the limits and the operating point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BatteryLookup {
    pub ocv_v: f64,
    /// Pack resistance, discharge and charge, Ω.
    pub r_dis_ohm: f64,
    pub r_chg_ohm: f64,
}

/// The electrical operating point for one step.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct BatteryPoint {
    /// Terminal power actually drawn (discharge +), W.
    pub power_w: f64,
    /// Current (discharge +), A.
    pub current_a: f64,
    pub ocv_v: f64,
    pub r_ohm: f64,
    /// Terminal voltage U = U_ocv − i·R.
    pub voltage_v: f64,
    /// i²R, W.
    pub loss_w: f64,
    /// The request exceeded U_ocv²/4R and was limited.
    pub limited: bool,
}

impl Battery {
    /// Builds the pack; precomputes the OCV grid and its integral.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        n_series: f64,
        n_parallel: f64,
        cell_capacity_ah: f64,
        ocv_params: OcvParams,
        r_discharge: Table2,
        r_charge: Table2,
        coulombic_eff: f64,
        limits: CurrentLimits,
        cell_v_min: f64,
        cell_v_max: f64,
        soc_window: (f64, f64),
        display: (f64, f64),
        thermal: BatteryThermal,
    ) -> Battery {
        let capacity_as = cell_capacity_ah * 3600.0 * n_parallel;
        let ocv_pack = Table1::sample(SOC_GRID_MIN, 1.0, OCV_POINTS, |s| ocv_params.cell_ocv_v(s) * n_series)
            .expect("finite OCV grid");
        let xs = ocv_pack.axis().points();
        let ys = ocv_pack.data();
        let mut energy_j = Vec::with_capacity(xs.len());
        let mut acc = 0.0;
        energy_j.push(0.0);
        for i in 1..xs.len() {
            acc += 0.5 * (ys[i] + ys[i - 1]) * (xs[i] - xs[i - 1]) * capacity_as;
            energy_j.push(acc);
        }
        Battery {
            n_series,
            n_parallel,
            capacity_as,
            ocv_params,
            ocv_pack,
            energy_j,
            r_discharge,
            r_charge,
            coulombic_eff,
            limits,
            u_min_v: cell_v_min * n_series,
            u_max_v: cell_v_max * n_series,
            p_dis_cap_w: f64::INFINITY,
            p_chg_cap_w: f64::INFINITY,
            soc_min: soc_window.0,
            soc_max: soc_window.1,
            disp_zero: display.0,
            disp_full: display.1,
            thermal,
        }
    }

    /// Pack open-circuit voltage, V.
    #[inline]
    pub fn ocv_v(&self, soc: f64) -> f64 {
        self.ocv_pack.eval(soc)
    }

    /// Upper bounds of the terminal power limits (discharge, charge), W: the
    /// caps, or the peak current at the highest OCV (discharge) and at the
    /// cell voltage ceiling (charge). [`Battery::power_limits`] never
    /// exceeds them, so a cap set at these values changes nothing.
    pub fn power_limit_bounds(&self) -> (f64, f64) {
        let ocv_max = self.ocv_v(0.0).max(self.ocv_v(1.0));
        (
            self.p_dis_cap_w
                .min(self.limits.discharge_peak_a.max(self.limits.discharge_cont_a) * ocv_max),
            self.p_chg_cap_w
                .min(self.limits.charge_peak_a.max(self.limits.charge_cont_a) * self.u_max_v),
        )
    }

    /// Whether the discharge and charge resistance maps have the same axes
    /// (then [`Battery::lookup`] may locate SOC and temperature once).
    pub fn r_maps_share_axes(&self) -> bool {
        self.r_discharge.same_axes(&self.r_charge)
    }

    /// OCV and both pack resistances at `st`; `shared` from
    /// [`Battery::r_maps_share_axes`]. Same values as [`Battery::ocv_v`] and
    /// [`Battery::r_pack_ohm`].
    #[inline]
    pub fn lookup(&self, st: &BatteryState, shared: bool) -> BatteryLookup {
        let (r_d, r_c) = if shared {
            let ls = self.r_discharge.x_axis().locate(st.soc);
            let lt = self.r_discharge.y_axis().locate(st.temp_c);
            (self.r_discharge.at(ls, lt), self.r_charge.at(ls, lt))
        } else {
            (
                self.r_discharge.eval(st.soc, st.temp_c),
                self.r_charge.eval(st.soc, st.temp_c),
            )
        };
        BatteryLookup {
            ocv_v: self.ocv_v(st.soc),
            r_dis_ohm: r_d * self.n_series / self.n_parallel,
            r_chg_ohm: r_c * self.n_series / self.n_parallel,
        }
    }

    /// Pack resistance, Ω.
    #[inline]
    pub fn r_pack_ohm(&self, soc: f64, temp_c: f64, discharge: bool) -> f64 {
        let cell = if discharge {
            self.r_discharge.eval(soc, temp_c)
        } else {
            self.r_charge.eval(soc, temp_c)
        };
        cell * self.n_series / self.n_parallel
    }

    /// Chemical energy content relative to SOC_GRID_MIN: Q·∫OCV dSOC, J
    /// (exact integral of the interpolated OCV curve).
    pub fn chemical_energy_j(&self, soc: f64) -> f64 {
        let ax = self.ocv_pack.axis();
        let s = soc.clamp(ax.first(), ax.last());
        let (i, t) = ax.locate(s);
        let p = ax.points();
        let y = self.ocv_pack.data();
        let h = p[i + 1] - p[i];
        let x = t * h;
        let slope = (y[i + 1] - y[i]) / h;
        self.energy_j[i] + self.capacity_as * (y[i] * x + 0.5 * slope * x * x)
    }

    /// Displayed SOC (what the vehicle shows and the HCU reads), 0..1.
    #[inline]
    pub fn displayed_soc(&self, soc: f64) -> f64 {
        ((soc - self.disp_zero) / (self.disp_full - self.disp_zero)).clamp(0.0, 1.0)
    }

    /// True SOC that displays as `disp` (inverse of [`Battery::displayed_soc`]).
    pub fn true_soc_from_displayed(&self, disp: f64) -> f64 {
        self.disp_zero + disp * (self.disp_full - self.disp_zero)
    }

    /// Usable power at the terminals for a step of length `dt_s`.
    pub fn power_limits(&self, st: &BatteryState, dt_s: f64) -> PowerLimits {
        self.power_limits_at(st, &self.lookup(st, false), dt_s)
    }

    /// [`Battery::power_limits`] with the maps already looked up at `st`.
    #[inline]
    pub fn power_limits_at(&self, st: &BatteryState, lk: &BatteryLookup, dt_s: f64) -> PowerLimits {
        let ocv = lk.ocv_v;
        let lim = &self.limits;
        let peak_ok = st.peak_budget_s > 0.0;
        // Discharge.
        let r_d = lk.r_dis_ohm;
        let i_cur = if peak_ok {
            lim.discharge_peak_a
        } else {
            lim.discharge_cont_a
        };
        let i_soc = ((st.soc - self.soc_min) * self.capacity_as / dt_s).max(0.0);
        let i_volt = ((ocv - self.u_min_v) / r_d).max(0.0);
        // P(i) = (OCV − iR)·i peaks at OCV/2R; more current gives less power.
        let i_crank = i_cur.min(i_volt).min(ocv / (2.0 * r_d));
        let i_d = i_crank.min(i_soc);
        let p_of = |i: f64| ((ocv - i * r_d) * i).max(0.0).min(self.p_dis_cap_w);
        let p_d = p_of(i_d);
        // Charge.
        let r_c = lk.r_chg_ohm;
        let i_cur = if peak_ok { lim.charge_peak_a } else { lim.charge_cont_a };
        let i_soc = ((self.soc_max - st.soc) * self.capacity_as / (self.coulombic_eff * dt_s)).max(0.0);
        let i_volt = ((self.u_max_v - ocv) / r_c).max(0.0);
        let i_c = i_cur.min(i_soc).min(i_volt);
        let p_c = ((ocv + i_c * r_c) * i_c).max(0.0).min(self.p_chg_cap_w);
        PowerLimits {
            discharge_w: p_d,
            charge_w: p_c,
            crank_discharge_w: p_of(i_crank),
        }
    }

    /// Operating point for a terminal power request (discharge +). A request
    /// beyond U_ocv²/4R cannot be drawn from the circuit: it is limited to
    /// that maximum (flagged), never NaN.
    #[inline]
    pub fn solve(&self, st: &BatteryState, power_w: f64) -> BatteryPoint {
        self.solve_at(&self.lookup(st, false), power_w)
    }

    /// [`Battery::solve`] with the maps already looked up at the state.
    #[inline]
    pub fn solve_at(&self, lk: &BatteryLookup, power_w: f64) -> BatteryPoint {
        let ocv = lk.ocv_v;
        let r = if power_w >= 0.0 { lk.r_dis_ohm } else { lk.r_chg_ohm };
        let p_max = ocv * ocv / (4.0 * r);
        let (p, limited) = if power_w > p_max {
            (p_max, true)
        } else if power_w.is_nan() {
            (0.0, true)
        } else {
            (power_w, false)
        };
        let disc = (ocv * ocv - 4.0 * p * r).max(0.0);
        // 2P / (U + √…) is the quadratic's root without cancellation at small P.
        let den = ocv + disc.sqrt();
        let i = if den > 0.0 { 2.0 * p / den } else { 0.0 };
        let u = ocv - i * r;
        BatteryPoint {
            power_w: u * i,
            current_a: i,
            ocv_v: ocv,
            r_ohm: r,
            voltage_v: u,
            loss_w: i * i * r,
            limited,
        }
    }

    /// Advance SOC (coulomb counting), temperature and the peak budget.
    pub fn advance(&self, st: &mut BatteryState, pt: &BatteryPoint, ambient_c: f64, dt_s: f64) {
        let i = pt.current_a;
        let di = if i >= 0.0 { i } else { i * self.coulombic_eff };
        st.soc = (st.soc - di * dt_s / self.capacity_as).clamp(0.0, 1.0);
        // Peak budget: drains while above the continuous current, refills below it.
        let lim = &self.limits;
        let (cont, peak) = if i >= 0.0 {
            (lim.discharge_cont_a, lim.discharge_peak_a)
        } else {
            (lim.charge_cont_a, lim.charge_peak_a)
        };
        let a = i.abs();
        if a > cont && peak > cont {
            let use_rate = ((a - cont) / (peak - cont)).min(1.0);
            st.peak_budget_s = (st.peak_budget_s - use_rate * dt_s).max(0.0);
        } else if lim.recovery_time_s > 0.0 {
            st.peak_budget_s = (st.peak_budget_s + dt_s * lim.peak_time_s / lim.recovery_time_s).min(lim.peak_time_s);
        } else {
            st.peak_budget_s = lim.peak_time_s;
        }
        // Thermal: implicit Euler of C dT/dt = q − h (T − T_ref).
        let th = &self.thermal;
        let t_ref = th.coolant_temp_c.unwrap_or(ambient_c);
        if th.heat_capacity_j_per_k > 0.0 {
            let k = dt_s / th.heat_capacity_j_per_k;
            st.temp_c = (st.temp_c + k * (pt.loss_w + th.h_w_per_k * t_ref)) / (1.0 + k * th.h_w_per_k);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pack() -> Battery {
        // NMC-like cell, 100s1p, 37 Ah, 1 mΩ discharge / 1.1 mΩ charge.
        Battery::new(
            100.0,
            1.0,
            37.0,
            OcvParams {
                a: 3.45,
                b: -0.08,
                c: 0.55,
                d: 0.1,
                m: 0.6,
                n: 20.0,
            },
            Table2::constant(1.0e-3),
            Table2::constant(1.1e-3),
            0.98,
            CurrentLimits {
                discharge_peak_a: 280.0,
                discharge_cont_a: 150.0,
                charge_peak_a: 200.0,
                charge_cont_a: 100.0,
                peak_time_s: 10.0,
                recovery_time_s: 60.0,
            },
            2.8,
            4.2,
            (0.05, 0.95),
            (0.1, 0.9),
            BatteryThermal {
                heat_capacity_j_per_k: 1.0e5,
                h_w_per_k: 50.0,
                coolant_temp_c: None,
            },
        )
    }

    fn state(soc: f64) -> BatteryState {
        BatteryState {
            soc,
            temp_c: 25.0,
            peak_budget_s: 10.0,
        }
    }

    #[test]
    fn ocv_follows_the_equation() {
        let b = pack();
        for s in [0.05, 0.2, 0.5, 0.8, 0.99] {
            let exact = b.ocv_params.cell_ocv_v(s) * 100.0;
            assert!((b.ocv_v(s) - exact).abs() < 1e-3, "soc {s}");
        }
        assert!(b.ocv_v(0.9) > b.ocv_v(0.2));
    }

    #[test]
    fn zero_power_gives_zero_current_and_ocv() {
        let b = pack();
        let p = b.solve(&state(0.5), 0.0);
        assert_eq!(p.current_a, 0.0);
        assert_eq!(p.voltage_v, b.ocv_v(0.5));
        assert_eq!(p.loss_w, 0.0);
    }

    #[test]
    fn current_voltage_and_loss_are_consistent() {
        let b = pack();
        for pw in [-60e3, -1e3, 500.0, 30e3, 90e3] {
            let p = b.solve(&state(0.6), pw);
            assert!((p.voltage_v - (p.ocv_v - p.current_a * p.r_ohm)).abs() < 1e-9);
            assert!((p.loss_w - p.current_a * p.current_a * p.r_ohm).abs() < 1e-9);
            assert!((p.power_w - pw).abs() < 1e-6 * pw.abs().max(1.0), "{pw}");
            assert_eq!(p.current_a > 0.0, pw > 0.0);
        }
    }

    #[test]
    fn infeasible_power_clamps_to_ocv2_over_4r() {
        let b = pack();
        let st = state(0.5);
        let p = b.solve(&st, 1e9);
        let ocv = b.ocv_v(0.5);
        let r = b.r_pack_ohm(0.5, 25.0, true);
        assert!(p.limited);
        assert!((p.power_w - ocv * ocv / (4.0 * r)).abs() < 1e-6 * p.power_w);
        assert!((p.voltage_v - ocv / 2.0).abs() < 1e-6);
        assert!(p.current_a.is_finite());
        let n = b.solve(&st, f64::NAN);
        assert!(n.current_a.is_finite() && n.limited);
    }

    #[test]
    fn power_limits_follow_current_limits() {
        let b = pack();
        let st = state(0.5);
        let lim = b.power_limits(&st, 0.1);
        let ocv = b.ocv_v(0.5);
        let r = b.r_pack_ohm(0.5, 25.0, true);
        assert!((lim.discharge_w - (ocv - 280.0 * r) * 280.0).abs() < 1e-6);
        let rc = b.r_pack_ohm(0.5, 25.0, false);
        assert!((lim.charge_w - (ocv + 200.0 * rc) * 200.0).abs() < 1e-6);
        // No budget left → continuous.
        let st2 = BatteryState {
            peak_budget_s: 0.0,
            ..st
        };
        let lim2 = b.power_limits(&st2, 0.1);
        assert!((lim2.discharge_w - (ocv - 150.0 * r) * 150.0).abs() < 1e-6);
    }

    #[test]
    fn soc_window_bounds_the_step() {
        let b = pack();
        let dt = 1.0;
        let mut st = state(0.0501);
        let lim = b.power_limits(&st, dt);
        let p = b.solve(&st, lim.discharge_w);
        b.advance(&mut st, &p, 25.0, dt);
        assert!(st.soc >= 0.05 - 1e-12, "{}", st.soc);
        let mut st = state(0.9499);
        let lim = b.power_limits(&st, dt);
        let p = b.solve(&st, -lim.charge_w);
        b.advance(&mut st, &p, 25.0, dt);
        assert!(st.soc <= 0.95 + 1e-12, "{}", st.soc);
    }

    #[test]
    fn coulomb_counting_with_coulombic_efficiency() {
        let b = pack();
        let mut st = state(0.5);
        let p = b.solve(&st, -10e3);
        b.advance(&mut st, &p, 25.0, 10.0);
        let expect = 0.5 - p.current_a * 0.98 * 10.0 / (37.0 * 3600.0);
        assert!((st.soc - expect).abs() < 1e-12);
    }

    #[test]
    fn chemical_energy_integrates_ocv() {
        let b = pack();
        let e = b.chemical_energy_j(0.6) - b.chemical_energy_j(0.4);
        // Midpoint-rule estimate over a fine grid.
        let n = 10_000;
        let mut acc = 0.0;
        for k in 0..n {
            let s = 0.4 + 0.2 * (k as f64 + 0.5) / n as f64;
            acc += b.ocv_v(s) * 0.2 / n as f64;
        }
        assert!((e / (acc * b.capacity_as) - 1.0).abs() < 1e-6);
        // Roughly 13 kWh over the whole window for a 37 Ah, 365 V pack.
        let total = (b.chemical_energy_j(1.0) - b.chemical_energy_j(0.0)) / 3.6e6;
        assert!(total > 11.0 && total < 15.5, "{total}");
    }

    #[test]
    fn one_lookup_serves_limits_and_operating_point() {
        let mut b = pack();
        // Resistance over SOC × temperature, charge map on the same axes.
        let r = |k: f64| {
            Table2::new(
                vec![0.0, 0.1, 0.5, 1.0],
                vec![-10.0, 25.0, 40.0],
                (0..12).map(|i| k * (1.0 + 0.1 * (i % 5) as f64) * 1e-3).collect(),
            )
            .unwrap()
        };
        b.r_discharge = r(1.0);
        b.r_charge = r(1.1);
        assert!(b.r_maps_share_axes());
        for (soc, t) in [(0.05, -20.0), (0.1, 0.0), (0.37, 25.0), (0.99, 33.0)] {
            let st = BatteryState {
                soc,
                temp_c: t,
                peak_budget_s: 5.0,
            };
            let lk = b.lookup(&st, true);
            assert_eq!(lk, b.lookup(&st, false));
            assert_eq!(lk.ocv_v, b.ocv_v(soc));
            assert_eq!(lk.r_dis_ohm, b.r_pack_ohm(soc, t, true));
            assert_eq!(lk.r_chg_ohm, b.r_pack_ohm(soc, t, false));
            assert_eq!(b.power_limits_at(&st, &lk, 0.1), b.power_limits(&st, 0.1));
            for p in [-3e4, 0.0, 2e4, 1e9] {
                assert_eq!(b.solve_at(&lk, p), b.solve(&st, p));
            }
        }
    }

    #[test]
    fn displayed_soc_maps_the_window() {
        let b = pack();
        assert_eq!(b.displayed_soc(0.1), 0.0);
        assert_eq!(b.displayed_soc(0.9), 1.0);
        assert!((b.displayed_soc(0.5) - 0.5).abs() < 1e-12);
        assert!((b.true_soc_from_displayed(0.25) - 0.3).abs() < 1e-12);
    }

    #[test]
    fn peak_budget_drains_and_recovers() {
        let b = pack();
        let mut st = state(0.5);
        let p = b.solve(&st, 90e3); // ~260 A
        for _ in 0..200 {
            b.advance(&mut st, &p, 25.0, 0.1);
            st.soc = 0.5;
        }
        assert_eq!(st.peak_budget_s, 0.0);
        let p0 = b.solve(&st, 0.0);
        b.advance(&mut st, &p0, 25.0, 6.0);
        assert!((st.peak_budget_s - 1.0).abs() < 1e-9);
    }
}
