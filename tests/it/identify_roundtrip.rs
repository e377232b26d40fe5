//! Strategy identification, synthetic round trip (issue 11): the truth is
//! the V3 strategy with its calibration moved; "measured" is emsc's own
//! closed-loop output at 1 Hz with seeded noise, written as CSV and imported
//! through a column map (the path real logs take). `identify` starts from
//! the V3 file as shipped, with the moved values marked `fit`, fits on four
//! runs and is judged on two it never saw.
use emsc::diag::SourceFile;
use emsc::gap::columns;
use emsc::gap::import::{import_text, Run};
use emsc::identify::{self, search::Role, Input};
use emsc::setup::{load, Setup, SetupOptions, Vehicle};
use emsc::sim::{simulate, PlantOptions, SimOptions};
use std::fmt::Write;

const DT_TRUTH: f64 = 0.1;
const DT_FIT: f64 = 0.5;

/// Seeded normal noise (splitmix64 + Box-Muller).
struct Rng(u64);
impl Rng {
    fn u(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        ((z >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn n(&mut self) -> f64 {
        let (a, b) = (self.u(), self.u());
        (-2.0 * a.ln()).sqrt() * (2.0 * std::f64::consts::PI * b).cos()
    }
}

fn root() -> std::path::PathBuf {
    std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn v3_text() -> String {
    std::fs::read_to_string(root().join("strategies/v3_p2_phev.ems")).unwrap()
}

fn vehicle() -> Vehicle {
    let text = std::fs::read_to_string(root().join("vehicles/v3_p2_phev.ron")).unwrap();
    Vehicle::parse(SourceFile::new("vehicles/v3_p2_phev.ron", text)).unwrap()
}

fn sub(text: &str, from: &str, to: &str) -> String {
    assert!(text.contains(from), "V3 strategy no longer has `{from}`");
    text.replacen(from, to, 1)
}

/// V3 as shipped, with the five values the truth moves marked free.
fn marked() -> String {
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

const V_HYB_PRIOR: [f64; 5] = [75.0, 62.0, 48.0, 32.0, 22.0];
const V_HYB_SCALE: f64 = 0.85;
const LPS_SCALE: f64 = 1.3;
const TRUE_E_CD_KWH: f64 = 8.0;
const TRUE_SOC_AIM_PCT: f64 = 11.0;
const TRUE_K_HYS: f64 = 0.8;

/// The truth: V3 with v_hyb_cs −15 %, trq_lps × 1.3, e_cd_budget 8 kWh,
/// soc_cs_aim 11 %, k_hys 0.8.
fn truth() -> String {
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
    // Scale every LPS cell: the data rows are the lines of `[..]` after `trq_lps`.
    let (head, tail) = t.split_at(t.find("table trq_lps").unwrap());
    let end = tail.find("}").unwrap();
    let (table, rest) = tail.split_at(end);
    let (pre, data) = table.split_at(table.find("data").unwrap());
    let mut scaled = String::new();
    let mut num = String::new();
    for c in data.chars() {
        if c.is_ascii_digit() || c == '.' {
            num.push(c);
        } else {
            if !num.is_empty() {
                write!(scaled, "{}", num.parse::<f64>().unwrap() * LPS_SCALE).unwrap();
                num.clear();
            }
            scaled.push(c);
        }
    }
    format!("{head}{pre}{scaled}{rest}")
}

struct Spec {
    name: &'static str,
    /// Bundled cycles driven one after the other.
    cycles: &'static [&'static str],
    soc0_pct: f64,
}

/// Four runs to fit on, two held out (different cycles and start SOC).
const FIT: [Spec; 4] = [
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
const HOLDOUT: [Spec; 2] = [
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

fn cycle_of(s: &Spec) -> emsc::cycle::Cycle {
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

fn setup(strategy: &str, dt: f64, soc0_pct: f64) -> Setup {
    let opts = SetupOptions {
        dt_s: dt,
        plant: PlantOptions {
            soc0: Some(soc0_pct / 100.0),
            ..Default::default()
        },
        ..Default::default()
    };
    load(vehicle(), SourceFile::new("v3_p2_phev.ems", strategy), &opts).unwrap_or_else(|e| panic!("{e:?}"))
}

/// Closed-loop CO2 (g) of `strategy` on `s`.
fn co2_g(strategy: &str, s: &Spec) -> f64 {
    let st = setup(strategy, DT_TRUTH, s.soc0_pct);
    let cyc = cycle_of(s).resample(DT_TRUTH).unwrap();
    let r = simulate(&st.plant, &cyc, &mut st.controller(), &SimOptions::default());
    let c = r.trace.by_name("co2_rate_gps").unwrap();
    c.iter().sum::<f64>() * DT_TRUTH
}

const MAP: &str = r#"(dataset: "v3_truth", time: (column: "time_s", unit: "s"), align_max_lag_s: 0.0, channels: [
  (channel: speed, column: "speed_kmh", unit: "km/h"),
  (channel: engine_speed, column: "engine_speed_rpm", unit: "rpm"),
  (channel: soc, column: "soc_pct", unit: "%"),
  (channel: battery_current, column: "battery_current_a", unit: "A"),
  (channel: battery_voltage, column: "battery_voltage_v", unit: "V"),
  (channel: coolant_temp, column: "coolant_temp_c", unit: "degC"),
])"#;

/// The truth driven over `s`, logged at 1 Hz with noise (speed σ 0.2 km/h,
/// current σ 1 A), imported through the column map.
fn measured(truth: &str, s: &Spec, seed: u64) -> Run {
    let st = setup(truth, DT_TRUTH, s.soc0_pct);
    let cyc = cycle_of(s).resample(DT_TRUTH).unwrap();
    let r = simulate(&st.plant, &cyc, &mut st.controller(), &SimOptions::default());
    let tr = &r.trace;
    let cols = [
        "speed_kmh",
        "engine_speed_rpm",
        "soc_pct",
        "battery_current_a",
        "battery_voltage_v",
        "coolant_temp_c",
    ];
    let noise = [0.2, 0.0, 0.0, 1.0, 0.0, 0.0];
    let data: Vec<&[f64]> = cols.iter().map(|c| tr.by_name(c).unwrap()).collect();
    let mut rng = Rng(seed);
    let mut csv = format!("time_s,{}\n", cols.join(","));
    let every = (1.0 / DT_TRUTH).round() as usize;
    for k in (0..tr.by_name("time_s").unwrap().len()).step_by(every) {
        write!(csv, "{}", k / every).unwrap();
        for (d, sd) in data.iter().zip(noise) {
            write!(csv, ",{:.4}", d[k] + sd * rng.n()).unwrap();
        }
        csv.push('\n');
    }
    let map = columns::parse("v3_truth.ron", MAP).unwrap();
    import_text(s.name, &format!("{}.csv", s.name), &csv, &map, DT_FIT).unwrap()
}

fn value(r: &identify::Report, name: &str) -> f64 {
    r.values
        .iter()
        .find(|v| v.name == name)
        .unwrap_or_else(|| panic!("no value {name}"))
        .fitted
}

#[test]
fn v3_round_trip() {
    let truth = truth();
    let fit: Vec<Run> = FIT
        .iter()
        .enumerate()
        .map(|(i, s)| measured(&truth, s, 11 + i as u64))
        .collect();
    let hold: Vec<Run> = HOLDOUT
        .iter()
        .enumerate()
        .map(|(i, s)| measured(&truth, s, 101 + i as u64))
        .collect();
    let st = setup(&marked(), DT_FIT, 50.0);
    let found = identify::identify(&Input {
        setup: &st,
        fit: &fit,
        holdout: &hold,
        held_windows: &[],
    })
    .unwrap_or_else(|e| panic!("{e:?}"));
    let r = &found.report;
    for v in &r.values {
        eprintln!("{:<28} {:>8.3} -> {:>8.3} {:?}", v.name, v.prior, v.fitted, v.role);
    }
    eprintln!(
        "fit {:?}",
        (r.fit_prior.engine_on_agreement, r.fit_identified.engine_on_agreement)
    );
    let (hp, hi) = (
        r.holdout_prior.as_ref().unwrap(),
        r.holdout_identified.as_ref().unwrap(),
    );
    eprintln!(
        "holdout {:?} starts {:?} stops {:?}",
        (hp.engine_on_agreement, hi.engine_on_agreement),
        hi.starts,
        hi.stops
    );
    eprintln!("evaluations {}", r.evaluations);
    // The written file checks clean and carries the fitted values.
    let out = setup(&found.text, DT_FIT, 50.0);
    assert!(out
        .compiled
        .warnings
        .iter()
        .all(|w| w.severity != emsc::diag::Severity::Error));
    assert!(found.text.starts_with(identify::emit::MARK));
    // Held out: engine-on agreement ≥ 98 % away from starts and stops, and
    // the timing of starts and stops within 1 s (median).
    assert!(
        hi.engine_on_agreement >= 0.98,
        "held-out agreement {}",
        hi.engine_on_agreement
    );
    assert!(hi.engine_on_agreement > hp.engine_on_agreement + 0.05);
    assert!(hi.starts.median_abs_s.unwrap() <= 1.0 && hi.stops.median_abs_s.unwrap() <= 1.0);
    // Most logged starts have a replica start within ±10 s.
    assert!(hi.starts.matched * 5 >= hi.starts.logged * 4, "{:?}", hi.starts);
    // The values the runs determine, within 5 % of the truth: the CD energy
    // budget (the double WLTC crosses it with SOC below the CS ceiling), the
    // CS SOC aim and the hybrid threshold speed at 500 N·m (most starts).
    let e_cd = value(r, "e_cd_budget");
    assert!((e_cd / TRUE_E_CD_KWH - 1.0).abs() <= 0.05, "e_cd_budget {e_cd}");
    let aim = value(r, "soc_cs_aim");
    assert!((aim / TRUE_SOC_AIM_PCT - 1.0).abs() <= 0.05, "soc_cs_aim {aim}");
    let v500 = value(r, "v_hyb_cs[trq=500]");
    assert!(
        (v500 / (62.0 * V_HYB_SCALE) - 1.0).abs() <= 0.05,
        "v_hyb_cs at 500 N·m: {v500}"
    );
    // Cells the runs never reach keep their prior and say so.
    let first_gear = r.values.iter().filter(|v| v.name.starts_with("trq_lps[g=1,"));
    for v in first_gear {
        assert_eq!((v.role, v.fitted), (Role::Unidentified, v.prior), "{}", v.name);
    }
    // Closed-loop CO2 of the identified strategy against the truth's on the held-out runs.
    for s in &HOLDOUT {
        let (a, b, p) = (co2_g(&found.text, s), co2_g(&truth, s), co2_g(&marked(), s));
        eprintln!(
            "{}: CO2 identified {a:.1} g, truth {b:.1} g ({:+.2} %; prior {:+.2} %)",
            s.name,
            100.0 * (a / b - 1.0),
            100.0 * (p / b - 1.0)
        );
        assert!(
            (a / b - 1.0).abs() <= 0.01,
            "{}: CO2 {a:.1} g against the truth's {b:.1} g",
            s.name
        );
    }
}
