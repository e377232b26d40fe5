//! Energy audit: every flow integrated on its own, then the balance
//!
//!   fuel − ΔE_battery − ΔE_12V = aero + rolling + grade + ΔE_kinetic
//!                                 + friction braking + Σ losses + aux
//!
//! must close. ΔE_battery comes from the SOC change (Q·∫OCV dSOC), not from
//! the current; road-load and braking work from the forces and the distance;
//! the losses from each component's own input and output; ΔE_kinetic from the
//! speeds. No term is the remainder of the others.

use serde::Serialize;

/// Running integrals, J.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Flows {
    pub fuel_j: f64,
    pub aero_j: f64,
    pub roll_j: f64,
    pub grade_j: f64,
    pub brake_j: f64,
    pub wheel_traction_j: f64,
    pub wheel_regen_j: f64,
    pub engine_loss_j: f64,
    pub p0_loss_j: f64,
    pub p2_loss_j: f64,
    pub p3_loss_j: f64,
    pub p4_loss_j: f64,
    pub battery_loss_j: f64,
    pub coulombic_loss_j: f64,
    pub transmission_loss_j: f64,
    pub clutch_loss_j: f64,
    pub converter_loss_j: f64,
    pub dcdc_loss_j: f64,
    pub alternator_loss_j: f64,
    pub aux_j: f64,
    pub starter_j: f64,
    /// ∫U·i dt (net, discharge +).
    pub battery_terminal_j: f64,
    /// Gross chemical discharge / charge ∫OCV·i dt, for the denominator.
    pub battery_chem_out_j: f64,
    pub battery_chem_in_j: f64,
    /// Gross energy taken from the 12 V battery.
    pub b12_out_j: f64,
}

/// Losses per component, kJ.
#[derive(Clone, Debug, PartialEq, Serialize, schemars::JsonSchema)]
pub struct Losses {
    pub engine_kj: f64,
    pub p0_motor_inverter_kj: f64,
    pub p2_motor_inverter_kj: f64,
    /// The P3 machine and inverter; absent without one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub p3_motor_inverter_kj: Option<f64>,
    /// The P4 e-axle's machine and inverter; absent without one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub p4_motor_inverter_kj: Option<f64>,
    pub battery_i2r_kj: f64,
    pub battery_coulombic_kj: f64,
    pub transmission_kj: f64,
    pub clutch_slip_kj: f64,
    pub torque_converter_kj: f64,
    pub dcdc_kj: f64,
    pub alternator_kj: f64,
    pub aux_kj: f64,
    pub starter_kj: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize, schemars::JsonSchema)]
pub struct EnergyAudit {
    pub fuel_chemical_kj: f64,
    /// Change of the traction battery's chemical energy (negative = discharged).
    pub battery_chemical_change_kj: f64,
    /// Change of the 12 V battery's energy (negative = discharged).
    pub battery_12v_change_kj: f64,
    pub wheel_traction_kj: f64,
    pub wheel_regen_kj: f64,
    pub aero_kj: f64,
    pub rolling_kj: f64,
    pub grade_kj: f64,
    pub kinetic_change_kj: f64,
    pub friction_braking_kj: f64,
    pub losses: Losses,
    pub sources_kj: f64,
    pub sinks_kj: f64,
    pub residual_kj: f64,
    /// |residual| / (sum of positive energy flows: fuel, gross battery and 12 V
    /// discharge, kinetic and potential energy released).
    pub residual_rel: f64,
}

impl EnergyAudit {
    /// `geared`: the vehicle has a P3 machine, a P4 e-axle (their losses are reported).
    pub fn from_flows(f: &Flows, d_batt_chem_j: f64, d_b12_j: f64, d_kinetic_j: f64, geared: [bool; 2]) -> EnergyAudit {
        let [p3, p4] = geared;
        let kj = 1e-3;
        let losses_j = f.engine_loss_j
            + f.p0_loss_j
            + f.p2_loss_j
            + f.p3_loss_j
            + f.p4_loss_j
            + f.battery_loss_j
            + f.coulombic_loss_j
            + f.transmission_loss_j
            + f.clutch_loss_j
            + f.converter_loss_j
            + f.dcdc_loss_j
            + f.alternator_loss_j
            + f.starter_j;
        let sources = f.fuel_j - d_batt_chem_j - d_b12_j;
        let sinks = f.aero_j + f.roll_j + f.grade_j + d_kinetic_j + f.brake_j + losses_j + f.aux_j;
        let residual = sources - sinks;
        let positive = f.fuel_j + f.battery_chem_out_j + f.b12_out_j + (-f.grade_j).max(0.0) + (-d_kinetic_j).max(0.0);
        EnergyAudit {
            fuel_chemical_kj: f.fuel_j * kj,
            battery_chemical_change_kj: d_batt_chem_j * kj,
            battery_12v_change_kj: d_b12_j * kj,
            wheel_traction_kj: f.wheel_traction_j * kj,
            wheel_regen_kj: f.wheel_regen_j * kj,
            aero_kj: f.aero_j * kj,
            rolling_kj: f.roll_j * kj,
            grade_kj: f.grade_j * kj,
            kinetic_change_kj: d_kinetic_j * kj,
            friction_braking_kj: f.brake_j * kj,
            losses: Losses {
                engine_kj: f.engine_loss_j * kj,
                p0_motor_inverter_kj: f.p0_loss_j * kj,
                p2_motor_inverter_kj: f.p2_loss_j * kj,
                p3_motor_inverter_kj: p3.then_some(f.p3_loss_j * kj),
                p4_motor_inverter_kj: p4.then_some(f.p4_loss_j * kj),
                battery_i2r_kj: f.battery_loss_j * kj,
                battery_coulombic_kj: f.coulombic_loss_j * kj,
                transmission_kj: f.transmission_loss_j * kj,
                clutch_slip_kj: f.clutch_loss_j * kj,
                torque_converter_kj: f.converter_loss_j * kj,
                dcdc_kj: f.dcdc_loss_j * kj,
                alternator_kj: f.alternator_loss_j * kj,
                aux_kj: f.aux_j * kj,
                starter_kj: f.starter_j * kj,
            },
            sources_kj: sources * kj,
            sinks_kj: sinks * kj,
            residual_kj: residual * kj,
            residual_rel: if positive > 0.0 { residual.abs() / positive } else { 0.0 },
        }
    }
}
