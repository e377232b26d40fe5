//! `emsc sweep` on files: a spec file read into its plan (with the
//! fingerprint of every input), the cases run into an output folder in case
//! order (resumed after its last complete row), shards merged into exactly
//! the unsharded folder (docs/sweep.md, docs/scale.md).

use super::Warn;
use crate::sweep::parquet::ParquetRows;
use crate::sweep::row::{csv_header, csv_of, fields};
use crate::sweep::spec::{locate, SweepSpec};
use crate::sweep::{CycleInput, Plan, PlanError, VehicleInput};
use rayon::prelude::*;
use serde_json::Value;
use std::io::{BufRead, Write};
use std::path::{Path, PathBuf};

/// A spec file read and planned: every input checked before anything runs.
pub struct Opened {
    pub plan: Plan,
    /// FNV-1a of every input (hex): a resumed or merged output must come from the same inputs.
    pub fingerprint: String,
}

/// Read `spec_path`, its vehicles, strategies and cycles (paths relative to
/// the spec's folder), and plan the sweep; errors are located in the spec
/// (`FILE:LINE:COL: …`) where they are about one of its entries.
pub fn open(spec_path: &Path, warn: Warn) -> Result<Opened, String> {
    let text = std::fs::read_to_string(spec_path).map_err(|e| format!("cannot read {}: {e}", spec_path.display()))?;
    let spec = crate::sweep::spec::parse(&text).map_err(|e| format!("{}:{e}", spec_path.display()))?;
    let at = |e: PlanError| match e.key.as_deref().and_then(|k| locate(&text, k)) {
        Some((l, c)) => format!("{}:{l}:{c}: {}", spec_path.display(), e.message),
        None => format!("{}: {}", spec_path.display(), e.message),
    };
    let base = spec_path.parent().unwrap_or(Path::new("."));
    let (vehicles, cycles, fingerprint) = inputs(&spec, base, &text, warn).map_err(at)?;
    let plan = Plan::new(&spec, vehicles, cycles).map_err(at)?;
    Ok(Opened { plan, fingerprint })
}

/// `K/N` with 1 ≤ K ≤ N.
pub fn parse_shard(s: &str) -> Result<(usize, usize), String> {
    let bad = || format!("--shard {s}: write K/N with 1 ≤ K ≤ N, e.g. 3/8");
    let (k, n) = s.split_once('/').ok_or_else(bad)?;
    let (k, n): (usize, usize) = (
        k.trim().parse().map_err(|_| bad())?,
        n.trim().parse().map_err(|_| bad())?,
    );
    if k == 0 || k > n {
        return Err(bad());
    }
    Ok((k, n))
}

/// The vehicles with their strategies and the cycles the spec names, and the fingerprint of them all.
fn inputs(
    spec: &SweepSpec,
    base: &Path,
    text: &str,
    warn: Warn,
) -> Result<(Vec<VehicleInput>, Vec<CycleInput>, String), PlanError> {
    let err = |key: &str, message: String| PlanError {
        key: Some(key.to_string()),
        message,
    };
    // FNV-1a over every input: a resumed or merged output must come from
    // the same spec, vehicles, strategies and cycles.
    let mut h = super::files::Fnv1a::new();
    h.field(text.as_bytes());
    let mut vehicles = Vec::new();
    for label in &spec.vehicles {
        let path = base.join(label);
        let vehicle = super::files::load(&path, warn).map_err(|e| err(label, format!("{e:?}")))?;
        let spath = match &spec.strategy {
            Some(s) => base.join(s),
            None => vehicle.default_strategy_path(&path),
        };
        let strategy = super::files::read_source(&spath).map_err(|e| err(label, e.to_string()))?;
        h.field(vehicle.file.text.as_bytes());
        h.field(strategy.text.as_bytes());
        vehicles.push(VehicleInput {
            label: label.clone(),
            vehicle,
            strategy,
        });
    }
    let mut cycles = Vec::new();
    for label in &spec.cycles {
        let path = base.join(label);
        let files: Vec<(String, String)> = if path.is_dir() {
            let mut v: Vec<PathBuf> = std::fs::read_dir(&path)
                .map_err(|e| err(label, format!("cannot read folder {}: {e}", path.display())))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|x| x == "csv" || x == "mf4"))
                .collect();
            v.sort();
            if v.is_empty() {
                return Err(err(
                    label,
                    format!("folder {} holds no .csv or .mf4 cycle", path.display()),
                ));
            }
            v.iter()
                .map(|p| {
                    let name = p
                        .file_name()
                        .map(|f| f.to_string_lossy().to_string())
                        .unwrap_or_default();
                    (
                        format!("{}/{name}", label.trim_end_matches('/')),
                        p.display().to_string(),
                    )
                })
                .collect()
        } else if crate::cycle::bundled(label).is_ok() {
            vec![(label.clone(), label.clone())]
        } else {
            vec![(label.clone(), path.display().to_string())]
        };
        for (l, p) in files {
            let cycle = crate::cycle::load(&p).map_err(|e| err(label, format!("cycle {l}: {e}")))?;
            h.field(l.as_bytes());
            for (t, v) in cycle.time_s.iter().zip(&cycle.speed_mps) {
                h.field(&t.to_bits().to_le_bytes());
                h.field(&v.to_bits().to_le_bytes());
            }
            cycles.push(CycleInput { label: l, cycle });
        }
    }
    Ok((vehicles, cycles, format!("{:016x}", h.0)))
}

/// The sidecar `sweep.json`: which sweep and shard the folder holds.
fn sidecar(fingerprint: &str, shard: (usize, usize), cases: usize, plan: &Plan, complete: bool) -> String {
    let (params, tables) = plan.swept();
    let v = serde_json::json!({
        "emsc": env!("CARGO_PKG_VERSION"),
        "fingerprint": fingerprint,
        "shard": format!("{}/{}", shard.0, shard.1),
        "cases": cases,
        "total_cases": plan.n_cases(),
        "params": params,
        "table_scales": tables,
        "complete": complete,
    });
    serde_json::to_string_pretty(&v).unwrap_or_default() + "\n"
}

/// Runs `cases` (of shard `shard`) into `out` on `jobs` threads (default:
/// every core), resuming after the rows already there; `progress` draws a
/// bar on stderr (when it is a terminal). Returns the number of failed cases.
pub fn run_cases(
    opened: &Opened,
    cases: &[usize],
    out: &Path,
    shard: (usize, usize),
    jobs: Option<u16>,
    progress: bool,
    warn: Warn,
) -> Result<usize, String> {
    let (plan, fingerprint) = (&opened.plan, opened.fingerprint.as_str());
    std::fs::create_dir_all(out).map_err(|e| format!("cannot create {}: {e}", out.display()))?;
    let jsonl = out.join("cases.jsonl");
    let meta = out.join("sweep.json");
    let done = resume(&meta, &jsonl, fingerprint, shard, cases)?;
    std::fs::write(&meta, sidecar(fingerprint, shard, cases.len(), plan, false))
        .map_err(|e| format!("cannot write {}: {e}", meta.display()))?;
    let file = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(&jsonl)
        .map_err(|e| format!("cannot write {}: {e}", jsonl.display()))?;
    let mut w = std::io::BufWriter::new(file);
    let mut pool = rayon::ThreadPoolBuilder::new();
    if let Some(j) = jobs {
        pool = pool.num_threads(usize::from(j));
    }
    let pool = pool.build().map_err(|e| e.to_string())?;
    let target = if progress {
        indicatif::ProgressDrawTarget::stderr()
    } else {
        indicatif::ProgressDrawTarget::hidden()
    };
    let bar = indicatif::ProgressBar::with_draw_target(Some(cases.len() as u64), target);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} cases  {per_sec}  eta {eta}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar.set_position(done as u64);
    if done > 0 {
        warn(&format!("resuming after {done} finished cases\n"));
    }
    // Batches keep the file in case order whatever the thread count.
    let batch = 16 * pool.current_num_threads();
    for chunk in cases[done..].chunks(batch) {
        let rows: Vec<String> = pool.install(|| chunk.par_iter().map(|&i| case_line(plan, i)).collect());
        for r in &rows {
            writeln!(w, "{r}").map_err(|e| format!("cannot write {}: {e}", jsonl.display()))?;
        }
        w.flush()
            .map_err(|e| format!("cannot write {}: {e}", jsonl.display()))?;
        bar.inc(chunk.len() as u64);
    }
    bar.finish_and_clear();
    drop(w);
    let failed = write_csv(plan.swept(), &jsonl, &out.join("cases.csv"))?;
    std::fs::write(&meta, sidecar(fingerprint, shard, cases.len(), plan, true))
        .map_err(|e| format!("cannot write {}: {e}", meta.display()))?;
    Ok(failed)
}

/// Case `i`'s row as its `cases.jsonl` line (without the newline); a case
/// that panicked is a row with that error, not an abort.
pub fn case_line(plan: &Plan, i: usize) -> String {
    std::panic::catch_unwind(|| plan.run_case(i).json_line())
        .unwrap_or_else(|_| format!("{{\"case\":{i},\"error\":\"internal error: the case panicked\"}}"))
}

/// The whole sweep's folder from rows computed elsewhere (e.g. by Dask
/// workers through the Python package): `lines[i]` must be case `i`'s
/// [`case_line`]. Writes exactly what `emsc sweep` writes; returns the
/// number of failed cases.
pub fn write_rows(opened: &Opened, out: &Path, lines: &[String]) -> Result<usize, String> {
    let plan = &opened.plan;
    if lines.len() != plan.n_cases() {
        return Err(format!("{} rows for a sweep of {} cases", lines.len(), plan.n_cases()));
    }
    let mut text = String::new();
    for (i, l) in lines.iter().enumerate() {
        let case = serde_json::from_str::<Value>(l)
            .ok()
            .and_then(|v| v.get("case").and_then(Value::as_u64));
        if case != Some(i as u64) || l.contains('\n') {
            return Err(format!("row {i} is not case {i}'s row"));
        }
        text.push_str(l);
        text.push('\n');
    }
    std::fs::create_dir_all(out).map_err(|e| format!("cannot create {}: {e}", out.display()))?;
    let jsonl = out.join("cases.jsonl");
    std::fs::write(&jsonl, text).map_err(|e| format!("cannot write {}: {e}", jsonl.display()))?;
    let failed = write_csv(plan.swept(), &jsonl, &out.join("cases.csv"))?;
    let meta = out.join("sweep.json");
    std::fs::write(&meta, sidecar(&opened.fingerprint, (1, 1), lines.len(), plan, true))
        .map_err(|e| format!("cannot write {}: {e}", meta.display()))?;
    Ok(failed)
}

/// How many of `cases` the folder already holds (a prefix, in order); a
/// torn last line is cut off. A folder of another sweep or shard is refused.
fn resume(
    meta: &Path,
    jsonl: &Path,
    fingerprint: &str,
    shard: (usize, usize),
    cases: &[usize],
) -> Result<usize, String> {
    let Ok(m) = std::fs::read_to_string(meta) else {
        // Nothing to resume: start a fresh file.
        if jsonl.exists() {
            std::fs::remove_file(jsonl).map_err(|e| format!("cannot replace {}: {e}", jsonl.display()))?;
        }
        return Ok(0);
    };
    let m: Value = serde_json::from_str(&m).map_err(|e| format!("{}: {e}", meta.display()))?;
    let same = m.get("fingerprint").and_then(Value::as_str) == Some(fingerprint)
        && m.get("shard").and_then(Value::as_str) == Some(format!("{}/{}", shard.0, shard.1).as_str());
    if !same {
        return Err(format!(
            "{} holds the results of another sweep or shard: give an empty --out folder, or delete it to start again",
            meta.parent().unwrap_or(Path::new(".")).display()
        ));
    }
    let Ok(text) = std::fs::read(jsonl) else {
        return Ok(0);
    };
    let mut good = 0usize;
    let mut bytes = 0usize;
    for line in text.split_inclusive(|b| *b == b'\n') {
        if !line.ends_with(b"\n") || good >= cases.len() {
            break;
        }
        let ok = serde_json::from_slice::<Value>(line)
            .ok()
            .and_then(|v| v.get("case").and_then(Value::as_u64))
            == Some(cases[good] as u64);
        if !ok {
            break;
        }
        good += 1;
        bytes += line.len();
    }
    if bytes < text.len() {
        let f = std::fs::OpenOptions::new()
            .write(true)
            .open(jsonl)
            .map_err(|e| format!("cannot resume {}: {e}", jsonl.display()))?;
        f.set_len(bytes as u64)
            .map_err(|e| format!("cannot resume {}: {e}", jsonl.display()))?;
    }
    Ok(good)
}

/// `cases.csv`, `cases.parquet` and `summary.html` from the JSON Lines file; returns the
/// number of failed cases.
fn write_csv((params, tables): (Vec<String>, Vec<String>), jsonl: &Path, csv: &Path) -> Result<usize, String> {
    let f = std::fs::File::open(jsonl).map_err(|e| format!("cannot read {}: {e}", jsonl.display()))?;
    let mut w = std::io::BufWriter::new(
        std::fs::File::create(csv).map_err(|e| format!("cannot write {}: {e}", csv.display()))?,
    );
    let werr = |e: std::io::Error| format!("cannot write {}: {e}", csv.display());
    writeln!(w, "{}", csv_header(&params, &tables)).map_err(werr)?;
    let pq_path = csv.with_file_name("cases.parquet");
    let pq_file = std::fs::File::create(&pq_path).map_err(|e| format!("cannot write {}: {e}", pq_path.display()))?;
    let mut pq = ParquetRows::new(std::io::BufWriter::new(pq_file), &params, &tables)
        .map_err(|e| format!("{}: {e}", pq_path.display()))?;
    let mut failed = 0;
    // What the page needs of each row (the whole summaries would hold
    // tens of MB for a large sweep).
    let mut slim = Vec::new();
    for line in std::io::BufReader::new(f).lines() {
        let line = line.map_err(|e| format!("cannot read {}: {e}", jsonl.display()))?;
        let v: Value = serde_json::from_str(&line).map_err(|e| format!("{}: {e}", jsonl.display()))?;
        if v.get("error").is_some_and(|e| !e.is_null()) {
            failed += 1;
        }
        let row = fields(&v, &params, &tables);
        writeln!(w, "{}", csv_of(&row)).map_err(werr)?;
        pq.push(row).map_err(|e| format!("{}: {e}", pq_path.display()))?;
        let s = &v["summary"];
        slim.push(serde_json::json!({
            "case": v["case"], "vehicle": v["vehicle"], "cycle": v["cycle"],
            "params": v["params"], "table_scales": v["table_scales"],
            "summary": if s.is_null() { Value::Null } else { serde_json::json!({
                "co2_g_per_km": s["co2_g_per_km"], "soc_start_pct": s["soc_start_pct"],
                "soc_end_pct": s["soc_end_pct"], "engine_starts": s["engine_starts"],
            })},
        }));
    }
    w.flush().map_err(werr)?;
    pq.finish()
        .and_then(|mut b| b.flush().map_err(|e| e.to_string()))
        .map_err(|e| format!("cannot write {}: {e}", pq_path.display()))?;
    let html = csv.with_file_name("summary.html");
    std::fs::write(&html, crate::sweep::report::page(&slim, &params, &tables))
        .map_err(|e| format!("cannot write {}: {e}", html.display()))?;
    Ok(failed)
}

/// Joins complete shards of one sweep: every shard present once, rows in
/// case order; writes what the unsharded sweep writes.
pub fn merge(out: &Path, shards: &[PathBuf]) -> Result<usize, String> {
    let mut metas = Vec::new();
    for d in shards {
        let p = d.join("sweep.json");
        let m: Value = std::fs::read_to_string(&p)
            .map_err(|e| format!("cannot read {}: {e}", p.display()))
            .and_then(|t| serde_json::from_str(&t).map_err(|e| format!("{}: {e}", p.display())))?;
        if m.get("complete") != Some(&Value::Bool(true)) {
            return Err(format!(
                "{} is not complete: run (or resume) that shard first",
                d.display()
            ));
        }
        metas.push(m);
    }
    let first = &metas[0];
    let n = first
        .get("shard")
        .and_then(Value::as_str)
        .and_then(|s| parse_shard(s).ok())
        .map(|(_, n)| n)
        .ok_or("sweep.json has no shard")?;
    let mut seen = vec![false; n];
    for (m, d) in metas.iter().zip(shards) {
        let same = ["fingerprint", "total_cases", "params", "table_scales"]
            .iter()
            .all(|k| m.get(k) == first.get(k));
        let (k, nk) = m
            .get("shard")
            .and_then(Value::as_str)
            .and_then(|s| parse_shard(s).ok())
            .ok_or_else(|| format!("{}: no shard", d.display()))?;
        if !same || nk != n {
            return Err(format!("{} belongs to another sweep", d.display()));
        }
        if std::mem::replace(&mut seen[k - 1], true) {
            return Err(format!("shard {k}/{n} is given twice"));
        }
    }
    if let Some(k) = seen.iter().position(|s| !s) {
        return Err(format!("shard {}/{n} is missing", k + 1));
    }
    let mut rows: Vec<(u64, String)> = Vec::new();
    for d in shards {
        let p = d.join("cases.jsonl");
        let text = std::fs::read_to_string(&p).map_err(|e| format!("cannot read {}: {e}", p.display()))?;
        for line in text.lines() {
            let case = serde_json::from_str::<Value>(line)
                .ok()
                .and_then(|v| v.get("case").and_then(Value::as_u64))
                .ok_or_else(|| format!("{}: a line without its case", p.display()))?;
            rows.push((case, line.to_string()));
        }
    }
    rows.sort_by_key(|r| r.0);
    let total = first.get("total_cases").and_then(Value::as_u64).unwrap_or(0);
    if rows.len() as u64 != total || rows.iter().enumerate().any(|(i, r)| r.0 != i as u64) {
        return Err(format!(
            "the shards hold {} rows, not the sweep's {total} cases",
            rows.len()
        ));
    }
    std::fs::create_dir_all(out).map_err(|e| format!("cannot create {}: {e}", out.display()))?;
    let jsonl = out.join("cases.jsonl");
    let mut text = String::new();
    for (_, l) in &rows {
        text.push_str(l);
        text.push('\n');
    }
    std::fs::write(&jsonl, text).map_err(|e| format!("cannot write {}: {e}", jsonl.display()))?;
    let strings = |k: &str| -> Vec<String> {
        first
            .get(k)
            .and_then(Value::as_array)
            .map(|a| a.iter().filter_map(|x| x.as_str().map(str::to_string)).collect())
            .unwrap_or_default()
    };
    write_csv(
        (strings("params"), strings("table_scales")),
        &jsonl,
        &out.join("cases.csv"),
    )?;
    let mut m = first.clone();
    if let Some(o) = m.as_object_mut() {
        o.insert("shard".into(), Value::String("1/1".into()));
        o.insert("cases".into(), Value::from(total));
    }
    std::fs::write(
        out.join("sweep.json"),
        serde_json::to_string_pretty(&m).unwrap_or_default() + "\n",
    )
    .map_err(|e| format!("cannot write sweep.json: {e}"))?;
    Ok(rows.len())
}
