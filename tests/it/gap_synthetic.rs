//! Synthetic check per effect (issue 5): a bundled vehicle is simulated with
//! exactly one catalogue effect switched on (known parameters) and seeded
//! measurement noise; the traces are written as CSV and imported through a
//! column map (the same path as real data); the tool gets them as target runs
//! without being told which effect it is, and must select that effect first
//! and recover its parameter(s) within 10 %.
use crate::gap_support::*;
use emsc::gap::columns::{self, Channel};
use emsc::gap::import::{import_text, Run};
use emsc::gap::replay::{replay, RunEffects};
use emsc::gap::report::Report;
use emsc::gap::{diagnose, Config, Input};
use emsc::hcu::Controller;
use emsc::vehicle::VehicleSpec;
use std::collections::BTreeMap;
use std::fmt::Write;

// Seeded normal noise: the generator of the identification round trips.
use crate::identify_truth::Rng;

/// One synthetic run: what is driven and the true effects.
#[derive(Clone)]
struct RunSpec {
    cycle: &'static str,
    ambient_c: f64,
    /// Initial coolant (engine) temperature, °C (default: ambient).
    coolant0_c: Option<f64>,
    /// Initial battery temperature, °C (default: ambient).
    battery0_c: Option<f64>,
    /// Initial true SOC.
    soc0: f64,
    /// Hills: elevation amplitude (m) of a sine over distance with a 2 km wavelength.
    hills_m: f64,
    fx: RunEffects,
}

impl RunSpec {
    fn new(cycle: &'static str) -> RunSpec {
        RunSpec {
            cycle,
            ambient_c: 21.0,
            coolant0_c: None,
            battery0_c: None,
            soc0: 0.8,
            hills_m: 0.0,
            fx: RunEffects::default(),
        }
    }
    fn amb(mut self, t: f64) -> Self {
        self.ambient_c = t;
        self
    }
    fn soc(mut self, s: f64) -> Self {
        self.soc0 = s;
        self
    }
    fn coolant(mut self, t: f64) -> Self {
        self.coolant0_c = Some(t);
        self
    }
    fn battery(mut self, t: f64) -> Self {
        self.battery0_c = Some(t);
        self
    }
    fn hills(mut self, m: f64) -> Self {
        self.hills_m = m;
        self
    }
    fn with(mut self, f: impl FnOnce(&mut RunEffects)) -> Self {
        f(&mut self.fx);
        self
    }
}

/// What is logged (CSV column, channel, unit, noise σ: absolute + relative).
const LOG: [(&str, Channel, &str, f64, f64); 10] = [
    ("batt_power_w", Channel::BatteryPower, "W", 150.0, 0.01),
    ("batt_current_a", Channel::BatteryCurrent, "A", 0.5, 0.01),
    ("batt_voltage_v", Channel::BatteryVoltage, "V", 0.3, 0.0),
    ("soc_pct", Channel::Soc, "%", 0.0005, 0.0),
    ("batt_temp_c", Channel::BatteryTemp, "degC", 0.2, 0.0),
    ("fuel_gps", Channel::FuelRate, "g/s", 0.01, 0.02),
    ("coolant_c", Channel::CoolantTemp, "degC", 0.3, 0.0),
    ("engine_speed_rpm", Channel::EngineSpeed, "rpm", 5.0, 0.0),
    ("amb_temp_c", Channel::AmbientTemp, "degC", 0.2, 0.0),
    ("elevation_m", Channel::Elevation, "m", 0.3, 0.0),
];

/// SI → the CSV unit of a logged channel.
fn to_unit(c: Channel, x: f64) -> f64 {
    match c {
        Channel::Soc => x * 100.0,
        Channel::EngineSpeed => x * 30.0 / std::f64::consts::PI,
        _ => x,
    }
}

/// The column map of the synthetic data set (only the logged columns).
fn column_map(cols: &[&str]) -> columns::ColumnMap {
    let mut s = String::from(
        "(dataset: \"synthetic\", time: (column: \"time_s\", unit: \"s\"), align_max_lag_s: 0.0, channels: [\n  (channel: speed, column: \"speed_kmh\", unit: \"km/h\"),\n",
    );
    for (col, ch, unit, _, _) in LOG {
        if cols.contains(&col) {
            writeln!(s, "  (channel: {}, column: \"{col}\", unit: \"{unit}\"),", ch.name()).unwrap();
        }
    }
    s.push_str("])");
    columns::parse("synthetic.ron", &s).unwrap()
}

fn elevation(v: &[f64], amp: f64, dt: f64) -> Vec<f64> {
    let mut s = 0.0;
    let mut out = Vec::with_capacity(v.len());
    for k in 0..v.len() {
        if k > 0 {
            s += 0.5 * (v[k] + v[k - 1]) * dt;
        }
        out.push(amp * (2.0 * std::f64::consts::PI * s / 2000.0).sin());
    }
    out
}

/// Simulate one run with its true effects at the model step `dt` and write
/// it as a measured CSV (with noise), then import it through `map`.
#[allow(clippy::too_many_arguments)]
fn synth(
    name: &str,
    dt: f64,
    rs: &RunSpec,
    spec: &VehicleSpec,
    make: &(dyn Fn() -> Box<dyn Controller> + Sync),
    cols: &[&str],
    map: &columns::ColumnMap,
    seed: u64,
) -> Run {
    let cyc = emsc::cycle::bundled(rs.cycle).unwrap().resample(dt).unwrap();
    let v = cyc.v_mps.clone();
    let n = v.len();
    let elev = elevation(&v, rs.hills_m, dt);
    let konst = |x: f64| vec![x; n];
    let mut ch = BTreeMap::new();
    ch.insert(Channel::Speed, v.clone());
    ch.insert(Channel::AmbientTemp, konst(rs.ambient_c));
    ch.insert(Channel::Soc, konst(rs.soc0 + rs.fx.soc_bias));
    ch.insert(Channel::CoolantTemp, konst(rs.coolant0_c.unwrap_or(rs.ambient_c)));
    ch.insert(Channel::BatteryTemp, konst(rs.battery0_c.unwrap_or(rs.ambient_c)));
    ch.insert(Channel::Elevation, elev.clone());
    let seed_run = Run {
        name: name.into(),
        dt_s: dt,
        n,
        channels: ch,
        offset_s: 0.0,
        key_off: Vec::new(),
        blocks: Vec::new(),
        coarse: Vec::new(),
        warnings: Vec::new(),
    };
    let sim = replay(spec, &seed_run, make, &rs.fx).unwrap();
    let mut rng = Rng(seed);
    let mut csv = String::from("time_s,speed_kmh");
    let mut logged = Vec::new();
    for l in LOG {
        let truth: Option<Vec<f64>> = match l.1 {
            Channel::AmbientTemp => Some(konst(rs.ambient_c)),
            Channel::Elevation => Some(elev.clone()),
            c => sim.ch.get(&c).cloned(),
        };
        if let (true, Some(t)) = (cols.contains(&l.0), truth) {
            write!(csv, ",{}", l.0).unwrap();
            logged.push((l, t));
        }
    }
    csv.push('\n');
    for k in 0..n {
        write!(csv, "{:.1},{:.3}", k as f64 * dt, v[k] * 3.6).unwrap();
        for ((_, c, _, abs, rel), t) in &logged {
            let x = t[k] + (abs + rel * t[k].abs()) * rng.n();
            write!(csv, ",{:.5}", to_unit(*c, x)).unwrap();
        }
        csv.push('\n');
    }
    import_text(name, &format!("{name}.csv"), &csv, map, dt).unwrap()
}

struct Case {
    vehicle: &'static str,
    effect: &'static str,
    cols: &'static [&'static str],
    base: Vec<RunSpec>,
    target: Vec<RunSpec>,
    /// True global parameters (catalogue order), or per-run values (`value`) of the target runs.
    truth: Truth,
}

enum Truth {
    Global(Vec<f64>),
    PerRun(Vec<f64>),
}

const BEV_COLS: &[&str] = &[
    "batt_power_w",
    "batt_current_a",
    "batt_voltage_v",
    "soc_pct",
    "batt_temp_c",
    "amb_temp_c",
];

fn bev_base() -> Vec<RunSpec> {
    ["wltc3b", "udds", "hwfet", "us06", "artemis_urban", "artemis_rural"]
        .iter()
        .map(|c| RunSpec::new(c))
        .collect()
}

/// Run the case; returns (report, recovered values, truth values, text line).
fn run_case(c: &Case) -> (Report, Vec<f64>, Vec<f64>, String) {
    let spec = spec(c.vehicle);
    let make = factory(c.vehicle, &spec);
    let map = column_map(c.cols);
    let mk = |set: &str, v: &[RunSpec], s0: u64| -> Vec<Run> {
        v.iter()
            .enumerate()
            .map(|(i, r)| {
                synth(
                    &format!("{set}{i:02}_{}", r.cycle),
                    step_for(c.vehicle),
                    r,
                    &spec,
                    &make,
                    c.cols,
                    &map,
                    s0 + i as u64,
                )
            })
            .collect()
    };
    let input = Input {
        spec: &spec,
        make: &make,
        base: mk("base", &c.base, 1000),
        target: mk("target", &c.target, 2000),
        holdout: vec![],
    };
    let r = sound(diagnose(&input, &Config::default()).unwrap());
    let e = r.effects.iter().find(|e| e.name == c.effect);
    let (got, want) = match (&c.truth, e) {
        (Truth::Global(t), Some(e)) => (e.params.iter().map(|p| p.1).collect(), t.clone()),
        (Truth::PerRun(t), Some(e)) => (
            e.per_run
                .iter()
                .filter(|p| p.set == "target")
                .map(|p| p.value)
                .collect(),
            t.clone(),
        ),
        (Truth::Global(t) | Truth::PerRun(t), None) => (vec![f64::NAN; t.len()], t.clone()),
    };
    let line = format!(
        "{:<22} selected {:?}; true {:?} recovered {:?}",
        c.effect,
        r.selected,
        want,
        got.iter().map(|x| (x * 1e4).round() / 1e4).collect::<Vec<_>>()
    );
    println!("{}\n{line}", r.to_text());
    (r, got, want, line)
}

fn check(c: Case) {
    let (r, got, want, line) = run_case(&c);
    // It names that effect, and nothing else.
    assert_eq!(r.selected, vec![c.effect.to_string()], "{line}");
    for (g, w) in got.iter().zip(&want) {
        assert!((g - w).abs() <= 0.1 * w.abs(), "{line}");
    }
}

#[test]
fn aux_load() {
    let loads = [400.0, 900.0, 1500.0, 600.0, 1200.0, 800.0];
    let target: Vec<RunSpec> = bev_base()
        .into_iter()
        .zip(loads)
        .map(|(r, w)| r.with(|f| f.plant.hv_load_w = w))
        .collect();
    check(Case {
        vehicle: "jlu_bev",
        effect: "aux_load",
        cols: BEV_COLS,
        base: bev_base(),
        target,
        truth: Truth::PerRun(loads.to_vec()),
    });
}

/// Electrical load over ambient: heating below 18 °C, cooling above 24 °C.
#[test]
fn hvac_load() {
    let (heat, cool) = (120.0, 150.0);
    let amb = [-5.0, 0.0, 5.0, 10.0, 14.0, 28.0, 32.0, 35.0];
    let cycles = [
        "wltc3b",
        "udds",
        "hwfet",
        "artemis_rural",
        "wltc3b",
        "udds",
        "artemis_urban",
        "hwfet",
    ];
    let target: Vec<RunSpec> = cycles
        .iter()
        .zip(amb)
        .map(|(c, t)| {
            RunSpec::new(c).amb(t).battery(20.0).with(|f| {
                let w = heat * (18.0 - t).max(0.0) + cool * (t - 24.0).max(0.0);
                f.plant.hv_load_w = w;
            })
        })
        .collect();
    check(Case {
        vehicle: "jlu_bev",
        effect: "hvac_load",
        cols: BEV_COLS,
        base: bev_base(),
        target,
        truth: Truth::Global(vec![heat, cool]),
    });
}

/// Pack resistance rising below 25 °C.
#[test]
fn battery_temperature() {
    let k = 0.04;
    let temps = [-10.0, -5.0, 0.0, 5.0, 10.0, 15.0];
    let target: Vec<RunSpec> = bev_base()
        .into_iter()
        .zip(temps)
        .map(|(r, t)| {
            r.amb(t).battery(t).with(|f| {
                f.plant.battery_r_per_k = k;
                f.plant.battery_r_ref_c = 25.0;
            })
        })
        .collect();
    check(Case {
        vehicle: "jlu_bev",
        effect: "battery_temperature",
        cols: BEV_COLS,
        base: bev_base().into_iter().map(|r| r.amb(25.0)).collect(),
        target,
        truth: Truth::Global(vec![k]),
    });
}

const ICE_COLS: &[&str] = &["fuel_gps", "coolant_c", "engine_speed_rpm", "amb_temp_c"];

/// Warm-up fuel penalty: cold starts against hot ones.
#[test]
fn cold_start() {
    // Extra fuel of the engine at 20 °C coolant, g/s (hot idle ≈ 0.15 g/s).
    let k = 0.25;
    let hot = |c: &'static str| RunSpec::new(c).amb(23.0).coolant(90.0);
    let base: Vec<RunSpec> = ["wltc3b", "udds", "hwfet", "artemis_urban"].map(hot).to_vec();
    let target: Vec<RunSpec> = [
        RunSpec::new("wltc3b").amb(23.0),
        RunSpec::new("udds").amb(10.0),
        RunSpec::new("artemis_urban").amb(0.0),
        RunSpec::new("ftp75").amb(15.0),
        hot("udds"),
        hot("wltc3b"),
    ]
    .into_iter()
    .map(|r| r.with(|f| f.plant.cold_start_gps = k))
    .collect();
    check(Case {
        vehicle: "conv_gasoline",
        effect: "cold_start",
        cols: ICE_COLS,
        base,
        target,
        truth: Truth::Global(vec![k]),
    });
}

/// Coast-down correction ΔF0, ΔF2.
#[test]
fn road_load() {
    let (f0, f2) = (40.0, 0.008);
    let target: Vec<RunSpec> = ["wltc3b", "us06", "hwfet", "artemis_motorway", "udds", "artemis_rural"]
        .iter()
        .map(|c| {
            RunSpec::new(c).with(|f| {
                f.plant.df0_n = f0;
                f.plant.df2_n_per_kmh2 = f2;
            })
        })
        .collect();
    check(Case {
        vehicle: "jlu_bev",
        effect: "road_load",
        cols: BEV_COLS,
        base: bev_base(),
        target,
        truth: Truth::Global(vec![f0, f2]),
    });
}

/// Payload.
#[test]
fn mass() {
    let m = 250.0;
    let target: Vec<RunSpec> = ["wltc3b", "us06", "artemis_urban", "udds", "artemis_rural", "ftp75"]
        .iter()
        .map(|c| RunSpec::new(c).with(|f| f.plant.mass_kg = m))
        .collect();
    check(Case {
        vehicle: "jlu_bev",
        effect: "mass",
        cols: BEV_COLS,
        base: bev_base(),
        target,
        truth: Truth::Global(vec![m]),
    });
}

/// Hills: the measured elevation acts on the road.
#[test]
fn grade() {
    let cols: Vec<&str> = BEV_COLS.iter().copied().chain(["elevation_m"]).collect();
    let cols: &'static [&'static str] = Box::leak(cols.into_boxed_slice());
    let target: Vec<RunSpec> = [
        ("wltc3b", 25.0),
        ("udds", 15.0),
        ("hwfet", 30.0),
        ("artemis_rural", 20.0),
        ("ftp75", 10.0),
    ]
    .iter()
    .map(|(c, h)| RunSpec::new(c).hills(*h).with(|f| f.grade_scale = 1.0))
    .collect();
    check(Case {
        vehicle: "jlu_bev",
        effect: "grade",
        cols,
        base: bev_base(),
        target,
        truth: Truth::Global(vec![1.0]),
    });
}

/// Extra driveline loss.
#[test]
fn drivetrain_loss() {
    let k = 0.05;
    let target: Vec<RunSpec> = ["wltc3b", "us06", "hwfet", "artemis_urban", "udds", "artemis_rural"]
        .iter()
        .map(|c| RunSpec::new(c).with(|f| f.plant.driveline_loss_frac = k))
        .collect();
    check(Case {
        vehicle: "jlu_bev",
        effect: "drivetrain_loss",
        cols: BEV_COLS,
        base: bev_base(),
        target,
        truth: Truth::Global(vec![k]),
    });
}

/// Less regenerative braking.
#[test]
fn regen_limit() {
    let r = 0.4;
    let target: Vec<RunSpec> = ["wltc3b", "us06", "hwfet", "artemis_urban", "udds", "artemis_rural"]
        .iter()
        .map(|c| RunSpec::new(c).with(|f| f.plant.regen_reduction = r))
        .collect();
    check(Case {
        vehicle: "jlu_bev",
        effect: "regen_limit",
        cols: BEV_COLS,
        base: bev_base(),
        target,
        truth: Truth::Global(vec![r]),
    });
}

const PHEV_COLS: &[&str] = &[
    "fuel_gps",
    "coolant_c",
    "engine_speed_rpm",
    "amb_temp_c",
    "batt_power_w",
    "batt_current_a",
    "batt_voltage_v",
    "soc_pct",
    "batt_temp_c",
];

/// Fuel per engine start (a charge-sustaining PHEV starts its engine often).
#[test]
fn engine_start_penalty() {
    let g = 1.5;
    let cs = |c: &'static str| RunSpec::new(c).soc(0.13).coolant(85.0);
    let base: Vec<RunSpec> = ["wltc3b", "udds", "artemis_urban", "ftp75"].map(cs).to_vec();
    let target: Vec<RunSpec> = ["wltc3b", "udds", "artemis_urban", "ftp75", "artemis_rural", "us06"]
        .map(cs)
        .into_iter()
        .map(|r| r.with(|f| f.plant.start_fuel_g = g))
        .collect();
    check(Case {
        vehicle: "v3_p2_phev",
        effect: "engine_start_penalty",
        cols: PHEV_COLS,
        base,
        target,
        truth: Truth::Global(vec![g]),
    });
}

/// The logged SOC is off by a constant per run.
#[test]
fn soc_bias() {
    let bias = [0.04, -0.03, 0.05, -0.05, 0.03, -0.04];
    let target: Vec<RunSpec> = bev_base()
        .into_iter()
        .zip(bias)
        .map(|(r, b)| r.soc(0.6).with(|f| f.soc_bias = b))
        .collect();
    check(Case {
        vehicle: "jlu_bev",
        effect: "soc_bias",
        cols: BEV_COLS,
        base: bev_base().into_iter().map(|r| r.soc(0.6)).collect(),
        target,
        truth: Truth::PerRun(bias.iter().map(|b| b * 100.0).collect()),
    });
}

/// The logged battery power and current lag the speed trace.
#[test]
fn signal_delay() {
    let d = 1.5;
    let target: Vec<RunSpec> = bev_base().into_iter().map(|r| r.with(|f| f.delay_s = d)).collect();
    check(Case {
        vehicle: "jlu_bev",
        effect: "signal_delay",
        cols: BEV_COLS,
        base: bev_base(),
        target,
        truth: Truth::Global(vec![d]),
    });
}

/// A battery ECU derating the pack (Wout/Win cut per run) on a power split
/// whose strategy reads the limits: the engine then runs and covers what
/// the battery no longer gives. Both limits of every run are recovered.
#[test]
fn battery_power_limit() {
    // (Wout, Win) per target run, kW; the pack's bounds are 14 kW / 20.16 kW.
    let limits = [(3.0, 4.0), (1.5, 2.5), (5.0, 6.0), (2.0, 3.0)];
    let (bd, bc) = (14.0, 20.16);
    let cs = |c: &'static str| RunSpec::new(c).soc(0.55).coolant(85.0);
    let base: Vec<RunSpec> = ["wltc3b", "udds", "artemis_urban", "ftp75"].map(cs).to_vec();
    let target: Vec<RunSpec> = ["wltc3b", "udds", "artemis_urban", "artemis_rural"]
        .map(cs)
        .into_iter()
        .zip(limits)
        .map(|(r, (d, c))| {
            r.with(|f| {
                f.plant.battery_dis_cut = 1.0 - d / bd;
                f.plant.battery_chg_cut = 1.0 - c / bc;
            })
        })
        .collect();
    let c = Case {
        vehicle: "prius_c_split",
        effect: "battery_power_limit",
        cols: PHEV_COLS,
        base,
        target,
        truth: Truth::PerRun(limits.iter().map(|l| l.0).collect()),
    };
    let (r, got, want, line) = run_case(&c);
    assert_eq!(
        r.selected.first().map(String::as_str),
        Some("battery_power_limit"),
        "{line}"
    );
    let e = r.effects.iter().find(|e| e.name == "battery_power_limit").unwrap();
    let win: Vec<f64> = e
        .per_run
        .iter()
        .filter(|p| p.set == "target")
        .map(|p| p.more[0].1)
        .collect();
    println!("Win true {:?} recovered {win:?}", limits.map(|l| l.1));
    for (g, w) in got.iter().zip(&want) {
        assert!((g - w).abs() <= 0.3 * w, "Wout: {line}");
    }
    for (g, l) in win.iter().zip(limits) {
        assert!((g - l.1).abs() <= 0.3 * l.1, "Win {win:?}: {line}");
    }
}
