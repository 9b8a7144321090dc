//! GM-PHD throughput: one scan of the Vo–Ma scenario (the figure compared with Stone Soup),
//! and the metrics on many targets.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use gmphd::nalgebra::SVector;
use gmphd::{ScenarioFile, ospa};

fn vo_ma(c: &mut Criterion) {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/data/vo-ma-2d.json");
    let text = std::fs::read_to_string(path).expect("the Vo–Ma fixture of the repository");
    let scenario = ScenarioFile::from_json(&text).expect("valid scenario");
    let params = scenario.params().expect("valid parameters");
    let scans = scenario.steps.len() as u64;
    let mut group = c.benchmark_group("vo_ma_2d");
    group.throughput(criterion::Throughput::Elements(scans));
    group.bench_function("100_scans", |b| b.iter(|| black_box(scenario.run(params).expect("runs"))));
    group.finish();
}

fn metrics(c: &mut Criterion) {
    let mut state = 7u64;
    let mut rand = move || {
        state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let truth: Vec<SVector<f64, 3>> = (0..40).map(|_| SVector::from_fn(|_, _| rand() * 10.0)).collect();
    let est: Vec<SVector<f64, 3>> =
        truth.iter().map(|x| x + SVector::from_fn(|_, _| rand() * 0.2 - 0.1)).take(38).collect();
    c.bench_function("ospa_40_targets", |b| b.iter(|| black_box(ospa(&truth, &est, 1.0, 1.0).expect("valid"))));
}

criterion_group!(benches, vo_ma, metrics);
criterion_main!(benches);
