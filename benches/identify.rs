//! `emsc identify` on the V3 synthetic round trip: four runs (one of them a
//! double WLTC, the others NEDC and two Artemis cycles) replayed at 0.5 s,
//! the whole search from the shipped calibration to the identified one, on
//! one thread (the search is sequential). The target: < 30 s.
//! Beside it, the far prior of the round trip. Both start from first
//! guesses, as `emsc identify` does by default.
use criterion::{criterion_group, criterion_main, Criterion};

#[path = "../tests/it/identify_truth.rs"]
mod identify_truth;
use identify_truth::*;

fn bench(c: &mut Criterion) {
    let truth = truth();
    let fit: Vec<_> = FIT
        .iter()
        .enumerate()
        .map(|(i, s)| measured(&truth, s, 11 + i as u64))
        .collect();
    let mut g = c.benchmark_group("identify");
    g.sample_size(10);
    for (name, strategy, first_guesses) in [
        ("v3_four_runs", marked(), true),
        ("v3_four_runs_far_prior", far_marked(), true),
    ] {
        let st = setup(&strategy, DT_FIT, 50.0);
        g.bench_function(name, |b| {
            b.iter(|| {
                emsc::identify::identify(&emsc::identify::Input {
                    setup: &st,
                    fit: &fit,
                    holdout: &[],
                    held_windows: &[],
                    held_steps: &[],
                    first_guesses,
                })
                .unwrap()
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
