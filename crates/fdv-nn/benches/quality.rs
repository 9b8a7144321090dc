//! UQI and SSIM of a 512 × 512 image; training the default network on the generated set; and
//! Bayesian-regularised training of 500 items × 10 factors with 8 hidden units, and of 5000
//! items × 20 factors with 32 hidden units (705 weights: each Gauss–Newton step forms a
//! 705 × 705 `JᵀJ` from 5000 rows). The targets: under 50 ms and under 2 s.

use criterion::{Criterion, criterion_group, criterion_main};
use fdv_nn::nalgebra::{DMatrix, DVector};
use fdv_nn::{
    Distortion, GrayImage, Method, Regularisation, SsimOptions, TrainingParams, data, procedural, ssim_with, uqi,
};

/// `n` items of `k` factors and a smooth noisy target.
fn synthetic(n: usize, k: usize) -> (DMatrix<f64>, DVector<f64>) {
    let x = DMatrix::from_fn(n, k, |i, j| ((i * (j + 3) + 7 * j) as f64 * 0.613).sin());
    let y = DVector::from_fn(n, |i, _| {
        (2.0 * x[(i, 0)]).tanh() + 0.5 * x[(i, 1)] * x[(i, 1)] + 0.3 * x[(i, 2)] + 0.2 * ((i * 7919) as f64).sin()
    });
    (x, y)
}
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
        regularisation: Regularisation::Fixed { weight_decay: 0.3 },
        ..TrainingParams::default()
    };
    g.bench_function("default network (Adam)", |b| b.iter(|| adam.fit(&set.features, &set.target).expect("fits")));
    let (x, y) = synthetic(500, 10);
    g.bench_function("Bayesian regularisation, 500 × 10, 8 units", |b| {
        b.iter(|| TrainingParams::default().fit(&x, &y).expect("fits"))
    });
    let (x, y) = synthetic(5000, 20);
    let wide = TrainingParams { hidden: vec![32], ..TrainingParams::default() };
    g.bench_function("Bayesian regularisation, 5000 × 20, 32 units", |b| b.iter(|| wide.fit(&x, &y).expect("fits")));
    g.finish();
}

criterion_group!(benches, quality);
criterion_main!(benches);
