//! Compile (parse + check + lower + emit + verify) of every bundled strategy.
//! Target: < 1 ms for the largest.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use emsc::diag::SourceFile;

fn strategies() -> Vec<SourceFile> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("strategies");
    let mut v: Vec<_> = std::fs::read_dir(dir)
        .expect("strategies/")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "ems"))
        .collect();
    v.sort();
    v.into_iter()
        .map(|p| {
            SourceFile::new(
                p.file_name().unwrap().to_string_lossy().to_string(),
                std::fs::read_to_string(&p).unwrap(),
            )
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("compile");
    for src in strategies() {
        g.throughput(Throughput::Bytes(src.text.len() as u64));
        g.bench_with_input(BenchmarkId::new("parse", &src.name), &src, |b, s| {
            b.iter(|| emsc::syntax::parse(&s.text))
        });
        g.bench_with_input(BenchmarkId::new("check", &src.name), &src, |b, s| {
            b.iter(|| {
                emsc::check(&emsc::CompileInput {
                    strategy: s,
                    vehicle: None,
                    dt_s: 0.1,
                    pedantic: false,
                    tunable: &[],
                })
            })
        });
        g.bench_with_input(BenchmarkId::new("compile", &src.name), &src, |b, s| {
            b.iter(|| {
                emsc::compile(&emsc::CompileInput {
                    strategy: s,
                    vehicle: None,
                    dt_s: 0.1,
                    pedantic: false,
                    tunable: &[],
                })
                .map(|c| c.chunk.code.len())
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
