//! `emsc vehicle maps V.ron [--check]` and `emsc vehicle check V.ron`: write
//! and check a vehicle file without the source tree (docs/vehicle.md).

use emsc::app::files::read_source;
use emsc::vehicle::maps::{regenerate, Regenerated};
use emsc::vehicle::VehicleSpec;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(clap::Args)]
pub struct VehicleArgs {
    #[command(subcommand)]
    command: VehicleCommand,
}

#[derive(clap::Subcommand)]
enum VehicleCommand {
    /// Write the marked map blocks (`// BEGIN GENERATED …`) from the file's `generate` section.
    Maps {
        /// Vehicle file (`.ron`); rewritten in place.
        file: PathBuf,
        /// Only report blocks that differ from their `generate` section (exit 1), write nothing.
        #[arg(long)]
        check: bool,
    },
    /// Parse and validate a vehicle file, check its generated maps, build its
    /// plant and compile its strategy for it.
    Check {
        /// Vehicle file (`.ron`).
        file: PathBuf,
        /// Strategy to compile instead of the file's own `strategy`.
        #[arg(long)]
        strategy: Option<PathBuf>,
        /// Step to compile at, s (the default of `emsc run`).
        #[arg(long, default_value_t = 0.1)]
        dt: f64,
    },
}

pub fn main(a: VehicleArgs) -> ExitCode {
    let r = match a.command {
        VehicleCommand::Maps { file, check } => maps(&file, check),
        VehicleCommand::Check { file, strategy, dt } => check(&file, strategy.as_deref(), dt),
    };
    match r {
        Ok(code) => code,
        Err(e) => {
            eprintln!("{e:?}");
            ExitCode::from(2)
        }
    }
}

fn regenerated(path: &Path) -> miette::Result<Regenerated> {
    let src = read_source(path)?;
    regenerate(&src.name, &src.text).map_err(miette::Report::new)
}

fn maps(path: &Path, check_only: bool) -> miette::Result<ExitCode> {
    let r = regenerated(path)?;
    let name = path.display();
    if r.stale.is_empty() {
        eprintln!("{name}: {} generated blocks up to date", r.blocks.len());
        return Ok(ExitCode::SUCCESS);
    }
    if check_only {
        eprintln!(
            "{name}: {} of {} generated blocks differ from `generate`: {}",
            r.stale.len(),
            r.blocks.len(),
            r.stale.join(", ")
        );
        return Ok(ExitCode::from(1));
    }
    // Parse the result before writing it, so a bad file is never left behind.
    if let Err(e) = emsc::vehicle::parse(&name.to_string(), &r.text) {
        return Err(miette::miette!(
            "{name}: the maps were generated, but the file does not validate with them, so it was not written:\n{:?}",
            miette::Report::new(e)
        ));
    }
    std::fs::write(path, &r.text).map_err(|e| miette::miette!("cannot write {name}: {e}"))?;
    eprintln!(
        "{name}: wrote {} generated blocks: {}",
        r.stale.len(),
        r.stale.join(", ")
    );
    Ok(ExitCode::SUCCESS)
}

fn check(path: &Path, strategy: Option<&Path>, dt: f64) -> miette::Result<ExitCode> {
    let setup = emsc::app::strategy::setup_at_suited_step(path, strategy, Some(dt), &mut |w| eprint!("{w}"))?;
    let name = path.display();
    let mut warnings = setup.warnings().len();
    if setup.vehicle.spec.generate.is_some() {
        let r = regenerated(path)?;
        if !r.stale.is_empty() {
            warnings += 1;
            eprintln!(
                "warning: {name}: generated blocks differ from `generate`: {} (run `emsc vehicle maps {name}`)",
                r.stale.join(", ")
            );
        }
    }
    println!("{}", summary(&setup.vehicle.spec));
    println!("{}", calibration(&setup.compiled.program));
    println!(
        "  strategy: {} compiles for it ({} warnings)",
        setup.strategy.name,
        setup.warnings().len()
    );
    eprintln!("{name}: ok, {warnings} warnings");
    Ok(ExitCode::SUCCESS)
}

/// What the file describes, in one block a user can compare with the car.
fn summary(v: &VehicleSpec) -> String {
    let mut s = format!(
        "{}: {} ({}), curb {} kg, WLTP test mass {} kg",
        v.name,
        v.description,
        v.architecture(),
        v.body.curb_mass_kg,
        v.road_load.wltp.test_mass_kg
    );
    s += &format!("\n  topology: {}", v.topology().describe());
    if let Some(e) = &v.engine {
        let t_max = e.full_load.torque_nm.iter().copied().fold(0.0, f64::max);
        let p_max = e
            .full_load
            .speed_rpm
            .iter()
            .zip(&e.full_load.torque_nm)
            .map(|(n, t)| n * t * std::f64::consts::PI / 30.0 / 1e3)
            .fold(0.0, f64::max);
        s += &format!(
            "\n  engine: {} {} l, {:.0} kW, {:.0} N·m, {}-{} rpm",
            format!("{:?}", e.fuel).to_lowercase(),
            e.displacement_l,
            p_max,
            t_max,
            e.idle_speed_rpm,
            e.max_speed_rpm
        );
    }
    let machine = |m: &emsc::vehicle::spec::MotorSpec| {
        let t = m.peak_torque.torque_nm.iter().copied().fold(0.0, f64::max);
        let p = m
            .peak_torque
            .speed_rpm
            .iter()
            .zip(&m.peak_torque.torque_nm)
            .map(|(n, t)| n * t * std::f64::consts::PI / 30.0 / 1e3)
            .fold(0.0, f64::max);
        format!("{p:.0} kW, {t:.0} N·m, up to {} rpm", m.max_speed_rpm)
    };
    if let Some(p0) = &v.p0 {
        s += &format!("\n  p0: {} (belt {})", machine(&p0.machine), p0.belt_ratio);
    }
    if let Some(p2) = &v.p2 {
        s += &format!("\n  p2: {}", machine(p2));
    }
    if let Some(p3) = &v.p3 {
        s += &format!(
            "\n  p3: {} (ratio {} to the gearbox output, then the final drive)",
            machine(&p3.machine),
            p3.ratio
        );
    }
    if let Some(p4) = &v.p4 {
        s += &format!(
            "\n  p4: {} (e-axle ratio {}, other axle than `{}`)",
            machine(&p4.machine),
            p4.ratio,
            format!("{:?}", v.body.drive).to_lowercase()
        );
    }
    let t = &v.transmission;
    s += &format!(
        "\n  transmission: {}, {} gears, final drive {}",
        format!("{:?}", t.kind).to_lowercase(),
        t.gear_ratios.len(),
        t.final_drive_ratio
    );
    if let Some(b) = &v.battery {
        s += &format!(
            "\n  battery: {}s{}p × {} Ah, SOC window {}-{} %",
            b.cells_series,
            b.cells_parallel,
            b.cell_capacity_ah,
            b.soc_window.min * 100.0,
            b.soc_window.max * 100.0
        );
    }
    s
}

/// The strategy's calibration as this vehicle sets it: every param with its
/// value and every table with its shape, marked where the vehicle file sets it.
fn calibration(p: &emsc::sema::hir::Program) -> String {
    let mark = |v: bool| if v { "  (set by the vehicle)" } else { "" };
    let mut s = format!(
        "  calibration: {} params, {} tables (`calibration: (params: {{..}}, tables: {{..}})` in the vehicle file overrides them)",
        p.params.len(),
        p.tables.len()
    );
    for x in &p.params {
        let (v, u) = match &x.unit {
            Some(u) if u.text != "1" => (x.value / u.scale, format!(" {}", u.text)),
            Some(u) => (x.value / u.scale, String::new()),
            None => (x.value, String::new()),
        };
        s += &format!("\n    {} = {v}{u}{}", x.name, mark(x.from_calibration));
    }
    for t in &p.tables {
        let axes: Vec<String> = t
            .axes
            .iter()
            .map(|a| format!("{} [{}] × {}", a.name, a.unit.text, a.points.len()))
            .collect();
        s += &format!(
            "\n    table {}({}) -> {}{}",
            t.name,
            axes.join(", "),
            t.out_unit.text,
            mark(t.from_calibration)
        );
    }
    s
}
