//! Physical plausibility of a vehicle file's figures: a value outside the
//! hard range of its field is an error (no road vehicle has it, and the
//! model would run and print a normal-looking but meaningless summary);
//! a value outside the usual range is a warning (possible, but check the
//! unit). The table is docs/vehicle.md's "Plausible ranges" (checked by
//! `tests/it/docs.rs`).

use super::spec::VehicleSpec;
use super::validate::Issue;

/// One field's ranges.
pub struct Bound {
    /// Field path as written in docs (`[i]` for every element of a list).
    pub field: &'static str,
    pub unit: &'static str,
    pub hard: (f64, f64),
    pub usual: (f64, f64),
    /// The values of the field in a vehicle, with their exact paths.
    values: fn(&VehicleSpec) -> Vec<(String, f64)>,
}

fn one(path: &str, x: f64) -> Vec<(String, f64)> {
    vec![(path.to_string(), x)]
}

fn opt(path: &str, x: Option<f64>) -> Vec<(String, f64)> {
    x.map(|x| one(path, x)).unwrap_or_default()
}

fn road(v: &VehicleSpec, f: fn(&super::spec::RoadLoad) -> f64, name: &str) -> Vec<(String, f64)> {
    vec![
        (format!("road_load.nedc.{name}"), f(&v.road_load.nedc)),
        (format!("road_load.wltp.{name}"), f(&v.road_load.wltp)),
    ]
}

/// The plausibility table.
pub const BOUNDS: &[Bound] = &[
    Bound {
        field: "body.curb_mass_kg",
        unit: "kg",
        hard: (100.0, 40_000.0),
        usual: (500.0, 3_500.0),
        values: |v| one("body.curb_mass_kg", v.body.curb_mass_kg),
    },
    Bound {
        field: "road_load.*.test_mass_kg",
        unit: "kg",
        hard: (100.0, 45_000.0),
        usual: (600.0, 4_000.0),
        values: |v| road(v, |r| r.test_mass_kg, "test_mass_kg"),
    },
    Bound {
        field: "road_load.*.f0_n",
        unit: "N",
        hard: (0.0, 5_000.0),
        usual: (40.0, 400.0),
        values: |v| road(v, |r| r.f0_n, "f0_n"),
    },
    Bound {
        field: "road_load.*.f1_n_per_kmh",
        unit: "N/(km/h)",
        hard: (-10.0, 20.0),
        usual: (-1.0, 3.0),
        values: |v| road(v, |r| r.f1_n_per_kmh, "f1_n_per_kmh"),
    },
    Bound {
        field: "road_load.*.f2_n_per_kmh2",
        unit: "N/(km/h)²",
        hard: (0.0, 1.0),
        usual: (0.01, 0.1),
        values: |v| road(v, |r| r.f2_n_per_kmh2, "f2_n_per_kmh2"),
    },
    Bound {
        field: "engine.displacement_l",
        unit: "l",
        hard: (0.05, 30.0),
        usual: (0.6, 7.0),
        values: |v| opt("engine.displacement_l", v.engine.as_ref().map(|e| e.displacement_l)),
    },
    Bound {
        field: "engine.idle_speed_rpm",
        unit: "rpm",
        hard: (200.0, 3_000.0),
        usual: (500.0, 1_300.0),
        values: |v| opt("engine.idle_speed_rpm", v.engine.as_ref().map(|e| e.idle_speed_rpm)),
    },
    Bound {
        field: "engine.max_speed_rpm",
        unit: "rpm",
        hard: (1_000.0, 20_000.0),
        usual: (3_500.0, 9_000.0),
        values: |v| opt("engine.max_speed_rpm", v.engine.as_ref().map(|e| e.max_speed_rpm)),
    },
    Bound {
        field: "p0.belt_ratio",
        unit: "1",
        hard: (0.2, 10.0),
        // 1:1 for a generator on the crankshaft (a series genset).
        usual: (0.9, 4.0),
        values: |v| opt("p0.belt_ratio", v.p0.as_ref().map(|p| p.belt_ratio)),
    },
    Bound {
        field: "p0.machine.max_speed_rpm, p2.max_speed_rpm, p3.machine.max_speed_rpm, p4.machine.max_speed_rpm",
        unit: "rpm",
        hard: (500.0, 50_000.0),
        usual: (3_000.0, 25_000.0),
        values: |v| {
            let mut out = opt(
                "p0.machine.max_speed_rpm",
                v.p0.as_ref().map(|p| p.machine.max_speed_rpm),
            );
            out.extend(opt("p2.max_speed_rpm", v.p2.as_ref().map(|m| m.max_speed_rpm)));
            out.extend(opt(
                "p3.machine.max_speed_rpm",
                v.p3.as_ref().map(|p| p.machine.max_speed_rpm),
            ));
            out.extend(opt(
                "p4.machine.max_speed_rpm",
                v.p4.as_ref().map(|p| p.machine.max_speed_rpm),
            ));
            out
        },
    },
    Bound {
        // Onto the gearbox output shaft; the final drive follows.
        field: "p3.ratio",
        unit: "1",
        hard: (0.3, 10.0),
        usual: (1.0, 5.0),
        values: |v| opt("p3.ratio", v.p3.as_ref().map(|p| p.ratio)),
    },
    Bound {
        field: "p4.ratio",
        unit: "1",
        hard: (1.0, 30.0),
        usual: (5.0, 14.0),
        values: |v| opt("p4.ratio", v.p4.as_ref().map(|p| p.ratio)),
    },
    Bound {
        field: "transmission.gear_ratios[i]",
        unit: "1",
        hard: (0.1, 30.0),
        usual: (0.4, 12.0),
        values: |v| {
            (v.transmission.gear_ratios.iter().enumerate())
                .map(|(i, r)| (format!("transmission.gear_ratios[{i}]"), *r))
                .collect()
        },
    },
    Bound {
        field: "transmission.final_drive_ratio",
        unit: "1",
        hard: (0.2, 30.0),
        usual: (1.0, 12.0),
        values: |v| one("transmission.final_drive_ratio", v.transmission.final_drive_ratio),
    },
    Bound {
        field: "battery.cells_series",
        unit: "1",
        hard: (1.0, 2_000.0),
        usual: (1.0, 300.0),
        values: |v| {
            opt(
                "battery.cells_series",
                v.battery.as_ref().map(|b| f64::from(b.cells_series)),
            )
        },
    },
    Bound {
        field: "battery.cells_parallel",
        unit: "1",
        hard: (1.0, 2_000.0),
        usual: (1.0, 100.0),
        values: |v| {
            opt(
                "battery.cells_parallel",
                v.battery.as_ref().map(|b| f64::from(b.cells_parallel)),
            )
        },
    },
    Bound {
        field: "battery.cell_capacity_ah",
        unit: "Ah",
        hard: (0.01, 2_000.0),
        usual: (0.1, 300.0),
        values: |v| {
            opt(
                "battery.cell_capacity_ah",
                v.battery.as_ref().map(|b| b.cell_capacity_ah),
            )
        },
    },
    Bound {
        field: "battery.cell_voltage_min_v, battery.cell_voltage_max_v",
        unit: "V",
        hard: (0.5, 5.0),
        usual: (1.0, 4.5),
        values: |v| match &v.battery {
            Some(b) => vec![
                ("battery.cell_voltage_min_v".into(), b.cell_voltage_min_v),
                ("battery.cell_voltage_max_v".into(), b.cell_voltage_max_v),
            ],
            None => Vec::new(),
        },
    },
    Bound {
        field: "battery.r_discharge.r_cell_ohm[i][j], battery.r_charge.r_cell_ohm[i][j]",
        unit: "Ω",
        hard: (1e-5, 10.0),
        usual: (1e-4, 0.5),
        values: |v| {
            let mut out = Vec::new();
            if let Some(b) = &v.battery {
                for (n, m) in [("r_discharge", &b.r_discharge), ("r_charge", &b.r_charge)] {
                    for (i, row) in m.r_cell_ohm.iter().enumerate() {
                        for (j, r) in row.iter().enumerate() {
                            out.push((format!("battery.{n}.r_cell_ohm[{i}][{j}]"), *r));
                        }
                    }
                }
            }
            out
        },
    },
    Bound {
        field: "electrical.aux_load_w",
        unit: "W",
        hard: (0.0, 20_000.0),
        usual: (0.0, 3_000.0),
        values: |v| one("electrical.aux_load_w", v.electrical.aux_load_w),
    },
    Bound {
        field: "brakes.max_decel_mps2",
        unit: "m/s²",
        hard: (1.0, 20.0),
        usual: (4.0, 12.0),
        values: |v| one("brakes.max_decel_mps2", v.brakes.max_decel_mps2),
    },
];

/// Values outside their hard range (errors), and outside their usual range (warnings).
pub fn check(v: &VehicleSpec) -> (Vec<Issue>, Vec<Issue>) {
    let (mut errors, mut warnings) = (Vec::new(), Vec::new());
    for b in BOUNDS {
        for (path, x) in (b.values)(v) {
            let unit = if b.unit == "1" {
                String::new()
            } else {
                format!(" {}", b.unit)
            };
            // NaN and infinities fail the other checks with their own message.
            if !x.is_finite() {
                continue;
            }
            if !(b.hard.0..=b.hard.1).contains(&x) {
                errors.push(Issue {
                    path,
                    message: format!(
                        "{x}{unit} is outside what a road vehicle has ({} ..= {}{unit})",
                        b.hard.0, b.hard.1
                    ),
                });
            } else if !(b.usual.0..=b.usual.1).contains(&x) {
                warnings.push(Issue {
                    path,
                    message: format!(
                        "{x}{unit} is unusual (most cars: {} ..= {}{unit}); check the unit",
                        b.usual.0, b.usual.1
                    ),
                });
            }
        }
    }
    (errors, warnings)
}

/// The table as markdown, for docs/vehicle.md.
pub fn markdown() -> String {
    let mut s = String::from("| field | unit | error outside | warning outside |\n|---|---|---|---|\n");
    for b in BOUNDS {
        s += &format!(
            "| `{}` | {} | {} ..= {} | {} ..= {} |\n",
            b.field, b.unit, b.hard.0, b.hard.1, b.usual.0, b.usual.1
        );
    }
    s
}
