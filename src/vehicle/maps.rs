//! The generated map blocks of a vehicle file: the rated figures of its
//! `generate` section → the tables between `// BEGIN GENERATED <block>` and
//! `// END GENERATED <block>` (docs/vehicle.md, "Generated maps").
//!
//! The file is read leniently here: a new vehicle has empty marked blocks,
//! so its maps are missing until this fills them, and the full schema would
//! refuse it.

// The error carries the source text for rendering; it is returned once per call.
#![allow(clippy::result_large_err)]

use super::generate::{battery_blocks, engine_blocks, motor_blocks, splice, Blocks, EngineRating, MotorRating};
use super::load::{self, LoadError};
use super::ron_paths;
use super::spec::{FuelKind, GenerateSpec, MotorRatingSpec};
use super::validate::Issue;
use serde::Deserialize;

/// Highest engine and machine speeds the generator accepts (rpm): its speed
/// grids grow with them.
pub const MAX_ENGINE_RPM: f64 = 20_000.0;
pub const MAX_MACHINE_RPM: f64 = 50_000.0;

/// What the generator reads from a vehicle file; every other field is ignored.
#[derive(Deserialize)]
struct MapsInput {
    #[serde(default)]
    generate: Option<GenerateSpec>,
    #[serde(default)]
    engine: Option<EngineBasics>,
    #[serde(default)]
    p0: Option<P0Basics>,
    #[serde(default)]
    p2: Option<MachineBasics>,
    #[serde(default)]
    p3: Option<P0Basics>,
    #[serde(default)]
    p4: Option<P0Basics>,
    #[serde(default)]
    battery: Option<serde::de::IgnoredAny>,
}

#[derive(Deserialize)]
struct EngineBasics {
    fuel: FuelKind,
    displacement_l: f64,
    idle_speed_rpm: f64,
    max_speed_rpm: f64,
}

/// A machine section with the machine under `machine` (P0, P3, P4).
#[derive(Deserialize)]
struct P0Basics {
    machine: MachineBasics,
}

#[derive(Deserialize)]
struct MachineBasics {
    max_speed_rpm: f64,
}

/// The file with its marked blocks regenerated.
#[derive(Clone, Debug, PartialEq)]
pub struct Regenerated {
    pub text: String,
    /// Every block generated, in file order of the generator.
    pub blocks: Vec<String>,
    /// The blocks whose text changed.
    pub stale: Vec<String>,
}

#[derive(Debug, thiserror::Error, miette::Diagnostic)]
pub enum MapsError {
    /// The file does not parse, or its rated figures are out of range.
    #[error(transparent)]
    #[diagnostic(transparent)]
    Load(#[from] LoadError),
    #[error("{file}: no `generate` section, so there is nothing to generate")]
    #[diagnostic(
        code(emsc::vehicle::maps),
        help("add `generate: (engine: (...), p0: (...), p2: (...), p3: (...), p4: (...), battery: (...))` with the rated figures (docs/vehicle.md, \"Generated maps\")")
    )]
    NoGenerate { file: String },
    #[error("{file}: `{marker}` is missing")]
    #[diagnostic(code(emsc::vehicle::maps), help("{where_}"))]
    MissingMarker {
        file: String,
        marker: String,
        where_: String,
    },
    #[error("{file}: block `{block}` is marked, but `generate` does not produce it")]
    #[diagnostic(
        code(emsc::vehicle::maps),
        help("{why}; write the table by hand without the markers, or add the rated figures to `generate`")
    )]
    Unproduced { file: String, block: String, why: String },
}

/// Regenerate every marked block of `src` from its `generate` section.
pub fn regenerate(file: &str, src: &str) -> Result<Regenerated, MapsError> {
    let opts = ron::Options::default().with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME);
    let entries = ron_paths::scan(src);
    let input: MapsInput = opts
        .from_str(src)
        .map_err(|e| load::parse_error(file, src, &entries, e))?;
    let Some(generate) = &input.generate else {
        return Err(MapsError::NoGenerate { file: file.into() });
    };
    let issues = check(&input, generate);
    if !issues.is_empty() {
        return Err(load::invalid(file, src, &entries, issues).into());
    }
    let blocks = blocks_of(&input, generate);
    for name in marked_blocks(src) {
        if !blocks.iter().any(|(b, _)| *b == name) {
            return Err(MapsError::Unproduced {
                file: file.into(),
                why: unproduced_reason(&name, generate),
                block: name,
            });
        }
    }
    let mut text = src.to_string();
    let mut stale = Vec::new();
    for block in &blocks {
        let next = splice(&text, std::slice::from_ref(block)).map_err(|m| MapsError::MissingMarker {
            file: file.into(),
            where_: marker_place(&block.0),
            marker: m.marker,
        })?;
        if next != text {
            stale.push(block.0.clone());
        }
        text = next;
    }
    Ok(Regenerated {
        text,
        blocks: blocks.into_iter().map(|(n, _)| n).collect(),
        stale,
    })
}

/// Problems of the rated figures, as field paths (`generate.engine.max_torque_nm`).
/// Also called by the full validation, so that a file never holds figures
/// the generator would refuse.
/// `max_rpm`: each machine's maximum speed (P0, P2, P3, P4; `None` where
/// there is none).
pub fn check_spec(
    g: &GenerateSpec,
    engine: Option<(f64, f64)>,
    max_rpm: [Option<f64>; 4],
    has_battery: bool,
) -> Vec<Issue> {
    let mut out = Vec::new();
    let mut err = |path: String, message: String| out.push(Issue { path, message });
    if let Some(e) = &g.engine {
        let p = "generate.engine";
        match engine {
            None => err(p.into(), "there is no `engine` section to generate maps for".into()),
            Some((idle, max)) => {
                let speeds = [
                    ("max_torque_from_rpm", e.max_torque_from_rpm),
                    ("max_torque_to_rpm", e.max_torque_to_rpm),
                    ("rated_speed_rpm", e.rated_speed_rpm),
                ];
                let mut last = ("engine.idle_speed_rpm".to_string(), idle);
                for (n, x) in speeds {
                    if !x.is_finite() || x < last.1 || (n == "max_torque_from_rpm" && x <= idle) {
                        err(
                            format!("{p}.{n}"),
                            format!(
                                "must be a speed between `{}` ({}) and `engine.max_speed_rpm` ({max}), is {x}",
                                last.0, last.1
                            ),
                        );
                    } else if x > max {
                        err(
                            format!("{p}.{n}"),
                            format!("must not exceed `engine.max_speed_rpm` ({max}), is {x}"),
                        );
                    }
                    last = (format!("{p}.{n}"), x);
                }
            }
        }
        for (n, x, lo, hi) in [
            ("rated_power_kw", e.rated_power_kw, 1.0, 2000.0),
            ("max_torque_nm", e.max_torque_nm, 1.0, 10_000.0),
            ("best_bsfc_g_per_kwh", e.best_bsfc_g_per_kwh, 150.0, 400.0),
        ] {
            if !(x.is_finite() && (lo..=hi).contains(&x)) {
                err(format!("{p}.{n}"), format!("must be within [{lo}, {hi}], is {x}"));
            }
        }
        let w_rated = e.rated_speed_rpm * std::f64::consts::PI / 30.0;
        let t_rated = e.rated_power_kw * 1e3 / w_rated;
        if t_rated.is_finite() && e.max_torque_nm.is_finite() && t_rated > e.max_torque_nm * 1.0001 {
            err(
                format!("{p}.rated_power_kw"),
                format!(
                    "{} kW at {} rpm needs {t_rated:.1} N·m, more than `max_torque_nm` ({})",
                    e.rated_power_kw, e.rated_speed_rpm, e.max_torque_nm
                ),
            );
        }
    }
    let ratings = [("p0", &g.p0), ("p2", &g.p2), ("p3", &g.p3), ("p4", &g.p4)];
    for ((name, rating), max) in ratings.into_iter().zip(max_rpm) {
        if let Some(m) = rating {
            let p = format!("generate.{name}");
            if max.is_none() {
                err(p.clone(), format!("there is no `{name}` machine to generate maps for"));
            }
            motor_issues(&p, m, &mut err);
        }
    }
    if let Some(b) = &g.battery {
        if !has_battery {
            err(
                "generate.battery".into(),
                "there is no `battery` section to generate maps for".into(),
            );
        }
        let r = b.r_cell_25c_ohm;
        if !(r.is_finite() && r > 0.0 && r <= 1.0) {
            err(
                "generate.battery.r_cell_25c_ohm".into(),
                format!("must be > 0 and <= 1 Ω, is {r}"),
            );
        }
    }
    out
}

fn motor_issues(p: &str, m: &MotorRatingSpec, err: &mut impl FnMut(String, String)) {
    for (n, x, lo, hi) in [
        ("peak_power_kw", m.peak_power_kw, 0.1, 2000.0),
        ("peak_torque_nm", m.peak_torque_nm, 0.1, 10_000.0),
        ("gen_peak_power_kw", m.gen_peak_power_kw, 0.1, 2000.0),
        ("gen_peak_torque_nm", m.gen_peak_torque_nm, 0.1, 10_000.0),
        ("cont_share", m.cont_share, 0.05, 1.0),
        ("peak_efficiency", m.peak_efficiency, 0.6, 0.99),
    ] {
        if !(x.is_finite() && (lo..=hi).contains(&x)) {
            err(format!("{p}.{n}"), format!("must be within [{lo}, {hi}], is {x}"));
        }
    }
}

fn check(input: &MapsInput, g: &GenerateSpec) -> Vec<Issue> {
    let mut out = Vec::new();
    let engine = input.engine.as_ref().map(|e| {
        let fine = |x: f64, hi: f64| x.is_finite() && x > 0.0 && x <= hi;
        if !fine(e.displacement_l, 30.0) {
            out.push(issue(
                "engine.displacement_l",
                format!("must be > 0 and <= 30 l, is {}", e.displacement_l),
            ));
        }
        if !fine(e.idle_speed_rpm, MAX_ENGINE_RPM)
            || !fine(e.max_speed_rpm, MAX_ENGINE_RPM)
            || e.max_speed_rpm <= e.idle_speed_rpm
        {
            out.push(issue(
                "engine.max_speed_rpm",
                format!(
                    "idle and maximum speed must satisfy 0 < idle < max <= {MAX_ENGINE_RPM} rpm, are {} and {}",
                    e.idle_speed_rpm, e.max_speed_rpm
                ),
            ));
        }
        (e.idle_speed_rpm, e.max_speed_rpm)
    });
    let machine = |path: &str, m: Option<&MachineBasics>, out: &mut Vec<Issue>| {
        m.map(|m| {
            if !(m.max_speed_rpm.is_finite() && m.max_speed_rpm > 0.0 && m.max_speed_rpm <= MAX_MACHINE_RPM) {
                out.push(issue(
                    path,
                    format!("must be > 0 and <= {MAX_MACHINE_RPM} rpm, is {}", m.max_speed_rpm),
                ));
            }
            m.max_speed_rpm
        })
    };
    let p0 = machine(
        "p0.machine.max_speed_rpm",
        input.p0.as_ref().map(|p| &p.machine),
        &mut out,
    );
    let p2 = machine("p2.max_speed_rpm", input.p2.as_ref(), &mut out);
    let p3 = machine(
        "p3.machine.max_speed_rpm",
        input.p3.as_ref().map(|p| &p.machine),
        &mut out,
    );
    let p4 = machine(
        "p4.machine.max_speed_rpm",
        input.p4.as_ref().map(|p| &p.machine),
        &mut out,
    );
    if !out.is_empty() {
        return out;
    }
    check_spec(g, engine, [p0, p2, p3, p4], input.battery.is_some())
}

fn issue(path: &str, message: String) -> Issue {
    Issue {
        path: path.into(),
        message,
    }
}

fn blocks_of(input: &MapsInput, g: &GenerateSpec) -> Blocks {
    let mut b = Blocks::new();
    if let (Some(r), Some(e)) = (&g.engine, &input.engine) {
        let rating = EngineRating {
            fuel: e.fuel,
            displacement_l: e.displacement_l,
            idle_rpm: e.idle_speed_rpm,
            max_rpm: e.max_speed_rpm,
            rated_power_kw: r.rated_power_kw,
            rated_speed_rpm: r.rated_speed_rpm,
            max_torque_nm: r.max_torque_nm,
            max_torque_from_rpm: r.max_torque_from_rpm,
            max_torque_to_rpm: r.max_torque_to_rpm,
            best_bsfc_g_per_kwh: r.best_bsfc_g_per_kwh,
            turbo: r.turbo,
        };
        b.extend(
            engine_blocks(&rating)
                .into_iter()
                .filter(|(n, _)| r.cold_map || n != "engine_fuel_map_cold"),
        );
    }
    let machines = [
        ("p0", &g.p0, input.p0.as_ref().map(|p| p.machine.max_speed_rpm)),
        ("p2", &g.p2, input.p2.as_ref().map(|m| m.max_speed_rpm)),
        ("p3", &g.p3, input.p3.as_ref().map(|p| p.machine.max_speed_rpm)),
        ("p4", &g.p4, input.p4.as_ref().map(|p| p.machine.max_speed_rpm)),
    ];
    for (name, rating, max) in machines {
        if let (Some(m), Some(max_rpm)) = (rating, max) {
            b.extend(motor_blocks(
                name,
                &MotorRating {
                    peak_power_kw: m.peak_power_kw,
                    peak_torque_nm: m.peak_torque_nm,
                    gen_peak_power_kw: m.gen_peak_power_kw,
                    gen_peak_torque_nm: m.gen_peak_torque_nm,
                    max_rpm,
                    cont_share: m.cont_share,
                    peak_eff: m.peak_efficiency,
                },
            ));
        }
    }
    if let Some(r) = &g.battery {
        b.extend(battery_blocks(r.r_cell_25c_ohm));
    }
    b
}

/// Names of the `// BEGIN GENERATED` blocks written in `src`.
fn marked_blocks(src: &str) -> Vec<String> {
    src.lines()
        .filter_map(|l| l.trim().strip_prefix("// BEGIN GENERATED "))
        .map(|n| n.trim().to_string())
        .collect()
}

fn unproduced_reason(block: &str, g: &GenerateSpec) -> String {
    let component = block.split('_').next().unwrap_or(block);
    match component {
        "engine" if block == "engine_fuel_map_cold" && g.engine.is_some() => {
            "`generate.engine.cold_map` is false".into()
        }
        "engine" | "p0" | "p2" | "p3" | "p4" | "battery" => format!("`generate.{component}` is absent"),
        _ => "no generator has that name (see docs/vehicle.md for the block names)".into(),
    }
}

/// Where the marker pair of a block belongs, for the help text.
fn marker_place(block: &str) -> String {
    let (section, field) = match block {
        "engine_full_load" => ("engine: (...)", "full_load"),
        "engine_drag" => ("engine: (...)", "drag"),
        "engine_fuel_map_hot" => ("engine: (...)", "fuel_map_hot"),
        "engine_fuel_map_cold" => ("engine: (...)", "fuel_map_cold"),
        "p0_curves" => ("p0: (machine: (...))", "peak_torque … cont_gen_torque"),
        "p0_efficiency" => ("p0: (machine: (...))", "efficiency"),
        "p0_drag" => ("p0: (machine: (...))", "drag_torque"),
        "p2_curves" => ("p2: (...)", "peak_torque … cont_gen_torque"),
        "p2_efficiency" => ("p2: (...)", "efficiency"),
        "p2_drag" => ("p2: (...)", "drag_torque"),
        "p3_curves" => ("p3: (machine: (...))", "peak_torque … cont_gen_torque"),
        "p3_efficiency" => ("p3: (machine: (...))", "efficiency"),
        "p3_drag" => ("p3: (machine: (...))", "drag_torque"),
        "p4_curves" => ("p4: (machine: (...))", "peak_torque … cont_gen_torque"),
        "p4_efficiency" => ("p4: (machine: (...))", "efficiency"),
        "p4_drag" => ("p4: (machine: (...))", "drag_torque"),
        "battery_r_discharge" => ("battery: (...)", "r_discharge"),
        "battery_r_charge" => ("battery: (...)", "r_charge"),
        _ => ("the vehicle", block),
    };
    format!(
        "put `// BEGIN GENERATED {block}` and `// END GENERATED {block}` on their own lines inside `{section}`, where `{field}` goes"
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    const BASE: &str = "(
    name: \"t\",
    engine: (
        fuel: diesel, displacement_l: 1.95, idle_speed_rpm: 750.0, max_speed_rpm: 4600.0,
        // BEGIN GENERATED engine_full_load
        // END GENERATED engine_full_load
        // BEGIN GENERATED engine_drag
        // END GENERATED engine_drag
        // BEGIN GENERATED engine_fuel_map_hot
        // END GENERATED engine_fuel_map_hot
    ),
    p0: None,
    generate: (
        engine: (rated_power_kw: 143.0, rated_speed_rpm: 3800.0, max_torque_nm: 400.0,
                 max_torque_from_rpm: 1600.0, max_torque_to_rpm: 2800.0,
                 best_bsfc_g_per_kwh: 202.0, turbo: true, cold_map: false),
    ),
)";

    #[test]
    fn fills_empty_blocks_and_is_then_fresh() {
        let r = regenerate("t.ron", BASE).unwrap();
        assert_eq!(r.stale, vec!["engine_full_load", "engine_drag", "engine_fuel_map_hot"]);
        assert!(r.text.contains("torque_nm: [220.0, 220.0, 317.6"), "{}", r.text);
        let again = regenerate("t.ron", &r.text).unwrap();
        assert!(again.stale.is_empty());
        assert_eq!(again.text, r.text);
    }

    #[test]
    fn a_missing_marker_says_where_it_goes() {
        let src = BASE.replace("cold_map: false", "cold_map: true");
        match regenerate("t.ron", &src) {
            Err(MapsError::MissingMarker { marker, where_, .. }) => {
                assert_eq!(marker, "// BEGIN GENERATED engine_fuel_map_cold");
                assert!(where_.contains("engine: (...)"), "{where_}");
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn a_marked_block_nothing_produces_is_refused() {
        let src = BASE.replace(
            "    p0: None,",
            "    battery: (\n        // BEGIN GENERATED battery_r_charge\n        // END GENERATED battery_r_charge\n    ),",
        );
        match regenerate("t.ron", &src) {
            Err(MapsError::Unproduced { block, why, .. }) => {
                assert_eq!(block, "battery_r_charge");
                assert!(why.contains("generate.battery"), "{why}");
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn figures_out_of_range_are_located() {
        for (from, to, field) in [
            (
                "max_torque_nm: 400.0",
                "max_torque_nm: 300.0",
                "generate.engine.rated_power_kw",
            ),
            (
                "rated_speed_rpm: 3800.0",
                "rated_speed_rpm: 9000.0",
                "generate.engine.rated_speed_rpm",
            ),
            (
                "max_torque_to_rpm: 2800.0",
                "max_torque_to_rpm: 1000.0",
                "generate.engine.max_torque_to_rpm",
            ),
            (
                "best_bsfc_g_per_kwh: 202.0",
                "best_bsfc_g_per_kwh: 20.0",
                "generate.engine.best_bsfc_g_per_kwh",
            ),
            ("max_speed_rpm: 4600.0", "max_speed_rpm: 1e300", "engine.max_speed_rpm"),
        ] {
            let src = BASE.replace(from, to);
            match regenerate("t.ron", &src) {
                Err(MapsError::Load(e)) => assert_eq!(e.fields()[0], field, "{to}"),
                other => panic!("{to}: {other:?}"),
            }
        }
        assert!(matches!(
            regenerate("t.ron", "(name: \"x\")"),
            Err(MapsError::NoGenerate { .. })
        ));
        assert!(matches!(regenerate("t.ron", "(name: "), Err(MapsError::Load(_))));
    }
}
