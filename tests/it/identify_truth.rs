//! The synthetic truth of the identification round trip, shared by the
//! test (`identify_roundtrip.rs`) and the bench (`benches/identify.rs`): V3
//! with its calibration moved, driven in closed loop, logged at 1 Hz with
//! seeded noise and imported through a column map.
#![allow(dead_code)]
use emsc::diag::SourceFile;
use emsc::gap::columns;
use emsc::gap::import::{import_text, Run};
use emsc::setup::{load, Setup, SetupOptions, Vehicle};
use emsc::sim::{simulate, PlantOptions, SimOptions};
use std::fmt::Write;

pub const DT_TRUTH: f64 = 0.1;
pub const DT_FIT: f64 = 0.5;

/// Seeded normal noise (splitmix64 + Box-Muller).
pub struct Rng(pub u64);
impl Rng {
    pub fn u(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        ((z >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    pub fn n(&mut self) -> f64 {
        let (a, b) = (self.u(), self.u());
        (-2.0 * a.ln()).sqrt() * (2.0 * std::f64::consts::PI * b).cos()
    }
}

pub fn root() -> std::path::PathBuf {
    std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

pub const V3: &str = "v3_p2_phev";

/// The shipped strategy of a bundled vehicle.
pub fn strategy_text(stem: &str) -> String {
    std::fs::read_to_string(root().join(format!("strategies/{stem}.ems"))).unwrap()
}

pub fn v3_text() -> String {
    strategy_text(V3)
}

pub fn vehicle_of(stem: &str) -> Vehicle {
    let name = format!("vehicles/{stem}.ron");
    let text = std::fs::read_to_string(root().join(&name)).unwrap();
    Vehicle::parse(SourceFile::new(name, text)).unwrap()
}

pub fn sub(text: &str, from: &str, to: &str) -> String {
    assert!(text.contains(from), "the strategy no longer has `{from}`");
    text.replacen(from, to, 1)
}

/// Every number of the `data = …;` row of table `name` multiplied by `k`.
pub fn scale_table(text: &str, name: &str, k: f64) -> String {
    let t0 = text
        .find(&format!("table {name}("))
        .unwrap_or_else(|| panic!("no table {name}"));
    let d0 = t0 + text[t0..].find("data").unwrap();
    let d1 = d0 + text[d0..].find(';').unwrap();
    let mut scaled = String::new();
    let mut num = String::new();
    for c in text[d0..d1].chars().chain(std::iter::once(' ')) {
        if c.is_ascii_digit() || c == '.' {
            num.push(c);
        } else {
            if !num.is_empty() {
                write!(scaled, "{}", num.parse::<f64>().unwrap() * k).unwrap();
                num.clear();
            }
            scaled.push(c);
        }
    }
    scaled.pop();
    format!("{}{}{}", &text[..d0], scaled, &text[d1..])
}

/// V3 as shipped, with the five values the truth moves marked free.
pub fn marked() -> String {
    let t = v3_text();
    let t = sub(
        &t,
        "param e_cd_budget  : kWh  = 9.3 kWh;",
        "param e_cd_budget  : kWh  = 9.3 kWh fit in [4 kWh, 13 kWh];",
    );
    let t = sub(
        &t,
        "param soc_cs_aim   : %    = 13 %;",
        "param soc_cs_aim   : %    = 13 % fit in [8 %, 16 %];",
    );
    let t = sub(
        &t,
        "param k_hys        : 1    = 0.85;",
        "param k_hys        : 1    = 0.85 fit in [0.6, 0.98];",
    );
    let t = sub(
        &t,
        "table v_hyb_cs(trq: Nm) -> km/h {",
        "table v_hyb_cs(trq: Nm) -> km/h fit in [10 km/h, 120 km/h] {",
    );
    sub(
        &t,
        "table trq_lps(g: 1, trq: Nm) -> Nm {",
        "table trq_lps(g: 1, trq: Nm) -> Nm fit in [0 Nm, 150 Nm] {",
    )
}

/// [`marked`] with priors far from the truth's (and from V3's): the hybrid
/// threshold speeds × 1.3, the LPS torques halved, `k_hys` 0.95, the CD
/// budget 12 kWh, the CS aim 15 %.
pub fn far_marked() -> String {
    let t = scale_table(&scale_table(&marked(), "v_hyb_cs", 1.3), "trq_lps", 0.5);
    let t = sub(&t, "= 0.85 fit in [0.6, 0.98]", "= 0.95 fit in [0.6, 0.98]");
    let t = sub(
        &t,
        "= 9.3 kWh fit in [4 kWh, 13 kWh]",
        "= 12 kWh fit in [4 kWh, 13 kWh]",
    );
    sub(&t, "= 13 % fit in [8 %, 16 %]", "= 15 % fit in [8 %, 16 %]")
}

pub const V_HYB_PRIOR: [f64; 5] = [75.0, 62.0, 48.0, 32.0, 22.0];
pub const V_HYB_SCALE: f64 = 0.85;
pub const LPS_SCALE: f64 = 1.3;
pub const TRUE_E_CD_KWH: f64 = 8.0;
pub const TRUE_SOC_AIM_PCT: f64 = 11.0;
pub const TRUE_K_HYS: f64 = 0.8;

/// The truth: V3 with v_hyb_cs −15 %, trq_lps × 1.3, e_cd_budget 8 kWh,
/// soc_cs_aim 11 %, k_hys 0.8.
pub fn truth() -> String {
    let t = v3_text();
    let t = sub(&t, "= 9.3 kWh;", &format!("= {TRUE_E_CD_KWH} kWh;"));
    let t = sub(
        &t,
        "param soc_cs_aim   : %    = 13 %;",
        &format!("param soc_cs_aim   : %    = {TRUE_SOC_AIM_PCT} %;"),
    );
    let t = sub(&t, "= 0.85;", &format!("= {TRUE_K_HYS};"));
    let v: Vec<String> = V_HYB_PRIOR.iter().map(|x| format!("{}", x * V_HYB_SCALE)).collect();
    let t = sub(
        &t,
        "data = [75, 62, 48, 32, 22];",
        &format!("data = [{}];", v.join(", ")),
    );
    scale_table(&t, "trq_lps", LPS_SCALE)
}

pub struct Spec {
    pub name: &'static str,
    /// Bundled cycles driven one after the other.
    pub cycles: &'static [&'static str],
    pub soc0_pct: f64,
}

/// Four runs to fit on, two held out (different cycles and start SOC).
pub const FIT: [Spec; 4] = [
    Spec {
        name: "wltc_x2",
        cycles: &["wltc3b", "wltc3b"],
        soc0_pct: 90.0,
    },
    Spec {
        name: "nedc",
        cycles: &["nedc"],
        soc0_pct: 8.0,
    },
    Spec {
        name: "artemis_urban",
        cycles: &["artemis_urban"],
        soc0_pct: 9.0,
    },
    Spec {
        name: "artemis_motorway",
        cycles: &["artemis_motorway"],
        soc0_pct: 12.5,
    },
];
pub const HOLDOUT: [Spec; 2] = [
    Spec {
        name: "artemis_rural",
        cycles: &["artemis_rural"],
        soc0_pct: 12.0,
    },
    Spec {
        name: "us06",
        cycles: &["us06", "us06"],
        soc0_pct: 9.0,
    },
];

pub fn cycle_of(s: &Spec) -> emsc::cycle::Cycle {
    let mut t = Vec::new();
    let mut v = Vec::new();
    for name in s.cycles {
        let c = emsc::cycle::bundled(name).unwrap();
        let t0 = t.last().map(|x: &f64| x + 1.0).unwrap_or(0.0);
        t.extend(c.time_s.iter().map(|x| x + t0));
        v.extend(c.speed_mps.iter().copied());
    }
    emsc::cycle::Cycle::from_speed_trace(s.name, t, v)
}

pub fn setup(strategy: &str, dt: f64, soc0_pct: f64) -> Setup {
    setup_for(V3, strategy, dt, soc0_pct)
}

pub fn setup_for(stem: &str, strategy: &str, dt: f64, soc0_pct: f64) -> Setup {
    setup_with_vehicle(vehicle_of(stem), strategy, dt, soc0_pct)
}

pub fn setup_with_vehicle(vehicle: Vehicle, strategy: &str, dt: f64, soc0_pct: f64) -> Setup {
    let stem = std::path::Path::new(&vehicle.file.name)
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let opts = SetupOptions {
        dt_s: dt,
        plant: PlantOptions {
            soc0: Some(soc0_pct / 100.0),
            ..Default::default()
        },
        ..Default::default()
    };
    load(vehicle, SourceFile::new(format!("{stem}.ems"), strategy), &opts).unwrap_or_else(|e| panic!("{e:?}"))
}

/// Closed-loop CO2 (g) of `strategy` on `s`.
pub fn co2_g(strategy: &str, s: &Spec) -> f64 {
    co2_for(V3, strategy, s)
}

pub fn co2_for(stem: &str, strategy: &str, s: &Spec) -> f64 {
    let st = setup_for(stem, strategy, DT_TRUTH, s.soc0_pct);
    let cyc = cycle_of(s).resample(DT_TRUTH).unwrap();
    let r = simulate(&st.plant, &cyc, &mut st.controller(), &SimOptions::default());
    let c = r.trace.by_name("co2_rate_gps").unwrap();
    c.iter().sum::<f64>() * DT_TRUTH
}

/// The logged channels that carry noise (the first ones of the CSV).
const NOISY_CHANNELS: usize = 6;

pub const MAP: &str = r#"(dataset: "v3_truth", time: (column: "time_s", unit: "s"), align_max_lag_s: 0.0, channels: [
  (channel: speed, column: "speed_kmh", unit: "km/h"),
  (channel: engine_speed, column: "engine_speed_rpm", unit: "rpm"),
  (channel: soc, column: "soc_pct", unit: "%"),
  (channel: battery_current, column: "battery_current_a", unit: "A"),
  (channel: battery_voltage, column: "battery_voltage_v", unit: "V"),
  (channel: coolant_temp, column: "coolant_temp_c", unit: "degC"),
  (channel: fuel_rate, column: "fuel_rate_gps", unit: "g/s"),
])"#;

/// The truth driven over `s`, logged at 1 Hz (means over each second) with
/// noise (speed σ 0.2 km/h, current σ 1 A), imported through the column map.
/// The fuel rate is logged too: it gives the engine torque the replica's is
/// compared with.
pub fn measured(truth: &str, s: &Spec, seed: u64) -> Run {
    measured_for(V3, truth, s, seed)
}

pub fn measured_for(stem: &str, truth: &str, s: &Spec, seed: u64) -> Run {
    measured_with(vehicle_of(stem), truth, s, seed)
}

/// [`measured_for`] with the truth's own vehicle (e.g. one with a physical
/// effect the model's file lacks).
pub fn measured_with(vehicle: Vehicle, truth: &str, s: &Spec, seed: u64) -> Run {
    measured_logging(vehicle, truth, s, seed, false)
}

/// [`measured`] with the accelerator pedal logged too (the mean over each
/// second, like the other channels, without noise).
pub fn measured_with_pedal(truth: &str, s: &Spec, seed: u64) -> Run {
    measured_logging(vehicle_of(V3), truth, s, seed, true)
}

/// `EMSC_SEED_OFFSET=N` shifts every log's noise seed by N, to see how a
/// round trip's figures depend on the noise (docs/identify.md quotes the
/// offsets 1000, 2000 and 3000 beside the test's own 0).
fn seed_offset() -> u64 {
    std::env::var("EMSC_SEED_OFFSET")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0)
}

fn measured_logging(vehicle: Vehicle, truth: &str, s: &Spec, seed: u64, pedal: bool) -> Run {
    measured_logging_at(vehicle, truth, s, seed, pedal, DT_FIT)
}

/// [`measured_with`], imported onto the model step `dt`.
pub fn measured_with_at(vehicle: Vehicle, truth: &str, s: &Spec, seed: u64, dt: f64) -> Run {
    measured_logging_at(vehicle, truth, s, seed, false, dt)
}

fn measured_logging_at(vehicle: Vehicle, truth: &str, s: &Spec, seed: u64, pedal: bool, dt: f64) -> Run {
    let st = setup_with_vehicle(vehicle, truth, DT_TRUTH, s.soc0_pct);
    let cyc = cycle_of(s).resample(DT_TRUTH).unwrap();
    let r = simulate(&st.plant, &cyc, &mut st.controller(), &SimOptions::default());
    let tr = &r.trace;
    let mut cols = vec![
        "speed_kmh",
        "engine_speed_rpm",
        "soc_pct",
        "battery_current_a",
        "battery_voltage_v",
        "coolant_temp_c",
        "fuel_rate_gps",
    ];
    let mut noise = vec![0.2, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0];
    if pedal {
        cols.push("pedal");
        noise.push(0.0);
    }
    let data: Vec<&[f64]> = cols.iter().map(|c| tr.by_name(c).unwrap()).collect();
    let mut rng = Rng(seed + seed_offset());
    let mut csv = format!("time_s,{}\n", cols.join(","));
    let every = (1.0 / DT_TRUTH).round() as usize;
    let n = tr.by_name("time_s").unwrap().len();
    for k in (0..n).step_by(every) {
        write!(csv, "{}", k / every).unwrap();
        // A logger's 1 Hz value is the mean over the second around its time
        // stamp (a sample at the exact step would catch the strategy's
        // one-step torque transients at every cycle second, and bias every
        // integral of the current).
        let (a, b) = (k.saturating_sub(every / 2), (k + every / 2).min(n));
        for (i, (d, &sd)) in data.iter().zip(&noise).enumerate() {
            let mean = d[a..b].iter().sum::<f64>() / (b - a) as f64;
            // The fuel meter's own noise is left out (and draws nothing,
            // so the other channels keep their noise sequence).
            let z = if i < NOISY_CHANNELS { rng.n() } else { 0.0 };
            write!(csv, ",{:.4}", mean + sd * z).unwrap();
        }
        csv.push('\n');
    }
    let map_text = if pedal {
        MAP.replace(
            "\n])",
            "\n  (channel: accel_pedal, column: \"pedal\", unit: \"1\"),\n])",
        )
    } else {
        MAP.to_string()
    };
    let map = columns::parse("v3_truth.ron", &map_text).unwrap();
    import_text(s.name, &format!("{}.csv", s.name), &csv, &map, dt).unwrap()
}
