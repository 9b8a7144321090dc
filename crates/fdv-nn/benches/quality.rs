//! UQI and SSIM of a 512 × 512 image, and training the default network on the generated set.

use criterion::{Criterion, criterion_group, criterion_main};
use fdv_nn::{Distortion, GrayImage, Method, SsimOptions, TrainingParams, data, procedural, ssim_with, uqi};
use rand::SeedableRng;

fn quality(c: &mut Criterion) {
    let x = procedural::render(procedural::Pattern::Scene, 512, 1).expect("renders");
    let mut rng = rand_chacha::ChaCha12Rng::seed_from_u64(2);
    let y: GrayImage = Distortion::Noise(10.0).apply(&x, &mut rng).expect("distorts");
    let mut g = c.benchmark_group("512x512");
    g.bench_function("uqi (8x8)", |b| b.iter(|| uqi(&x, &y).expect("same size")));
    g.bench_function("ssim (gaussian 11, wang2004)", |b| {
        b.iter(|| ssim_with(&x, &y, &SsimOptions::wang2004()).expect("same size"))
    });
    g.bench_function("ssim (uniform 7, skimage)", |b| {
        b.iter(|| ssim_with(&x, &y, &SsimOptions::skimage()).expect("same size"))
    });
    g.finish();
    let set = data::generate(64, 3, 2011).expect("generates");
    let mut g = c.benchmark_group("training");
    g.sample_size(10);
    g.bench_function("default network (LM)", |b| {
        b.iter(|| TrainingParams::default().fit(&set.features, &set.target).expect("fits"))
    });
    let adam = TrainingParams {
        method: Method::Adam { learning_rate: 0.01, epochs: 300, batch: 32 },
        ..TrainingParams::default()
    };
    g.bench_function("default network (Adam)", |b| b.iter(|| adam.fit(&set.features, &set.target).expect("fits")));
    g.finish();
}

criterion_group!(benches, quality);
criterion_main!(benches);
