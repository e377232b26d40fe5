//! Robustness of the `emsc` process as a user meets it: generated bad
//! vehicles, cycles, strategies, command lines and measured runs, each run
//! as its own `emsc` process with a 10 s cap, and classified:
//!
//! * located error: a non-zero exit whose message points at the problem
//!   (a file, line, field, option or run);
//! * other error: a non-zero exit with a message that does not;
//! * sane run: exit 0 with a result that passes its own checks or says
//!   why not (a warning);
//! * panic, hang, silently wrong (exit 0 with `null`/NaN figures, an
//!   unreadable JSON, or failed checks without a warning).
//!
//! The suite fails on any of the last three. About 250 cases by default
//! (well under a minute on 2 cores); `EMSC_ROBUST=N` multiplies the
//! generated ones by N. The counts per category and the largest input's
//! time and peak memory are printed (`cargo test robustness -- --nocapture`).

use crate::identify_truth::Rng;
use std::collections::BTreeMap;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const CAP: Duration = Duration::from_secs(10);

#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum Outcome {
    LocatedError,
    OtherError,
    SaneRun,
    Panic,
    Hang,
    SilentlyWrong,
}

struct Ran {
    outcome: Outcome,
    stdout: String,
    stderr: String,
    secs: f64,
    peak_kb: u64,
}

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn scratch() -> PathBuf {
    let d = std::env::temp_dir().join(format!("emsc-robust-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Peak resident memory of a running process (kB), from /proc.
fn vm_hwm(pid: u32) -> u64 {
    std::fs::read_to_string(format!("/proc/{pid}/status"))
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1).and_then(|x| x.parse().ok()))
        })
        .unwrap_or(0)
}

/// Run `emsc args`, at most [`CAP`], and classify what came out.
fn run(args: &[String], judge: fn(&str, &str) -> bool) -> Ran {
    let t0 = Instant::now();
    let mut child = Command::new(env!("CARGO_BIN_EXE_emsc"))
        .args(args)
        .env("RUST_BACKTRACE", "0")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let pid = child.id();
    // Drain the pipes on their own threads so a chatty child never blocks.
    let mut so = child.stdout.take().unwrap();
    let mut se = child.stderr.take().unwrap();
    let ho = std::thread::spawn(move || {
        let mut s = Vec::new();
        let _ = so.read_to_end(&mut s);
        s
    });
    let he = std::thread::spawn(move || {
        let mut s = Vec::new();
        let _ = se.read_to_end(&mut s);
        s
    });
    let mut peak_kb = 0;
    let status = loop {
        peak_kb = peak_kb.max(vm_hwm(pid));
        if let Some(s) = child.try_wait().unwrap() {
            break Some(s);
        }
        if t0.elapsed() > CAP {
            let _ = child.kill();
            let _ = child.wait();
            break None;
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    let secs = t0.elapsed().as_secs_f64();
    let stdout = String::from_utf8_lossy(&ho.join().unwrap_or_default()).to_string();
    let stderr = String::from_utf8_lossy(&he.join().unwrap_or_default()).to_string();
    let outcome = match status {
        None => Outcome::Hang,
        Some(_) if stderr.contains("panicked at") => Outcome::Panic,
        Some(s) if s.code().is_none() || s.code() == Some(101) => Outcome::Panic,
        Some(s) if s.success() => {
            if judge(&stdout, &stderr) {
                Outcome::SaneRun
            } else {
                Outcome::SilentlyWrong
            }
        }
        Some(_) => {
            // Naming one of the inputs it was given (a file, a value) locates it too.
            let names_input = args.iter().any(|a| a.len() > 2 && stderr.contains(a.as_str()));
            if names_input || located(&stderr) {
                Outcome::LocatedError
            } else {
                Outcome::OtherError
            }
        }
    };
    Ran {
        outcome,
        stdout,
        stderr,
        secs,
        peak_kb,
    }
}

/// Does an error message point at something: a file (with line), a field
/// in backticks, an option, a run or a cycle?
fn located(stderr: &str) -> bool {
    let has_line = stderr.lines().any(|l| {
        l.split(':').collect::<Vec<_>>().windows(2).any(|w| {
            w[0].ends_with(".ron") || w[0].ends_with(".csv") || w[0].ends_with(".ems") || w[0].ends_with(".gz")
        }) && l.chars().any(|c| c.is_ascii_digit())
    });
    has_line
        || stderr.contains("line ")
        || stderr.contains("╭─[")
        || stderr.contains("--")
        || stderr.contains('`')
        || stderr.contains("run ")
        || stderr.contains("cycle ")
}

/// An `emsc run --format json` result: parses, has no `null`, and its
/// failed checks (if any) are said on stderr.
fn judge_run_json(stdout: &str, stderr: &str) -> bool {
    let Ok(v) = serde_json::from_str::<serde_json::Value>(stdout) else {
        return false;
    };
    if stdout.contains("null") {
        return false;
    }
    let findings = v["checks"]["findings"]
        .as_array()
        .map(|a| a.len())
        .unwrap_or(usize::MAX);
    findings == 0 || stderr.contains("warning:")
}

/// Any other command: exit 0 is sane when it printed no NaN.
fn judge_plain(stdout: &str, _stderr: &str) -> bool {
    !stdout.contains("NaN") && !stdout.contains("inf ")
}

fn scale() -> usize {
    std::env::var("EMSC_ROBUST")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1)
}

fn s(x: &str) -> String {
    x.to_string()
}

/// Every numeric literal of a RON or `.ems` text: (start, end) byte ranges.
fn numbers(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let starts = b[i].is_ascii_digit() && (i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_'));
        if starts {
            let j0 = i;
            while i < b.len() && (b[i].is_ascii_digit() || b[i] == b'.' || b[i] == b'e' || b[i] == b'-') {
                i += 1;
            }
            out.push((j0, i));
        } else {
            i += 1;
        }
    }
    out
}

const EXTREMES: [&str; 9] = ["0", "-1", "1e300", "-1e300", "1e-300", "NaN", "inf", "1e9", "0.0000001"];

struct Case {
    kind: &'static str,
    what: String,
    args: Vec<String>,
    judge: fn(&str, &str) -> bool,
    size_bytes: usize,
}

fn vehicle_cases(rng: &mut Rng, dir: &Path, n: usize) -> Vec<Case> {
    let mut out = Vec::new();
    for stem in ["v3_p2_phev", "v1_p0_mhev", "bev_compact"] {
        let text = std::fs::read_to_string(root().join(format!("vehicles/{stem}.ron"))).unwrap();
        let strategy = root().join(format!("strategies/{stem}.ems"));
        let nums = numbers(&text);
        for k in 0..n {
            let mut t = text.clone();
            let what = match k % 4 {
                // One number replaced by an extreme.
                0 | 1 => {
                    let (a, b) = nums[(rng.u() * nums.len() as f64) as usize % nums.len()];
                    let x = EXTREMES[(rng.u() * EXTREMES.len() as f64) as usize % EXTREMES.len()];
                    let line = text[..a].matches('\n').count() + 1;
                    t.replace_range(a..b, x);
                    format!("{stem}: line {line}: `{}` → {x}", &text[a..b])
                }
                // One line deleted.
                2 => {
                    let lines: Vec<&str> = text.lines().collect();
                    let i = (rng.u() * lines.len() as f64) as usize % lines.len();
                    t = lines
                        .iter()
                        .enumerate()
                        .filter(|(j, _)| *j != i)
                        .map(|(_, l)| *l)
                        .collect::<Vec<_>>()
                        .join("\n");
                    format!("{stem}: line {} deleted", i + 1)
                }
                // Truncated.
                _ => {
                    let mut cut = (rng.u() * text.len() as f64) as usize;
                    while !text.is_char_boundary(cut) {
                        cut -= 1;
                    }
                    t.truncate(cut);
                    format!("{stem}: truncated at byte {cut}")
                }
            };
            let f = dir.join(format!("v_{stem}_{k}.ron"));
            std::fs::write(&f, &t).unwrap();
            out.push(Case {
                kind: "vehicle",
                what,
                args: vec![
                    s("run"),
                    f.display().to_string(),
                    s("--cycle"),
                    s("nedc"),
                    s("--dt"),
                    s("0.5"),
                    s("--format"),
                    s("json"),
                    s("--strategy"),
                    strategy.display().to_string(),
                ],
                judge: judge_run_json,
                size_bytes: t.len(),
            });
        }
    }
    // Deep nesting and a very long line.
    for (name, t) in [
        ("nested brackets", format!("(name: {})", "[".repeat(200_000))),
        ("nested parens", "(".repeat(200_000)),
        ("a 20 MB line", format!("(name: \"{}\", x: 1)", "x".repeat(20_000_000))),
    ] {
        let f = dir.join(format!("v_{}.ron", name.replace(' ', "_")));
        std::fs::write(&f, &t).unwrap();
        out.push(Case {
            kind: "vehicle",
            what: s(name),
            args: vec![s("vehicle"), s("check"), f.display().to_string()],
            judge: judge_plain,
            size_bytes: t.len(),
        });
    }
    out
}

fn cycle_cases(rng: &mut Rng, dir: &Path, n: usize) -> Vec<Case> {
    let mut out = Vec::new();
    let base: Vec<(f64, f64)> = (0..200)
        .map(|i| {
            let t = i as f64;
            (t, 50.0 * (1.0 - (t / 30.0).cos()).max(0.0))
        })
        .collect();
    let write = |name: &str, rows: &[(String, String)]| -> (PathBuf, usize) {
        let mut t = String::from("time_s,speed_kmh\n");
        for (a, b) in rows {
            t += &format!("{a},{b}\n");
        }
        let f = dir.join(format!("c_{name}.csv"));
        std::fs::write(&f, &t).unwrap();
        (f, t.len())
    };
    let push = |what: String, f: PathBuf, size: usize, out: &mut Vec<Case>| {
        out.push(Case {
            kind: "cycle",
            what,
            args: vec![
                s("run"),
                root().join("vehicles/v3_p2_phev.ron").display().to_string(),
                s("--cycle"),
                f.display().to_string(),
                s("--dt"),
                s("0.5"),
                s("--format"),
                s("json"),
            ],
            judge: judge_run_json,
            size_bytes: size,
        });
    };
    for k in 0..n {
        let mut rows: Vec<(String, String)> = base.iter().map(|(t, v)| (format!("{t}"), format!("{v:.2}"))).collect();
        let i = 1 + (rng.u() * (rows.len() - 2) as f64) as usize;
        let what = match k % 8 {
            0 => {
                let x = EXTREMES[k / 8 % EXTREMES.len()];
                rows[i].1 = s(x);
                format!("speed {x} at row {i}")
            }
            1 => {
                let x = EXTREMES[k / 8 % EXTREMES.len()];
                rows[i].0 = s(x);
                format!("time {x} at row {i}")
            }
            2 => {
                let jump = [1e3, 1e6, 1e7, 1e12][k / 8 % 4];
                for r in rows.iter_mut().skip(i) {
                    r.0 = format!("{}", r.0.parse::<f64>().unwrap() + jump);
                }
                format!("a {jump} s jump at row {i}")
            }
            3 => {
                rows.insert(i, rows[i].clone());
                format!("row {i} duplicated")
            }
            4 => {
                for (j, r) in rows.iter_mut().enumerate() {
                    r.0 = format!("{}", j as f64 * 1e-9);
                }
                s("rows 1 ns apart")
            }
            5 => {
                rows[i].1 = s("abc");
                format!("text at row {i}")
            }
            6 => {
                rows.truncate(i % 3);
                format!("{} rows", i % 3)
            }
            _ => {
                rows[i].1 = s("1000");
                format!("1000 km/h at row {i}")
            }
        };
        let (f, size) = write(&format!("{k}"), &rows);
        push(what, f, size, &mut out);
    }
    // The largest input: a million rows of 1 s.
    let mut t = String::with_capacity(20_000_000);
    t += "time_s,speed_kmh\n";
    for i in 0..1_000_000u32 {
        t += &format!("{i},{}\n", (i % 600) / 10);
    }
    let f = dir.join("c_million.csv");
    std::fs::write(&f, &t).unwrap();
    push(s("1 000 000 rows of 1 s"), f, t.len(), &mut out);
    out
}

fn strategy_cases(rng: &mut Rng, dir: &Path, n: usize) -> Vec<Case> {
    let mut out = Vec::new();
    for stem in ["v3_p2_phev", "v2_p0p2_phev"] {
        let text = std::fs::read_to_string(root().join(format!("strategies/{stem}.ems"))).unwrap();
        let nums = numbers(&text);
        for k in 0..n {
            let mut t = text.clone();
            let (a, b) = nums[(rng.u() * nums.len() as f64) as usize % nums.len()];
            let x = EXTREMES[(rng.u() * EXTREMES.len() as f64) as usize % EXTREMES.len()];
            t.replace_range(a..b, x);
            let f = dir.join(format!("s_{stem}_{k}.ems"));
            std::fs::write(&f, &t).unwrap();
            out.push(Case {
                kind: "strategy",
                what: format!("{stem}: `{}` → {x} at byte {a}", &text[a..b]),
                args: vec![
                    s("run"),
                    root().join(format!("vehicles/{stem}.ron")).display().to_string(),
                    s("--strategy"),
                    f.display().to_string(),
                    s("--cycle"),
                    s("wltc3b"),
                    s("--dt"),
                    s("0.5"),
                    s("--format"),
                    s("json"),
                ],
                judge: judge_run_json,
                size_bytes: t.len(),
            });
        }
    }
    let mut many = String::from("strategy s for p2;\ninput v_veh : km/h in [0 km/h, 300 km/h];\n");
    for i in 0..30_000 {
        many += &format!("signal s{i} = v_veh;\n");
    }
    many += "output eng_trq : Nm = 0 Nm;\n";
    let f = dir.join("s_many.ems");
    std::fs::write(&f, &many).unwrap();
    out.push(Case {
        kind: "strategy",
        what: s("30 000 unused signals"),
        args: vec![s("check"), f.display().to_string()],
        judge: judge_plain,
        size_bytes: many.len(),
    });
    out
}

fn cli_cases(dir: &Path) -> Vec<Case> {
    let v3 = root().join("vehicles/v3_p2_phev.ron").display().to_string();
    let empty = dir.join("empty.ron");
    std::fs::write(&empty, "").unwrap();
    let binary = dir.join("binary.ron");
    std::fs::write(&binary, [0u8, 159, 146, 150, 255, 0, 1]).unwrap();
    let e = empty.display().to_string();
    let b = binary.display().to_string();
    let d = dir.display().to_string();
    let lines: Vec<Vec<&str>> = vec![
        vec!["run", &v3, "--cycle", "wltc3b", "--dt", "-0.1"],
        vec!["run", &v3, "--cycle", "wltc3b", "--dt", "0"],
        vec!["run", &v3, "--cycle", "wltc3b", "--dt", "NaN"],
        vec!["run", &v3, "--cycle", "wltc3b", "--dt", "1e300"],
        vec!["run", &v3, "--cycle", "wltc3b", "--soc0", "1e9"],
        vec!["run", &v3, "--cycle", "wltc3b", "--soc0", "-5"],
        vec![
            "run",
            &v3,
            "--cycle",
            "wltc3b",
            "--procedure",
            "wltp-ovc",
            "--max-cycles",
            "0",
        ],
        vec![
            "run",
            &v3,
            "--cycle",
            "wltc3b",
            "--procedure",
            "wltp-ovc",
            "--max-cycles",
            "4294967296",
        ],
        vec!["run", &v3, "--cycle", "wltc3x"],
        vec!["run", &v3, "--cycle", ""],
        vec!["run", &e, "--cycle", "nedc"],
        vec!["run", &b, "--cycle", "nedc"],
        vec!["run", &d, "--cycle", "nedc"],
        vec!["run", "/nonexistent.ron", "--cycle", "nedc"],
        vec!["run", &v3, "--cycle", "nedc", "--trace", "/nonexistent/dir/t.csv"],
        vec!["check", &e],
        vec!["check", &b],
        vec!["check", &d],
        vec!["explain", "EMS999"],
        vec!["explain", ""],
        vec!["vehicle", "maps", &e],
        vec!["vehicle", "check", &b],
        vec!["gap", "--vehicle", &v3, "--columns", &e, "--target", &e],
        vec!["identify", "--vehicle", &v3, "--columns", &e, "--runs", &e],
        vec!["frobnicate"],
    ];
    lines
        .into_iter()
        .map(|l| Case {
            kind: "cli",
            what: l.join(" "),
            args: l.iter().map(|x| x.to_string()).collect(),
            judge: judge_plain,
            size_bytes: 0,
        })
        .collect()
}

fn measured_cases(rng: &mut Rng, dir: &Path, n: usize) -> Vec<Case> {
    let mut out = Vec::new();
    let text = {
        let f = std::fs::File::open(root().join("measured/jlu_bev/road_1hz/003.csv.gz")).unwrap();
        let mut s = String::new();
        flate2::read::GzDecoder::new(f).read_to_string(&mut s).unwrap();
        s
    };
    let lab = {
        let p = std::fs::read_dir(root().join("measured/jlu_bev/lab_1hz"))
            .unwrap()
            .filter_map(|e| e.ok().map(|e| e.path()))
            .min()
            .unwrap();
        p.display().to_string()
    };
    let lines: Vec<&str> = text.lines().collect();
    for k in 0..n {
        let mut rows: Vec<Vec<String>> = lines.iter().map(|l| l.split(',').map(String::from).collect()).collect();
        let i = 1 + (rng.u() * (rows.len() - 2) as f64) as usize;
        let col = (rng.u() * rows[0].len() as f64) as usize % rows[0].len();
        let what = match k % 6 {
            0 => {
                let x = EXTREMES[k / 6 % EXTREMES.len()];
                rows[i][col] = s(x);
                format!("`{}` = {x} at row {i}", rows[0][col])
            }
            1 => {
                for r in rows.iter_mut().skip(1) {
                    r[col] = s("0");
                }
                format!("`{}` all zero", rows[0][col])
            }
            2 => {
                for r in rows.iter_mut().skip(i) {
                    r[0] = format!("{}", r[0].parse::<f64>().unwrap_or(0.0) + 1e7);
                }
                format!("a 1e7 s jump at row {i}")
            }
            3 => {
                rows[i][col] = String::new();
                format!("empty `{}` at row {i}", rows[0][col])
            }
            4 => {
                rows.truncate(1 + i % 3);
                format!("{} data rows", i % 3)
            }
            _ => {
                rows[i][col] = s("n/a");
                format!("text in `{}` at row {i}", rows[0][col])
            }
        };
        let t: String = rows.iter().map(|r| r.join(",") + "\n").collect();
        let f = dir.join(format!("m_{k}.csv"));
        std::fs::write(&f, &t).unwrap();
        out.push(Case {
            kind: "measured",
            what,
            args: vec![
                s("gap"),
                s("--vehicle"),
                root().join("vehicles/jlu_bev.ron").display().to_string(),
                s("--columns"),
                root().join("measured/jlu_bev.ron").display().to_string(),
                s("--base"),
                lab.clone(),
                s("--target"),
                f.display().to_string(),
                s("--effects"),
                s("aux_load"),
            ],
            judge: judge_plain,
            size_bytes: t.len(),
        });
    }
    out
}

#[test]
fn bad_inputs_never_panic_hang_or_lie() {
    let dir = scratch();
    let k = scale();
    let mut rng = Rng(20261217);
    let mut cases = Vec::new();
    cases.extend(vehicle_cases(&mut rng, &dir, 16 * k));
    cases.extend(cycle_cases(&mut rng, &dir, 32 * k));
    cases.extend(strategy_cases(&mut rng, &dir, 16 * k));
    cases.extend(cli_cases(&dir));
    cases.extend(measured_cases(&mut rng, &dir, 18 * k));

    let mut counts: BTreeMap<(&str, Outcome), usize> = BTreeMap::new();
    let mut bad = Vec::new();
    let mut largest: Option<(usize, String, f64, u64)> = None;
    let mut slowest = (0.0, String::new());
    for c in &cases {
        let r = run(&c.args, c.judge);
        *counts.entry((c.kind, r.outcome)).or_default() += 1;
        if matches!(r.outcome, Outcome::Panic | Outcome::Hang | Outcome::SilentlyWrong) {
            bad.push(format!(
                "{:?}: {} ({}): `emsc {}`\n  stderr: {}\n  stdout: {}",
                r.outcome,
                c.kind,
                c.what,
                c.args.join(" "),
                r.stderr.chars().take(600).collect::<String>(),
                r.stdout.chars().take(300).collect::<String>()
            ));
        }
        if largest.as_ref().is_none_or(|l| c.size_bytes > l.0) {
            largest = Some((c.size_bytes, format!("{}: {}", c.kind, c.what), r.secs, r.peak_kb));
        }
        if r.secs > slowest.0 {
            slowest = (r.secs, format!("{}: {}", c.kind, c.what));
        }
    }
    println!("robustness: {} cases", cases.len());
    for ((kind, o), n) in &counts {
        println!("  {kind:<9} {o:?}: {n}");
    }
    if let Some((size, what, secs, kb)) = &largest {
        println!(
            "  largest input: {what}, {:.1} MB: {secs:.2} s, peak {:.0} MB",
            *size as f64 / 1e6,
            *kb as f64 / 1024.0
        );
    }
    println!("  slowest: {} ({:.2} s)", slowest.1, slowest.0);
    std::fs::remove_dir_all(&dir).ok();
    assert!(
        bad.is_empty(),
        "{} of {} cases failed:\n{}",
        bad.len(),
        cases.len(),
        bad.join("\n")
    );
}
