//! Acceptance tests of the drive-cycle module (`emsc::cycle`).
//!
//! Reference figures: `cycles/README.md` (sanity table, trapezoidal
//! integration of the 1 Hz samples) and `docs/cycles.md` ("Reference figures of the study's cycles"). Only files inside the
//! repository are read.

use emsc::cycle::{
    self, bundled, bundled_names, constant_speed, load, nedc, parse_csv, Cycle, CycleError, SampledCycle, KMH_PER_MPS,
};

const NEDC_REFERENCE: &str = include_str!("../data/cycles/nedc_reference.csv");

fn km(m: f64) -> f64 {
    m / 1000.0
}

fn kmh(mps: f64) -> f64 {
    mps * KMH_PER_MPS
}

fn assert_rel(what: &str, got: f64, want: f64, rel: f64) {
    let err = (got - want).abs() / want.abs();
    assert!(
        err <= rel,
        "{what}: got {got}, want {want} (rel. error {err:.2e} > {rel:.1e})"
    );
}

// ---------------------------------------------------------------- NEDC

#[test]
fn nedc_totals() {
    let c = bundled("nedc").unwrap();
    assert_eq!(c.duration_s(), 1180.0);
    assert_eq!(c.len(), 1181);
    assert_rel("NEDC distance km", km(c.distance_m()), 11.03, 0.002);
    assert!((km(c.distance_m()) - 11.013).abs() < 0.0005, "{}", km(c.distance_m()));
    assert!((kmh(c.max_speed_mps()) - 120.0).abs() < 1e-9);
    assert_rel("NEDC mean km/h", kmh(c.mean_speed_mps()), 33.6, 0.002);
    let names: Vec<_> = c.phases.iter().map(|p| (p.name.as_str(), p.start_s, p.end_s)).collect();
    assert_eq!(names, [("UDC", 0.0, 780.0), ("EUDC", 780.0, 1180.0)]);
    // The UDC is four identical ECE-15 cycles.
    for k in 1..4 {
        for t in 0..195 {
            assert_eq!(c.speed_mps[t], c.speed_mps[t + 195 * k], "t {t}, repeat {k}");
        }
    }
    let d = c.phase_distances_m();
    // R83 theoretical distances: 4 × 1.013 km and 6.955 km.
    assert_rel("UDC km", km(d[0]), 4.0 * 1.013, 0.005);
    assert_rel("EUDC km", km(d[1]), 6.955, 0.005);
}

/// (t_s, v_kmh) of the reference file.
fn nedc_reference() -> Vec<(f64, f64)> {
    let c = parse_csv("nedc_reference.csv", NEDC_REFERENCE).unwrap();
    c.time_s.iter().zip(&c.speed_mps).map(|(t, v)| (*t, kmh(*v))).collect()
}

/// The builder reproduces the reference sample for sample at 1 Hz.
///
/// The reference (PyPI `wltp` package) prints speeds with 4 decimals and
/// its ramps carry rounding/accumulation errors of up to 3.3e-4 km/h (3.333
/// for 10/3, 32.7776 for 32.7778, 87.9999 for 88), so agreement to 1e-9
/// km/h is required at every regulation breakpoint and on every idle or
/// steady-speed sample, and to the printed precision (5e-4 km/h) on ramps.
#[test]
fn nedc_builder_matches_reference_sample_for_sample() {
    let built = bundled("nedc").unwrap();
    let reference = nedc_reference();
    assert_eq!(reference.len(), built.len());
    let bp_times: Vec<f64> = nedc::breakpoints().iter().map(|p| p.0).collect();
    let v: Vec<f64> = built.speed_mps.iter().map(|v| kmh(*v)).collect();
    let (mut strict, mut max_diff) = (0, 0.0f64);
    for (k, (t_ref, v_ref)) in reference.iter().enumerate() {
        assert_eq!(built.time_s[k], *t_ref);
        let diff = (v[k] - v_ref).abs();
        max_diff = max_diff.max(diff);
        let flat = k > 0 && k + 1 < v.len() && v[k - 1] == v[k] && v[k + 1] == v[k];
        if flat || bp_times.contains(t_ref) {
            strict += 1;
            assert!(diff <= 1e-9, "t = {t_ref} s: built {}, reference {v_ref}", v[k]);
        } else {
            assert!(diff <= 5e-4, "t = {t_ref} s: built {}, reference {v_ref}", v[k]);
        }
    }
    assert!(strict > 700, "only {strict} strictly checked samples");
    assert!(max_diff < 3.4e-4, "max diff {max_diff}");
}

#[test]
fn nedc_every_regulation_breakpoint_matches_reference() {
    let reference = nedc_reference();
    let bp = nedc::breakpoints();
    // 4 × 25 ECE-15 operations + 21 EUDC operations, plus the start point.
    assert_eq!(bp.len(), 4 * nedc::ECE15.len() + nedc::EUDC.len() + 1);
    for (t, v) in &bp {
        let (t_ref, v_ref) = reference[*t as usize];
        assert_eq!(t_ref, *t);
        assert!(
            (v - v_ref).abs() <= 1e-9,
            "breakpoint t = {t}: {v} vs reference {v_ref}"
        );
        assert!((nedc::speed_kmh_at(*t) - v).abs() <= 1e-12);
    }
    // Spot checks against the R83 tables.
    let at = |t: f64| bp.iter().find(|p| p.0 == t).map(|p| p.1);
    assert_eq!(at(11.0), Some(0.0));
    assert_eq!(at(15.0), Some(15.0));
    assert_eq!(at(61.0), Some(32.0));
    assert_eq!(at(143.0), Some(50.0));
    assert_eq!(at(178.0), Some(32.0));
    assert_eq!(at(780.0 + 61.0), Some(70.0));
    assert_eq!(at(780.0 + 286.0), Some(100.0));
    assert_eq!(at(780.0 + 346.0), Some(120.0));
    assert_eq!(at(780.0 + 380.0), Some(0.0));
}

// ---------------------------------------------------------------- WLTC

#[test]
fn wltc3b_totals_and_phases() {
    let c = bundled("wltc3b").unwrap();
    assert_eq!(c.duration_s(), 1800.0);
    assert_rel("WLTC 3b km", km(c.distance_m()), 23.27, 0.002);
    assert!((kmh(c.max_speed_mps()) - 131.3).abs() < 1e-6);
    assert_rel("WLTC 3b mean km/h", kmh(c.mean_speed_mps()), 46.5, 0.002);
    let want = [
        ("Low", 0.0, 589.0, 3.095),
        ("Medium", 589.0, 1022.0, 4.756),
        ("High", 1022.0, 1477.0, 7.162),
        ("Extra-high", 1477.0, 1800.0, 8.254),
    ];
    assert_eq!(c.phases.len(), 4);
    let d = c.phase_distances_m();
    for ((p, d), (name, a, b, dist)) in c.phases.iter().zip(&d).zip(want) {
        assert_eq!((p.name.as_str(), p.start_s, p.end_s), (name, a, b));
        assert_rel(name, km(*d), dist, 0.002);
    }
    let durations: Vec<f64> = c.phases.iter().map(|p| p.duration_s()).collect();
    assert_eq!(durations, [589.0, 433.0, 455.0, 323.0]);
    // Each phase boundary is a standstill.
    for p in &c.phases {
        assert_eq!(c.speed_at(p.end_s), 0.0);
    }
    // `wltc` is an alias of class 3b.
    assert_eq!(bundled("WLTC").unwrap().speed_mps, c.speed_mps);
}

#[test]
fn wltc3a_and_class2() {
    let a = bundled("wltc3a").unwrap();
    assert_eq!(a.duration_s(), 1800.0);
    assert_rel("WLTC 3a km", km(a.distance_m()), 23.194, 0.001);
    let c2 = bundled("wltc2").unwrap();
    assert_rel("WLTC 2 km", km(c2.distance_m()), 22.649, 0.001);
    for c in [&a, &c2] {
        let names: Vec<_> = c.phases.iter().map(|p| p.name.as_str()).collect();
        assert_eq!(names, ["Low", "Medium", "High", "Extra-high"]);
        for p in &c.phases {
            assert_eq!(c.speed_at(p.end_s), 0.0);
        }
    }
}

/// GTR 15: class 1 is Low1 + Medium1 + Low1 (1611 s).
#[test]
fn wltc_class1_is_low_medium_low() {
    let c = bundled("wltc1").unwrap();
    assert_eq!(c.duration_s(), 1611.0);
    let p: Vec<_> = c.phases.iter().map(|p| (p.name.as_str(), p.start_s, p.end_s)).collect();
    assert_eq!(
        p,
        [("Low", 0.0, 589.0), ("Medium", 589.0, 1022.0), ("Low", 1022.0, 1611.0)]
    );
    let d = c.phase_distances_m();
    assert!((d[0] - d[2]).abs() < 1e-9);
    // The first 1022 s are the data file (README: 8.098 km, max 64.4 km/h).
    assert!((km(d[0] + d[1]) - 8.098).abs() < 0.0005);
    assert!((km(d[0]) - 3.330).abs() < 0.001, "{}", km(d[0]));
    assert!((kmh(c.max_speed_mps()) - 64.4).abs() < 1e-6);
    for k in 0..=589 {
        assert_eq!(c.speed_at(k as f64), c.speed_at(1022.0 + k as f64));
    }
}

// ---------------------------------------------------------------- sanity table

/// (name, duration s, distance km, max km/h) from the README sanity table.
const SANITY: &[(&str, f64, f64, f64)] = &[
    ("nedc", 1180.0, 11.013, 120.0),
    ("wltc3b", 1800.0, 23.266, 131.3),
    ("wltc3a", 1800.0, 23.194, 131.3),
    ("wltc2", 1800.0, 22.649, 123.1),
    ("udds", 1369.0, 11.990, 91.25),
    ("hwfet", 765.0, 16.507, 96.4),
    ("us06", 600.0, 12.888, 129.2),
    ("ftp75", 1874.0, 17.770, 91.25),
    ("artemis_urban", 993.0, 4.870, 57.7),
    ("artemis_rural", 1081.0, 17.272, 111.5),
    ("artemis_motorway150", 1067.0, 29.545, 150.4),
    ("artemis_motorway", 1067.0, 28.736, 131.8),
    ("nrel2vail", 5681.1, 139.72, 117.83),
    ("vail2nrel", 5905.63, 139.291, 121.74),
];

#[test]
fn bundled_cycles_match_readme_sanity_table() {
    for &(name, dur, dist, vmax) in SANITY {
        let c = bundled(name).unwrap();
        c.validate().unwrap();
        assert!(
            (c.duration_s() - dur).abs() < 0.01,
            "{name}: duration {}",
            c.duration_s()
        );
        assert!(
            (km(c.distance_m()) - dist).abs() < 0.0006 * dist.max(1.0),
            "{name}: {} km",
            km(c.distance_m())
        );
        assert!(
            (kmh(c.max_speed_mps()) - vmax).abs() < 0.05,
            "{name}: max {}",
            kmh(c.max_speed_mps())
        );
        assert_eq!(c.time_s[0], 0.0, "{name}");
    }
    // Every bundled name is covered (wltc1 by its own test).
    for n in bundled_names() {
        assert!(
            *n == "wltc1" || SANITY.iter().any(|s| s.0 == *n),
            "{n} not in the table"
        );
    }
}

#[test]
fn udds_and_ftp75_bags() {
    let u = bundled("udds").unwrap();
    let p: Vec<_> = u.phases.iter().map(|p| (p.name.as_str(), p.end_s)).collect();
    assert_eq!(p, [("bag 1", 505.0), ("bag 2", 1369.0)]);
    let f = bundled("FTP-75").unwrap();
    let p: Vec<_> = f.phases.iter().map(|p| (p.name.as_str(), p.end_s)).collect();
    assert_eq!(p, [("bag 1", 505.0), ("bag 2", 1369.0), ("bag 3", 1874.0)]);
    let (du, df) = (u.phase_distances_m(), f.phase_distances_m());
    assert!((df[0] - df[2]).abs() < 1e-6, "bag 3 repeats bag 1");
    assert!((du[0] - df[0]).abs() < 1e-9 && (du[1] - df[1]).abs() < 1e-9);
    for n in ["hwfet", "us06", "artemis_urban", "nrel2vail"] {
        assert_eq!(bundled(n).unwrap().phases.len(), 1, "{n}");
    }
}

#[test]
fn routes_carry_grade_from_elevation() {
    for n in ["nrel2vail", "vail2nrel"] {
        let c = bundled(n).unwrap();
        let max = c.grade_rad.iter().fold(0.0f64, |m, g| m.max(g.abs()));
        assert!(max > 0.03 && max <= 0.3f64.atan() + 1e-12, "{n}: max grade {max}");
        // The integral of the grade over distance gives back the climb:
        // nrel2vail ends ≈ 806 m higher (1713 → 2519 m), vail2nrel ≈ 798 m lower.
        let mut climb = 0.0;
        for i in 1..c.len() {
            let ds = 0.5 * (c.speed_mps[i] + c.speed_mps[i - 1]) * (c.time_s[i] - c.time_s[i - 1]);
            climb += 0.5 * (c.grade_rad[i].tan() + c.grade_rad[i - 1].tan()) * ds;
        }
        let want = if n == "nrel2vail" { 806.0 } else { -798.0 };
        assert!((climb - want).abs() < 60.0, "{n}: climb {climb} m");
    }
}

#[test]
fn names_are_case_insensitive_with_aliases() {
    assert_eq!(bundled("NEDC").unwrap().name, "nedc");
    assert_eq!(bundled("Artemis_Motorway").unwrap().name, "artemis_motorway");
    assert_eq!(
        bundled("artemis_motorway").unwrap().speed_mps,
        parse_csv("x", include_str!("../../cycles/artemis_motorway130.csv"))
            .unwrap()
            .speed_mps
    );
    assert_eq!(bundled("wltc_class3a").unwrap().name, "wltc3a");
    assert_eq!(bundled_names().len(), 15);
}

#[test]
fn unknown_name_lists_known_and_suggests() {
    let e = bundled("wltc3x").unwrap_err();
    assert!(matches!(e, CycleError::UnknownCycle { .. }));
    let msg = e.to_string();
    assert!(msg.contains("wltc3x"), "{msg}");
    assert!(msg.contains("did you mean `wltc3"), "{msg}");
    let help = miette::Diagnostic::help(&e).unwrap().to_string();
    for n in bundled_names() {
        assert!(help.contains(n), "{help}");
    }
    let e = bundled("nedcc").unwrap_err().to_string();
    assert!(e.contains("did you mean `nedc`"), "{e}");
    assert!(!bundled("zzzzzzzzzz").unwrap_err().to_string().contains("did you mean"));
}

// ---------------------------------------------------------------- resampling

fn check_sampled(c: &Cycle, s: &SampledCycle, dt: f64) {
    let name = &c.name;
    let want_n = (c.duration_s() / dt + 1e-9).floor() as usize + 1;
    assert_eq!(s.n, want_n, "{name} dt {dt}");
    for v in [
        s.v_mps.len(),
        s.a_mps2.len(),
        s.grade_rad.len(),
        s.gear.len(),
        s.phase.len(),
    ] {
        assert_eq!(v, s.n);
    }
    // Distance within 0.1 % (the grid stops at (n-1)·dt ≤ duration).
    assert_rel(
        &format!("{name} dt {dt} distance"),
        s.distance_m(),
        c.distance_m(),
        1e-3,
    );
    // Acceleration consistent with speed.
    for k in 0..s.n - 1 {
        let v_next = s.v_mps[k] + s.a_mps2[k] * dt;
        assert!((v_next - s.v_mps[k + 1]).abs() < 1e-9, "{name} dt {dt} k {k}");
    }
    assert_eq!(s.a_mps2[s.n - 1], 0.0);
    // Speeds on the grid equal the interpolated trace.
    for k in (0..s.n).step_by(97) {
        assert!((s.v_mps[k] - c.speed_at(k as f64 * dt)).abs() < 1e-9);
    }
    // Phase index monotone, covering, consistent with the phase intervals.
    assert_eq!(s.phase[0], 0);
    assert_eq!(usize::from(s.phase[s.n - 1]), c.phases.len() - 1, "{name} dt {dt}");
    assert!(s.phase.windows(2).all(|w| w[1] == w[0] || w[1] == w[0] + 1), "{name}");
    for k in 0..s.n {
        let p = &c.phases[usize::from(s.phase[k])];
        let t = s.time_s(k);
        assert!(t >= p.start_s - 1e-6 && t <= p.end_s + 1e-6, "{name} t {t} in {p:?}");
    }
    assert_eq!(s.phases, c.phases);
    assert_eq!(s.dt_s, dt);
}

#[test]
fn resampling_preserves_distance_and_consistency() {
    for n in bundled_names() {
        let c = bundled(n).unwrap();
        for dt in [1.0, 0.1, 0.05, 0.01] {
            let s = c.resample(dt).unwrap();
            check_sampled(&c, &s, dt);
            // Every phase of positive length gets samples.
            for (i, p) in c.phases.iter().enumerate() {
                if p.duration_s() > dt {
                    assert!(s.phase.contains(&(i as u16)), "{n} dt {dt} phase {i}");
                }
            }
        }
    }
}

#[test]
fn resample_exact_on_1hz_grid() {
    let c = bundled("wltc3b").unwrap();
    let s = c.resample(1.0).unwrap();
    assert_eq!(s.n, 1801);
    assert_eq!(s.v_mps, c.speed_mps);
    assert!((s.distance_m() - c.distance_m()).abs() < 1e-6);
    let s = c.resample(0.1).unwrap();
    assert_eq!(s.n, 18001);
    assert!((s.distance_m() - c.distance_m()).abs() < 1e-6);
    let ph: Vec<u16> = [0.0, 588.9, 589.0, 1021.9, 1022.0, 1477.0, 1800.0]
        .iter()
        .map(|t| s.phase[(t / 0.1f64).round() as usize])
        .collect();
    assert_eq!(ph, [0, 0, 1, 1, 2, 3, 3]);
}

#[test]
fn dt_out_of_range_is_rejected() {
    let c = bundled("nedc").unwrap();
    for dt in [0.0, -0.1, f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 10.01, 1e9] {
        let e = c.resample(dt).unwrap_err();
        assert!(matches!(e, CycleError::DtOutOfRange { .. }), "{dt}: {e}");
        assert!(e.to_string().contains("dt"), "{e}");
    }
    for dt in [0.001, 0.01, 0.5, 1.0, 2.0, 10.0] {
        c.resample(dt).unwrap();
    }
}

#[test]
fn resample_rejects_invalid_hand_built_cycle() {
    let mut c = constant_speed("c", 10.0, 100.0, 5.0);
    c.grade_rad.pop();
    let e = c.resample(0.1).unwrap_err();
    assert!(matches!(e, CycleError::Invalid { .. }), "{e}");
    let mut c = constant_speed("c", 10.0, 100.0, 5.0);
    c.speed_mps[1] = -1.0;
    assert!(c.resample(0.1).is_err());
}

// ---------------------------------------------------------------- CSV import

#[test]
fn csv_bad_number_mentions_line_and_column() {
    let text = "time_s,speed_kmh\n0,0\n1,abc\n";
    let e = parse_csv("my.csv", text).unwrap_err();
    let msg = e.to_string();
    assert!(matches!(e, CycleError::BadValue { line: 3, col_no: 2, .. }), "{e:?}");
    assert!(msg.contains("my.csv"), "{msg}");
    assert!(msg.contains("line 3"), "{msg}");
    assert!(msg.contains("expected a number in column `speed_kmh`"), "{msg}");
    assert!(msg.contains("found `abc`"), "{msg}");
    let e = parse_csv("t.csv", "time_s,speed_kmh\n0,0\nx1,5\n")
        .unwrap_err()
        .to_string();
    assert!(e.contains("column `time_s` (column 1)") && e.contains("line 3"), "{e}");
    let e = parse_csv("t.csv", "time_s,speed_kmh\n0,0\n1,NaN\n")
        .unwrap_err()
        .to_string();
    assert!(e.contains("finite"), "{e}");
}

#[test]
fn csv_missing_column_lists_header() {
    let e = parse_csv("a.csv", "time_s,velocity\n0,0\n1,1\n").unwrap_err();
    let msg = e.to_string();
    assert!(
        matches!(
            e,
            CycleError::MissingColumn {
                column: "speed_kmh",
                ..
            }
        ),
        "{msg}"
    );
    assert!(msg.contains("`time_s`, `velocity`"), "{msg}");
    let e = parse_csv("a.csv", "clock,speed_kmh\n0,0\n1,1\n")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("missing required column `time_s`") && e.contains("`clock`"),
        "{e}"
    );
}

#[test]
fn csv_time_must_increase() {
    let e = parse_csv("b.csv", "time_s,speed_kmh\n0,0\n1,5\n1,6\n2,0\n").unwrap_err();
    assert!(matches!(e, CycleError::NonIncreasingTime { line: 4, .. }), "{e:?}");
    assert!(e.to_string().contains("line 4"), "{e}");
    let e = parse_csv("b.csv", "time_s,speed_kmh\n0,0\n2,5\n1,6\n").unwrap_err();
    assert!(matches!(e, CycleError::NonIncreasingTime { line: 4, .. }), "{e:?}");
}

#[test]
fn csv_other_errors() {
    let e = parse_csv("n.csv", "time_s,speed_kmh\n0,0\n1,-3\n").unwrap_err();
    assert!(matches!(e, CycleError::NegativeSpeed { line: 3, .. }), "{e:?}");
    assert!(e.to_string().contains("negative"), "{e}");
    let e = parse_csv("f.csv", "time_s,speed_kmh\n0,0\n").unwrap_err();
    assert!(matches!(e, CycleError::TooFewRows { found: 1, .. }), "{e:?}");
    let e = parse_csv("f.csv", "time_s,speed_kmh\n").unwrap_err();
    assert!(matches!(e, CycleError::TooFewRows { found: 0, .. }), "{e:?}");
    let e = parse_csv("e.csv", "\n\n# only a comment\n").unwrap_err();
    assert!(matches!(e, CycleError::Empty { .. }), "{e:?}");
    let e = parse_csv("s.csv", "time_s,speed_kmh,gear\n0,0,1\n1,5\n").unwrap_err();
    assert!(matches!(e, CycleError::ShortRow { line: 3, col_no: 3, .. }), "{e:?}");
    let e = parse_csv("g.csv", "time_s,speed_kmh,gear\n0,0,1\n1,5,2.5\n")
        .unwrap_err()
        .to_string();
    assert!(e.contains("gear") && e.contains("line 3") && e.contains("2.5"), "{e}");
    let long = "x".repeat(500);
    let e = parse_csv("l.csv", &format!("time_s,speed_kmh\n0,{long}\n"))
        .unwrap_err()
        .to_string();
    assert!(e.len() < 300, "{e}");
}

#[test]
fn csv_header_aliases_units_and_extra_columns() {
    let a = parse_csv("a", "Time,Speed,comment\n0,0,start\n10,36,\n20,36,end\n").unwrap();
    let b = parse_csv("b", "t_s,speed_mps\n0,0\n10,10\n20,10\n").unwrap();
    let c = parse_csv("c", "time_s,v_kmh\r\n100,0\r\n110,36\r\n120,36\r\n").unwrap();
    for x in [&a, &b, &c] {
        assert_eq!(x.time_s, vec![0.0, 10.0, 20.0]);
        assert!((x.speed_mps[1] - 10.0).abs() < 1e-12);
        assert_eq!(x.grade_rad, vec![0.0; 3]);
        assert!(x.gear.is_none());
        assert_eq!(x.phases.len(), 1);
        assert_eq!(x.phases[0].end_s, 20.0);
        assert!((x.distance_m() - 150.0).abs() < 1e-9);
    }
}

#[test]
fn csv_grade_columns() {
    let c = parse_csv("p", "time_s,speed_kmh,grade_pct\n0,0,5\n1,10,-100\n").unwrap();
    assert!((c.grade_rad[0] - 0.05f64.atan()).abs() < 1e-15);
    assert!((c.grade_rad[1] + std::f64::consts::FRAC_PI_4).abs() < 1e-15);
    let c = parse_csv("r", "time_s,speed_kmh,grade_rad\n0,0,0.01\n1,10,-0.02\n").unwrap();
    assert_eq!(c.grade_rad, vec![0.01, -0.02]);
    assert!(parse_csv("r", "time_s,speed_kmh,grade_rad\n0,0,2\n1,10,0\n").is_err());
}

/// A synthetic 5 % constant slope, irregular steps and a stop: the derived
/// grade is atan(0.05) ≈ 0.04996 rad everywhere.
#[test]
fn grade_from_elevation_constant_slope() {
    let mut text = String::from("time_s,speed_kmh,elevation_m\n");
    let (mut t, mut s) = (3.0f64, 0.0f64);
    let mut v_prev = 0.0;
    let mut i = 0;
    while t < 600.0 {
        let v_kmh = if (200.0..260.0).contains(&t) || t < 5.0 {
            0.0
        } else {
            54.0
        };
        let v = v_kmh / 3.6;
        let dt = [0.5, 1.0, 2.0, 1.5][i % 4];
        if i > 0 {
            s += 0.5 * (v + v_prev) * dt;
        }
        text.push_str(&format!("{t},{v_kmh},{}\n", 1500.0 + 0.05 * s));
        v_prev = v;
        t += [0.5, 1.0, 2.0, 1.5][(i + 1) % 4];
        i += 1;
    }
    let c = parse_csv("slope", &text).unwrap();
    assert_eq!(c.time_s[0], 0.0);
    let want = 0.05f64.atan();
    assert!((want - 0.04996).abs() < 1e-5);
    for (k, g) in c.grade_rad.iter().enumerate() {
        assert!((g - want).abs() < 1e-6, "sample {k}: {g}");
    }
    let s = c.resample(0.1).unwrap();
    assert!(s.grade_rad.iter().all(|g| (g - want).abs() < 1e-6));
    // altitude_m works the same.
    let alt = text.replacen("elevation_m", "altitude_m", 1);
    assert_eq!(parse_csv("slope", &alt).unwrap().grade_rad, c.grade_rad);
}

#[test]
fn grade_from_noisy_elevation_is_smoothed_and_clamped() {
    // 10 m/s, a 3 % slope with ±0.5 m altimeter noise every second.
    let mut text = String::from("time_s,speed_mps,elevation_m\n");
    for i in 0..1000 {
        let noise = if i % 2 == 0 { 0.5 } else { -0.5 };
        text.push_str(&format!("{i},10,{}\n", 0.03 * 10.0 * f64::from(i) + noise));
    }
    let c = parse_csv("noisy", &text).unwrap();
    for g in &c.grade_rad[10..990] {
        assert!((g.tan() - 0.03).abs() < 0.002, "{g}");
    }
    // A cliff is clamped to 30 %.
    let c = parse_csv(
        "cliff",
        "time_s,speed_mps,elevation_m\n0,10,0\n1,10,0\n2,10,500\n3,10,500\n",
    )
    .unwrap();
    assert!(c.grade_rad.iter().all(|g| g.abs() <= 0.3f64.atan() + 1e-12));
    assert!(c.grade_rad.iter().any(|g| (g - 0.3f64.atan()).abs() < 1e-12));
}

#[test]
fn gear_column_sample_and_hold() {
    let text = "time_s,speed_kmh,gear\n0,0,0\n2,10,1\n5,25,2\n6,30,3\n10,0,0\n";
    let c = parse_csv("g", text).unwrap();
    assert_eq!(c.gear.as_deref(), Some(&[0, 1, 2, 3, 0][..]));
    let s = c.resample(0.1).unwrap();
    for k in 0..s.n {
        let t = s.time_s(k);
        let want = if t < 2.0 - 1e-9 {
            0
        } else if t < 5.0 - 1e-9 {
            1
        } else if t < 6.0 - 1e-9 {
            2
        } else if t < 10.0 - 1e-9 {
            3
        } else {
            0
        };
        assert_eq!(s.gear[k], want, "t = {t}");
    }
    // No gear column: zeros.
    assert!(bundled("nedc")
        .unwrap()
        .resample(0.5)
        .unwrap()
        .gear
        .iter()
        .all(|g| *g == 0));
}

#[test]
fn phase_column() {
    let text = "time_s,speed_kmh,phase\n0,0,urban\n10,50,urban\n20,50,\"rural, hilly\"\n30,80,rural\n40,0,rural\n";
    let c = parse_csv("p", text).unwrap();
    let p: Vec<_> = c.phases.iter().map(|p| (p.name.as_str(), p.start_s, p.end_s)).collect();
    assert_eq!(
        p,
        [
            ("urban", 0.0, 20.0),
            ("rural, hilly", 20.0, 30.0),
            ("rural", 30.0, 40.0)
        ]
    );
    let s = c.resample(1.0).unwrap();
    assert_eq!(&s.phase[..], &[vec![0u16; 20], vec![1; 10], vec![2; 11]].concat()[..]);
}

// ---------------------------------------------------------------- load, constant speed

#[test]
fn load_bundled_or_file() {
    assert_eq!(load("wltc").unwrap().name, "wltc3b");
    let dir = std::env::temp_dir().join(format!("emsc-cycles-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("mine.csv");
    std::fs::write(&path, "time_s,speed_kmh\n0,0\n10,36\n").unwrap();
    let c = load(path.to_str().unwrap()).unwrap();
    assert_eq!(c.duration_s(), 10.0);
    assert!((c.distance_m() - 50.0).abs() < 1e-9);
    let missing = dir.join("nope.csv");
    let e = load(missing.to_str().unwrap()).unwrap_err();
    assert!(matches!(e, CycleError::Io { .. }), "{e:?}");
    assert!(e.to_string().contains("nope.csv"), "{e}");
    let e = load("wltc4").unwrap_err();
    assert!(matches!(e, CycleError::UnknownCycle { .. }), "{e:?}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn constant_speed_cycle() {
    let c = constant_speed("cruise", 25.0, 300.0, 10.0);
    c.validate().unwrap();
    assert_eq!(c.duration_s(), 300.0);
    assert_eq!(c.max_speed_mps(), 25.0);
    assert!((c.distance_m() - (125.0 + 25.0 * 290.0)).abs() < 1e-9);
    let s = c.resample(0.01).unwrap();
    assert!((s.a_mps2[0] - 2.5).abs() < 1e-9);
    assert!(s.a_mps2[2000..].iter().all(|a| a.abs() < 1e-9));
    assert!((s.v_mps[500] - 12.5).abs() < 1e-9);
    let hold = constant_speed("hold", 20.0, 60.0, 0.0);
    assert!(hold.resample(0.1).unwrap().v_mps.iter().all(|v| *v == 20.0));
}

// ---------------------------------------------------------------- never panic

/// Parsing anything either fails with an error or gives a valid cycle that
/// can be resampled.
fn exercise(text: &str) {
    if let Ok(c) = parse_csv("fuzz", text) {
        c.validate().unwrap();
        let _ = c.resample(0.5);
        let _ = c.distance_m() + c.max_speed_mps() + c.mean_speed_mps();
        let _ = c.phase_distances_m();
    }
}

#[test]
fn garbage_never_panics() {
    let cases = [
        "",
        "\u{feff}",
        ",",
        ",,,\n,,,",
        "\"",
        "\"\"\"\n\"",
        "time_s\n0\n1\n",
        "speed_kmh\n0\n",
        "time_s,speed_kmh\n,\n,\n",
        "time_s,speed_kmh\n0,0\n1e308,1\n-1e308,1\n",
        "time_s,speed_kmh\n-1e308,0\n1e308,1\n",
        "time_s,speed_kmh\n0,1e308\n1,1e308\n",
        "time_s,speed_kmh,elevation_m\n0,0,1e308\n1,1,-1e308\n2,0,0\n",
        "time_s,speed_kmh,elevation_m\n0,0,0\n1e-300,1e-300,5\n",
        "time_s,speed_kmh,gear\n0,0,-1\n1,1,256\n",
        "time_s,speed_kmh,gear\n0,0,1e20\n",
        "time_s,speed_kmh,phase\n0,0,\n1,1,\n",
        "time_s,time_s,speed_kmh,speed_kmh\n0,9,0,9\n1,9,1,9\n",
        "TIME_S;SPEED_KMH\n0;0\n1;1,5\n",
        "time_s\tspeed_kmh\n0\t0\n1\t1\n",
        "\0\0\0",
        "time_s,speed_kmh\n0,0\n0.1,1\n0.2,ÿ\n",
        "time_s,speed_kmh\n0,0\n1,1,2,3,4,5,6\n",
    ];
    for c in cases {
        exercise(c);
    }
    let mut bytes = Vec::new();
    for b in 0u8..=255 {
        bytes.push(b);
        exercise(&String::from_utf8_lossy(&bytes));
    }
    for n in ["", "\u{0}", "💥", "../../etc/passwd", "nedc\n"] {
        let _ = bundled(n);
    }
    // dt extremes on a tiny cycle.
    assert!(parse_csv("tiny", "time_s,speed_kmh\n0,0\n1e-9,0\n").is_err());
    let c = parse_csv("tiny", "time_s,speed_kmh\n0,0\n1e-3,0\n").unwrap();
    for dt in [1e-12, 1e-3, 1.0, 10.0] {
        let _ = c.resample(dt);
    }
}

/// Truncations and deterministic byte mutations of real files.
#[test]
fn truncated_and_mutated_csvs_never_panic() {
    let sources = [
        include_str!("../../cycles/udds.csv"),
        include_str!("../../cycles/route_nrel2vail.csv"),
        "time_s,speed_kmh,grade_pct,gear,phase\n0,0,1,0,a\n1,5,2,1,a\n2,9,-3,2,b\n3,0,0,0,b\n",
    ];
    let alphabet: &[u8] = b"0123456789.,-+eE\n\r\" ;#aNnfi\t";
    let mut state: u64 = 0x9e37_79b9_7f4a_7c15;
    let mut rnd = move || {
        // xorshift64*
        state ^= state >> 12;
        state ^= state << 25;
        state ^= state >> 27;
        state.wrapping_mul(0x2545_f491_4f6c_dd1d)
    };
    for src in sources {
        let head: String = src.chars().take(600).collect();
        // Every truncation of the head, and coarse truncations of the whole.
        for (i, _) in head.char_indices() {
            exercise(&head[..i]);
        }
        let step = (src.len() / 50).max(1);
        for cut in (0..src.len()).step_by(step) {
            if src.is_char_boundary(cut) {
                exercise(&src[..cut]);
            }
        }
        // Random mutations of the head: replace, delete, insert.
        for _ in 0..400 {
            let mut b = head.clone().into_bytes();
            for _ in 0..1 + rnd() % 6 {
                if b.is_empty() {
                    break;
                }
                let at = (rnd() % b.len() as u64) as usize;
                let ch = alphabet[(rnd() % alphabet.len() as u64) as usize];
                match rnd() % 3 {
                    0 => b[at] = ch,
                    1 => {
                        b.remove(at);
                    }
                    _ => b.insert(at, ch),
                }
            }
            exercise(&String::from_utf8_lossy(&b));
        }
    }
}

#[test]
fn errors_are_diagnostics_with_codes() {
    use miette::Diagnostic;
    let errs: Vec<CycleError> = vec![
        bundled("nope").unwrap_err(),
        parse_csv("x", "time_s,speed_kmh\n0,a\n").unwrap_err(),
        parse_csv("x", "time_s\n0\n").unwrap_err(),
        bundled("nedc").unwrap().resample(0.0).unwrap_err(),
    ];
    for e in errs {
        assert!(e.code().is_some(), "{e}");
        assert!(e.code().unwrap().to_string().starts_with("emsc::cycle"));
    }
    // The module path is usable as `emsc::cycle::...`.
    let _: fn(&str) -> Result<Cycle, CycleError> = cycle::bundled;
}

/// Prints the measured figures (`cargo test --test cycles -- --nocapture summary`).
#[test]
fn summary_table() {
    for n in bundled_names() {
        let c = bundled(n).unwrap();
        let phases: Vec<String> = c
            .phases
            .iter()
            .zip(c.phase_distances_m())
            .map(|(p, d)| format!("{} {}-{} s {:.4} km", p.name, p.start_s, p.end_s, km(d)))
            .collect();
        let max_grade = c.grade_rad.iter().fold(0.0f64, |m, g| m.max(g.abs()));
        println!(
            "{n:20} {:8.2} s {:8.4} km max {:7.2} km/h mean {:6.2} km/h max|grade| {:.4} rad | {}",
            c.duration_s(),
            km(c.distance_m()),
            kmh(c.max_speed_mps()),
            kmh(c.mean_speed_mps()),
            max_grade,
            phases.join("; ")
        );
        assert!(!phases.is_empty());
    }
}
