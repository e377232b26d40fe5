//! The run summary (`emsc run --format json` prints it as one object).

use super::audit::EnergyAudit;
use serde::Serialize;
use std::collections::BTreeMap;

#[derive(Clone, Debug, PartialEq, Serialize, schemars::JsonSchema)]
pub struct ModeEnergy {
    /// Net battery energy at the terminals (discharge +), kWh.
    pub battery_kwh: f64,
    /// Fuel chemical energy, kWh.
    pub fuel_kwh: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize, schemars::JsonSchema)]
pub struct PhaseSummary {
    pub name: String,
    pub distance_km: f64,
    pub fuel_g: f64,
    pub co2_g_per_km: f64,
    /// Net battery energy at the terminals (discharge +), kWh.
    pub battery_energy_kwh: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize, schemars::JsonSchema)]
pub struct Summary {
    pub vehicle: String,
    pub cycle: String,
    pub dt_s: f64,
    pub duration_s: f64,
    pub distance_km: f64,
    pub target_distance_km: f64,
    pub max_speed_error_kmh: f64,
    pub fuel_g: f64,
    pub fuel_l_per_100km: f64,
    pub co2_g_per_km: f64,
    /// Net battery energy at the terminals per distance (discharge +), kWh/100 km.
    pub elec_kwh_per_100km: f64,
    /// Displayed SOC (what the HCU reads), %.
    pub soc_start_pct: f64,
    pub soc_end_pct: f64,
    /// True SOC, %.
    pub soc_true_start_pct: f64,
    pub soc_true_end_pct: f64,
    pub engine_starts: u32,
    /// Steps in which a component limit (traction, battery power) cut the requests.
    pub limited_steps: u32,
    /// Share of the steps whose driver request flipped between traction and
    /// braking right after a flip (the checks' oscillation test; not in the JSON).
    #[serde(skip)]
    #[schemars(skip)]
    pub request_alternation_share: f64,
    /// Mode name → share of the time.
    pub time_share: BTreeMap<String, f64>,
    pub energy_by_mode: BTreeMap<String, ModeEnergy>,
    pub phases: Vec<PhaseSummary>,
    pub energy_audit: EnergyAudit,
}

impl Summary {
    /// A readable table.
    pub fn to_text(&self) -> String {
        use std::fmt::Write;
        let mut s = String::new();
        let _ = writeln!(
            s,
            "vehicle  {}    cycle  {}    dt {} s",
            self.vehicle, self.cycle, self.dt_s
        );
        let row = |s: &mut String, k: &str, v: String| {
            let _ = writeln!(s, "  {k:<28} {v:>14}");
        };
        row(&mut s, "duration", format!("{:.1} s", self.duration_s));
        row(&mut s, "distance", format!("{:.3} km", self.distance_km));
        row(&mut s, "target distance", format!("{:.3} km", self.target_distance_km));
        row(
            &mut s,
            "max speed error",
            format!("{:.2} km/h", self.max_speed_error_kmh),
        );
        row(&mut s, "fuel", format!("{:.1} g", self.fuel_g));
        row(&mut s, "fuel", format!("{:.2} l/100km", self.fuel_l_per_100km));
        row(&mut s, "CO2", format!("{:.1} g/km", self.co2_g_per_km));
        row(
            &mut s,
            "electric energy",
            format!("{:.2} kWh/100km", self.elec_kwh_per_100km),
        );
        // A car without traction battery has no SOC to show (all its SOC figures are 0).
        let no_battery = self.soc_start_pct == 0.0 && self.soc_end_pct == 0.0 && self.soc_true_start_pct == 0.0;
        row(
            &mut s,
            "SOC start → end",
            if no_battery {
                "— (no traction battery)".to_string()
            } else {
                format!("{:.1} → {:.1} %", self.soc_start_pct, self.soc_end_pct)
            },
        );
        row(&mut s, "engine starts", format!("{}", self.engine_starts));
        let _ = writeln!(s, "  time share by mode:");
        for (m, x) in &self.time_share {
            if *x > 0.0 {
                let e = &self.energy_by_mode[m];
                let _ = writeln!(
                    s,
                    "    {m:<14} {:>6.1} %   battery {:>8.3} kWh   fuel {:>8.3} kWh",
                    x * 100.0,
                    e.battery_kwh,
                    e.fuel_kwh
                );
            }
        }
        let _ = writeln!(s, "  phases:");
        for p in &self.phases {
            let _ = writeln!(
                s,
                "    {:<12} {:>7.3} km  fuel {:>7.1} g  CO2 {:>6.1} g/km  battery {:>7.3} kWh",
                p.name, p.distance_km, p.fuel_g, p.co2_g_per_km, p.battery_energy_kwh
            );
        }
        let a = &self.energy_audit;
        let l = &a.losses;
        let _ = writeln!(s, "  energy audit (kJ):");
        let mut rows = vec![
            ("fuel (chemical)", a.fuel_chemical_kj),
            ("battery chemical change", a.battery_chemical_change_kj),
            ("12 V battery change", a.battery_12v_change_kj),
            ("wheel traction", a.wheel_traction_kj),
            ("wheel regen", a.wheel_regen_kj),
            ("aerodynamic", a.aero_kj),
            ("rolling", a.rolling_kj),
            ("grade", a.grade_kj),
            ("kinetic change", a.kinetic_change_kj),
            ("friction braking", a.friction_braking_kj),
            ("loss engine", l.engine_kj),
            ("loss P0 motor+inverter", l.p0_motor_inverter_kj),
            ("loss P2 motor+inverter", l.p2_motor_inverter_kj),
            ("loss battery i²R", l.battery_i2r_kj),
            ("loss battery coulombic", l.battery_coulombic_kj),
            ("loss transmission", l.transmission_kj),
            ("loss clutch slip", l.clutch_slip_kj),
            ("loss torque converter", l.torque_converter_kj),
            ("loss DC/DC", l.dcdc_kj),
            ("loss alternator", l.alternator_kj),
            ("aux (12 V)", l.aux_kj),
            ("starter / cranking", l.starter_kj),
        ];
        // The P3 and P4 lines (a vehicle with those machines) after the P2's.
        let after_p2 = rows
            .iter()
            .position(|r| r.0 == "loss P2 motor+inverter")
            .map_or(rows.len(), |i| i + 1);
        if let Some(v) = l.p4_motor_inverter_kj {
            rows.insert(after_p2, ("loss P4 motor+inverter", v));
        }
        if let Some(v) = l.p3_motor_inverter_kj {
            rows.insert(after_p2, ("loss P3 motor+inverter", v));
        }
        for (k, v) in rows {
            let _ = writeln!(s, "    {k:<26} {v:>12.1}");
        }
        let _ = writeln!(s, "    {:<26} {:>12.2e}", "residual (relative)", a.residual_rel);
        s
    }
}
