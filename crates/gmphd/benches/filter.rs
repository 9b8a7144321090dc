//! GM-PHD throughput: one scan of the Vo–Ma scenario (the figure compared with Stone Soup),
//! with and without scoring against the truth, and the metrics on many targets.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use gmphd::nalgebra::{SVector, Vector2};
use gmphd::{Convention, MotSequence, ScenarioFile, TrackPoint, clear_mot, hota, identity, ospa};

fn vo_ma(c: &mut Criterion) {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/data/vo-ma-2d.json");
    let text = std::fs::read_to_string(path).expect("the Vo–Ma fixture of the repository");
    let scenario = ScenarioFile::from_json(&text).expect("valid scenario");
    let params = scenario.params().expect("valid parameters");
    let scans = scenario.steps.len() as u64;
    let mut group = c.benchmark_group("vo_ma_2d");
    group.throughput(criterion::Throughput::Elements(scans));
    group.bench_function("100_scans", |b| b.iter(|| black_box(scenario.run(params).expect("runs"))));
    // The filter alone: without truth scoring (OSPA, GOSPA, CLEAR MOT, IDF1, HOTA).
    let mut unscored = scenario.clone();
    unscored.model.ospa = None;
    group.bench_function("100_scans_unscored", |b| b.iter(|| black_box(unscored.run(params).expect("runs"))));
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

    // The size for the field's scores: 1000 frames of 20 targets, the tracks noisy, a
    // tenth missed, ids exchanged now and then.
    let paths: Vec<Vec<TrackPoint<2>>> = (0..1000)
        .map(|k| {
            (0..20u64)
                .map(|i| TrackPoint {
                    id: i,
                    x: Vector2::new(i as f64 * 3.0 + 0.01 * k as f64, (k as f64 * 0.02).sin()),
                })
                .collect()
        })
        .collect();
    let mut tracks: Vec<Vec<TrackPoint<2>>> = Vec::with_capacity(paths.len());
    for (k, f) in paths.iter().enumerate() {
        let mut frame = Vec::new();
        for p in f {
            if rand() > 0.1 {
                let id = if k > 500 && p.id < 4 { 3 - p.id } else { p.id };
                frame.push(TrackPoint { id, x: p.x + Vector2::new(rand() - 0.5, rand() - 0.5) * 0.6 });
            }
        }
        tracks.push(frame);
    }
    let seq = MotSequence::points(&paths, &tracks, 2.0).expect("valid");
    let mut group = c.benchmark_group("mot_1000_frames_20_targets");
    group.bench_function("clear_mot_and_idf1", |b| {
        b.iter(|| {
            black_box(clear_mot(&seq, 0.5, Convention::TrackEval).expect("valid"));
            black_box(identity(&seq, 0.5).expect("valid"))
        })
    });
    group.bench_function("hota", |b| b.iter(|| black_box(hota(&seq))));
    group.finish();
}

criterion_group!(benches, vo_ma, metrics);
criterion_main!(benches);
