//! `emsc sweep` as a user runs it: the same bytes whatever the thread count,
//! sharded + merged = unsharded, a resumed sweep = an uninterrupted one, a
//! case = the `emsc run` of it, the CS SOC aim moving CO2 and end SOC the
//! way it must, and bad specs refused at their line before anything runs.

use std::path::{Path, PathBuf};
use std::process::Command;

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("emsc-sweep-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn emsc(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_emsc")).args(args).output().unwrap()
}

fn sweep(spec: &Path, out: &Path, extra: &[&str]) -> std::process::Output {
    let mut a = vec!["sweep", spec.to_str().unwrap(), "--out", out.to_str().unwrap()];
    a.extend_from_slice(extra);
    emsc(&a)
}

const FILES: [&str; 5] = [
    "cases.jsonl",
    "cases.csv",
    "cases.parquet",
    "sweep.json",
    "summary.html",
];

/// `cases.parquet` read back (parquet's own reader) as CSV text: the header
/// from its schema, each row's cells formatted as `cases.csv` formats them.
fn parquet_as_csv(path: &Path) -> Vec<String> {
    use parquet::file::reader::{FileReader, SerializedFileReader};
    use parquet::record::Field;
    let r = SerializedFileReader::new(std::fs::File::open(path).unwrap()).unwrap();
    let names: Vec<String> = r
        .metadata()
        .file_metadata()
        .schema_descr()
        .columns()
        .iter()
        .map(|c| c.name().to_string())
        .collect();
    let mut out = vec![names.join(",")];
    for row in r.get_row_iter(None).unwrap() {
        let cells: Vec<String> = row
            .unwrap()
            .get_column_iter()
            .map(|(_, f)| match f {
                Field::Long(i) => i.to_string(),
                Field::Double(x) if *x == x.trunc() && x.abs() < 1e15 => format!("{}", *x as i64),
                Field::Double(x) => format!("{x}"),
                Field::Str(s) if s.contains([',', '"', '\n']) => format!("\"{}\"", s.replace('"', "\"\"")),
                Field::Str(s) => s.clone(),
                Field::Bool(b) => b.to_string(),
                Field::Null => String::new(),
                other => panic!("unexpected parquet field {other:?}"),
            })
            .collect();
        out.push(cells.join(","));
    }
    out
}

fn same_files(a: &Path, b: &Path) -> bool {
    FILES
        .iter()
        .all(|f| std::fs::read(a.join(f)).unwrap() == std::fs::read(b.join(f)).unwrap())
}

fn write_spec(dir: &Path) -> PathBuf {
    let v3 = root().join("vehicles/v3_p2_phev.ron");
    let spec = format!(
        r#"(
    vehicles: ["{}"],
    cycles: ["wltc3b"],
    dt: 0.2,
    soc0_pct: [13],
    params: {{
        "soc_cs_aim": Values(values: [11, 13, 15], unit: "%"),
        "k_hys": Grid(from: 0.8, to: 0.85, steps: 2),
    }},
    table_scales: {{ "v_hyb_cs": Values(values: [1.0, 1.2]) }},
)
"#,
        v3.display()
    );
    let p = dir.join("spec.ron");
    std::fs::write(&p, spec).unwrap();
    p
}

#[test]
fn a_sweep_is_the_same_whatever_runs_it() {
    let d = tmp("same");
    let spec = write_spec(&d);
    let one = d.join("one");
    let o = sweep(&spec, &one, &["--jobs", "1"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(one.join("cases.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 12);

    let two = d.join("two");
    assert!(sweep(&spec, &two, &["--jobs", "2"]).status.success());
    assert!(same_files(&one, &two), "1 thread and 2 threads differ");

    // Four shards as four processes, as a job array runs them (docs/scale.md).
    let shards: Vec<PathBuf> = (1..=4).map(|k| d.join(format!("shard{k}"))).collect();
    let running: Vec<_> = shards
        .iter()
        .enumerate()
        .map(|(k, s)| {
            Command::new(env!("CARGO_BIN_EXE_emsc"))
                .args([
                    "sweep",
                    spec.to_str().unwrap(),
                    "--out",
                    s.to_str().unwrap(),
                    "--jobs",
                    "1",
                ])
                .args(["--shard", &format!("{}/4", k + 1)])
                .stderr(std::process::Stdio::null())
                .spawn()
                .unwrap()
        })
        .collect();
    for mut p in running {
        assert!(p.wait().unwrap().success());
    }
    let merged = d.join("merged");
    let mut a = vec!["sweep", "merge", "--out", merged.to_str().unwrap()];
    a.extend(shards.iter().rev().map(|s| s.to_str().unwrap()));
    let o = emsc(&a);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        same_files(&one, &merged),
        "shards merged differ from the unsharded sweep"
    );
    // A shard missing, or one from another sweep, is refused.
    let o = emsc(&[
        "sweep",
        "merge",
        "--out",
        d.join("m2").to_str().unwrap(),
        shards[0].to_str().unwrap(),
    ]);
    assert!(!o.status.success() && String::from_utf8_lossy(&o.stderr).contains("shard 2/4 is missing"));

    // Killed after 5 rows and in the middle of the 6th: resumed, the same files.
    let res = d.join("resumed");
    std::fs::create_dir_all(&res).unwrap();
    let jsonl = std::fs::read_to_string(one.join("cases.jsonl")).unwrap();
    let cut: usize = jsonl.split_inclusive('\n').take(5).map(str::len).sum::<usize>() + 40;
    std::fs::write(res.join("cases.jsonl"), &jsonl[..cut]).unwrap();
    let meta = std::fs::read_to_string(one.join("sweep.json")).unwrap();
    std::fs::write(
        res.join("sweep.json"),
        meta.replace("\"complete\": true", "\"complete\": false"),
    )
    .unwrap();
    let o = sweep(&spec, &res, &[]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("resuming after 5 finished cases"));
    assert!(same_files(&one, &res), "a resumed sweep differs");
    // Another spec into that folder is refused.
    let other = d.join("other.ron");
    std::fs::write(
        &other,
        std::fs::read_to_string(&spec).unwrap().replace("dt: 0.2", "dt: 0.5"),
    )
    .unwrap();
    let o = sweep(&other, &res, &[]);
    assert!(!o.status.success() && String::from_utf8_lossy(&o.stderr).contains("another sweep"));
}

#[test]
fn sweep_rows_mean_what_emsc_run_says() {
    let d = tmp("rows");
    let spec = write_spec(&d);
    let out = d.join("out");
    assert!(sweep(&spec, &out, &[]).status.success());
    let rows: Vec<serde_json::Value> = std::fs::read_to_string(out.join("cases.jsonl"))
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let fig = |r: &serde_json::Value, k: &str| r["summary"][k].as_f64().unwrap();
    // The case with the strategy's own calibration is the plain run, to the bit.
    let own = rows
        .iter()
        .find(|r| {
            r["params"]["soc_cs_aim"] == 13.0 && r["params"]["k_hys"] == 0.85 && r["table_scales"]["v_hyb_cs"] == 1.0
        })
        .unwrap();
    let o = emsc(&[
        "run",
        root().join("vehicles/v3_p2_phev.ron").to_str().unwrap(),
        "--cycle",
        "wltc3b",
        "--dt",
        "0.2",
        "--soc0",
        "13",
        "--format",
        "json",
    ]);
    let run: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(
        own["summary"],
        run.as_object()
            .map(|m| {
                let mut m = m.clone();
                m.remove("checks");
                serde_json::Value::Object(m)
            })
            .unwrap()
    );
    for r in &rows {
        assert!(
            r["error"].is_null() && r["checks"]["findings"].as_array().unwrap().is_empty(),
            "{r}"
        );
    }
    // The CSV holds the rows' numbers exactly (the JSON is read back to the bit).
    let csv = std::fs::read_to_string(out.join("cases.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    for (line, r) in lines.zip(&rows) {
        let cells: Vec<&str> = line.split(',').collect();
        for k in [
            "max_speed_error_kmh",
            "fuel_g",
            "co2_g_per_km",
            "soc_end_pct",
            "distance_km",
        ] {
            let i = header.iter().position(|h| *h == k).unwrap();
            let x: f64 = cells[i].parse().unwrap();
            assert_eq!(x.to_bits(), fig(r, k).to_bits(), "{k}: CSV {x}, JSON {}", fig(r, k));
        }
    }
    // The Parquet table is the CSV, cell for cell (typed: nulls where the CSV is empty).
    assert_eq!(
        parquet_as_csv(&out.join("cases.parquet")),
        csv.lines().collect::<Vec<_>>()
    );
    // Charge sustaining from 13 %: a higher SOC aim charges more by load-point
    // shift, so it ends higher and burns more fuel.
    for k_hys in [0.8, 0.85] {
        for scale in [1.0, 1.2] {
            let at = |aim: f64| {
                rows.iter()
                    .find(|r| {
                        r["params"]["soc_cs_aim"] == aim
                            && r["params"]["k_hys"] == k_hys
                            && r["table_scales"]["v_hyb_cs"] == scale
                    })
                    .unwrap()
            };
            let (lo, mid, hi) = (at(11.0), at(13.0), at(15.0));
            assert!(
                fig(lo, "soc_end_pct") < fig(mid, "soc_end_pct") && fig(mid, "soc_end_pct") < fig(hi, "soc_end_pct")
            );
            assert!(
                fig(lo, "co2_g_per_km") < fig(mid, "co2_g_per_km")
                    && fig(mid, "co2_g_per_km") < fig(hi, "co2_g_per_km")
            );
        }
    }
}

#[test]
fn bad_sweep_specs_are_refused_at_their_line() {
    let d = tmp("bad");
    let v3 = root().join("vehicles/v3_p2_phev.ron");
    let co2mpas = root().join("vehicles/co2mpas_hev.ron");
    let cases = [
        (&v3, r#""soc_aim": Values(values: [11])"#, "unknown param `soc_aim`"),
        (
            &v3,
            r#""soc_cs_aim": Values(values: [11], unit: "km/h")"#,
            "declared in %",
        ),
        (&v3, r#""soc_cs_aim": Values(values: [])"#, "no value"),
        (&v3, r#""k_hys": Grid(from: 0.7, to: 0.9, steps: 0)"#, "0 steps"),
    ];
    for (veh, body, want) in cases {
        let spec = d.join("bad.ron");
        std::fs::write(
            &spec,
            format!(
                "(\n  vehicles: [\"{}\"],\n  cycles: [\"nedc\"],\n  params: {{\n    {body},\n  }},\n)\n",
                veh.display()
            ),
        )
        .unwrap();
        let o = sweep(&spec, &d.join("out"), &[]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{body}");
        assert!(err.contains("bad.ron:5:5:") && err.contains(want), "{body}: {err}");
        assert!(!d.join("out").exists(), "{body}: something ran");
    }
    // A value outside a param's declared (fit) range: the compiler's error.
    let text = std::fs::read_to_string(root().join("strategies/co2mpas_hev.ems")).unwrap();
    let line = text
        .lines()
        .find(|l| l.contains("fit in") && l.trim_start().starts_with("param"))
        .unwrap();
    let name = line.split_whitespace().nth(1).unwrap().trim_end_matches(':');
    let spec = d.join("range.ron");
    std::fs::write(
        &spec,
        format!(
            "(\n  vehicles: [\"{}\"],\n  cycles: [\"nedc\"],\n  params: {{\n    \"{name}\": Values(values: [1e9]),\n  }},\n)\n",
            co2mpas.display()
        ),
    )
    .unwrap();
    let o = sweep(&spec, &d.join("out"), &[]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("range.ron:5:5:") && err.contains("fit range"),
        "{err}"
    );
    // A range without samples, samples without a range.
    std::fs::write(
        &spec,
        format!("(\n  vehicles: [\"{}\"],\n  cycles: [\"nedc\"],\n  params: {{\n    \"k_hys\": Range(from: 0.7, to: 0.9),\n  }},\n)\n", v3.display()),
    )
    .unwrap();
    let err = String::from_utf8_lossy(&sweep(&spec, &d.join("out"), &[]).stderr).to_string();
    assert!(
        err.contains("range.ron:5:5:") && err.contains("LatinHypercube"),
        "{err}"
    );
    std::fs::write(
        &spec,
        format!(
            "(\n  vehicles: [\"{}\"],\n  cycles: [\"nedc\"],\n  samples: LatinHypercube(n: 4, seed: 1),\n)\n",
            v3.display()
        ),
    )
    .unwrap();
    let err = String::from_utf8_lossy(&sweep(&spec, &d.join("out"), &[]).stderr).to_string();
    assert!(err.contains("no axis is a Range"), "{err}");
    // A syntax error, and an unknown field, by line and column.
    std::fs::write(&spec, "(\n  vehicles: [],\n  cyclez: [],\n)").unwrap();
    let err = String::from_utf8_lossy(&sweep(&spec, &d.join("out"), &[]).stderr).to_string();
    assert!(err.contains("range.ron:3:"), "{err}");
}

/// The swept values set in place (one compile per vehicle) give every case
/// to the bit what compiling the case gives; a param the compiler needs as a
/// number (a `held` duration) is swept by compiling each case instead.
#[test]
fn values_set_in_place_are_a_compile_of_each_case() {
    use emsc::sweep::{spec, CycleInput, Plan, VehicleInput};
    let v3 = || {
        let file = emsc::diag::SourceFile::new(
            "vehicles/v3_p2_phev.ron",
            std::fs::read_to_string(root().join("vehicles/v3_p2_phev.ron")).unwrap(),
        );
        VehicleInput {
            label: "v3".into(),
            vehicle: emsc::setup::Vehicle::parse(file).unwrap(),
            strategy: emsc::diag::SourceFile::new(
                "strategies/v3_p2_phev.ems",
                std::fs::read_to_string(root().join("strategies/v3_p2_phev.ems")).unwrap(),
            ),
        }
    };
    let cycles = || {
        vec![CycleInput {
            label: "nedc".into(),
            cycle: emsc::cycle::bundled("nedc").unwrap(),
        }]
    };
    let text = r#"(vehicles: ["v3"], cycles: ["nedc"], dt: 0.5, soc0_pct: [13, 60],
        params: { "soc_cs_aim": Values(values: [11, 15]), "k_hys": Values(values: [0.7, 0.9]), "v_start_min": Values(values: [20, 30]) },
        table_scales: { "v_hyb_cs": Values(values: [0.8, 1.25]), "trq_lps": Values(values: [1.3]) })"#;
    let s = spec::parse(text).unwrap();
    let plan = Plan::new(&s, vec![v3()], cycles()).unwrap();
    assert!(plan.in_place(0) && plan.notes.is_empty(), "{:?}", plan.notes);
    let mut reference = Plan::new(&s, vec![v3()], cycles()).unwrap();
    reference.recompile_every_case = true;
    assert_eq!(plan.n_cases(), 2 * 2 * 2 * 2 * 2);
    for i in 0..plan.n_cases() {
        let (a, b) = (plan.run_case(i), reference.run_case(i));
        assert!(a.error.is_none(), "{:?}", a.error);
        assert_eq!(a.json_line(), b.json_line(), "case {i}");
    }
    // The values act: from 13 %, an aim of 11 % drives electrically, one of
    // 15 % charges by load-point shift and burns fuel (cases 0 and 4 differ
    // in the aim only).
    let (c0, c4) = (plan.case(0), plan.case(4));
    assert_eq!((c0.params[1].1, c4.params[1].1), (11.0, 15.0));
    assert_eq!((c0.params[0].1, c0.params[2].1), (c4.params[0].1, c4.params[2].1));
    let fuel = |i: usize| plan.run_case(i).summary.unwrap().fuel_g;
    assert!(fuel(4) > fuel(0) + 50.0, "{} {}", fuel(0), fuel(4));

    // Latin-hypercube and Sobol samples over ranges: each value inside its
    // range, each of the n strata used once, set in place as a compile would.
    for (kind, n) in [("LatinHypercube", 6usize), ("Sobol", 8)] {
        let sampled = spec::parse(&format!(
            r#"(vehicles: ["v3"], cycles: ["nedc"], dt: 0.5, soc0_pct: [13],
            params: {{ "soc_cs_aim": Range(from: 11, to: 15, unit: "%"), "k_hys": Values(values: [0.8]) }},
            table_scales: {{ "v_hyb_cs": Range(from: 0.8, to: 1.2) }},
            samples: {kind}(n: {n}, seed: 3))"#
        ))
        .unwrap();
        let plan = Plan::new(&sampled, vec![v3()], cycles()).unwrap();
        let mut reference = Plan::new(&sampled, vec![v3()], cycles()).unwrap();
        reference.recompile_every_case = true;
        assert!(plan.in_place(0) && plan.n_cases() == n);
        assert_eq!(
            plan.swept(),
            (
                vec!["k_hys".to_string(), "soc_cs_aim".to_string()],
                vec!["v_hyb_cs".to_string()]
            )
        );
        let (mut strata, mut scale_strata) = (Vec::new(), Vec::new());
        for i in 0..n {
            let c = plan.case(i);
            let (aim, scale) = (c.params[1].1, c.table_scales[0].1);
            assert!((11.0..15.0).contains(&aim) && (0.8..1.2).contains(&scale));
            strata.push(((aim - 11.0) / 4.0 * n as f64) as usize);
            scale_strata.push(((scale - 0.8) / 0.4 * n as f64) as usize);
            assert_eq!(
                plan.run_case(i).json_line(),
                reference.run_case(i).json_line(),
                "{kind} sample {i}"
            );
        }
        strata.sort_unstable();
        scale_strata.sort_unstable();
        assert_eq!(strata, (0..n).collect::<Vec<_>>(), "{kind}");
        assert_eq!(scale_strata, (0..n).collect::<Vec<_>>(), "{kind}");
    }
    let too_many = spec::parse(
        r#"(vehicles: ["v3"], cycles: ["nedc"], params: { "soc_cs_aim": Range(from: 11, to: 15, unit: "%") },
            samples: Sobol(n: 70000, seed: 1))"#,
    )
    .unwrap();
    let e = Plan::new(&too_many, vec![v3()], cycles()).err().unwrap();
    assert_eq!(e.key.as_deref(), Some("samples"));
    assert!(e.message.contains("2^16"), "{}", e.message);

    let timer = spec::parse(
        r#"(vehicles: ["v3"], cycles: ["nedc"], dt: 0.5, soc0_pct: [13], params: { "t_stop_hold": Values(values: [1, 3]) })"#,
    )
    .unwrap();
    let plan = Plan::new(&timer, vec![v3()], cycles()).unwrap();
    assert!(!plan.in_place(0));
    assert!(plan.notes[0].contains("every case compiles"), "{:?}", plan.notes);
    let (a, b) = (plan.run_case(0), plan.run_case(1));
    assert_ne!(a.summary.unwrap().fuel_g, b.summary.unwrap().fuel_g);
}
