//! Triangulation throughput: the closed form for parallel pairs and the general two-view
//! methods (the figures compared with OpenCV's `triangulatePoints` in the closing notes).

use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha12Rng;
use stereo_geom::imss_core::Intrinsics;
use stereo_geom::nalgebra::{Point3, Vector2};
use stereo_geom::{StereoPair, StereoPoint, triangulate_dlt, triangulate_dlt_svd, triangulate_parallel};

fn points(n: usize, seed: u64) -> Vec<Point3<f64>> {
    let mut rng = ChaCha12Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| Point3::new(rng.random_range(-0.3..0.3), rng.random_range(-0.2..0.2), rng.random_range(1.0..5.0)))
        .collect()
}

fn camera() -> Intrinsics {
    Intrinsics::new(8e-3, 6e-6, 640, 480).expect("valid camera")
}

fn parallel(c: &mut Criterion) {
    let pair = StereoPair::parallel(camera(), 0.1).expect("valid pair");
    let mut group = c.benchmark_group("parallel_closed_form");
    for n in [1_000usize, 100_000] {
        let obs: Vec<StereoPoint> = points(n, 1).iter().filter_map(|p| pair.project_unchecked(p)).collect();
        group.throughput(Throughput::Elements(obs.len() as u64));
        group.bench_with_input(BenchmarkId::new("raw", n), &obs, |b, obs| {
            let mut out = vec![Point3::origin(); obs.len()];
            b.iter(|| {
                for (o, s) in out.iter_mut().zip(obs) {
                    *o = triangulate_parallel(8e-3, 8e-3, 0.1, s).unwrap_or(Point3::origin());
                }
                black_box(&out);
            })
        });
        group.bench_with_input(BenchmarkId::new("batch_checked", n), &obs, |b, obs| {
            b.iter(|| black_box(pair.triangulate_batch(black_box(obs))))
        });
    }
    group.finish();
}

fn general(c: &mut Criterion) {
    let pair = StereoPair::convergent_fixation(camera(), 0.3, 2.0).expect("valid pair");
    let (p1, p2) = pair.projection_matrices();
    let n = 10_000;
    let mut rng = ChaCha12Rng::seed_from_u64(2);
    let (x1, x2): (Vec<Vector2<f64>>, Vec<Vector2<f64>>) = points(n, 3)
        .iter()
        .map(|p| {
            let project = |m: &stereo_geom::nalgebra::Matrix3x4<f64>, rng: &mut ChaCha12Rng| {
                let h = m * p.to_homogeneous();
                Vector2::new(h.x / h.z + rng.random_range(-0.5..0.5), h.y / h.z + rng.random_range(-0.5..0.5))
            };
            (project(&p1, &mut rng), project(&p2, &mut rng))
        })
        .unzip();
    let mut group = c.benchmark_group("general_two_view");
    group.throughput(Throughput::Elements(n as u64));
    group.bench_function("dlt_inhomogeneous", |b| {
        b.iter(|| {
            for (a, bb) in x1.iter().zip(&x2) {
                black_box(triangulate_dlt(&p1, &p2, a, bb));
            }
        })
    });
    group.bench_function("dlt_svd", |b| {
        b.iter(|| {
            for (a, bb) in x1.iter().zip(&x2) {
                black_box(triangulate_dlt_svd(&p1, &p2, a, bb));
            }
        })
    });
    let obs: Vec<StereoPoint> = points(n, 4).iter().filter_map(|p| pair.project_unchecked(p)).collect();
    group.bench_function("pair_linear_with_cheirality", |b| {
        b.iter(|| {
            for s in &obs {
                black_box(pair.triangulate_unchecked(s));
            }
        })
    });
    group.bench_function("pair_midpoint", |b| {
        b.iter(|| {
            for s in &obs {
                black_box(pair.triangulate_midpoint(s).ok());
            }
        })
    });
    group.finish();
}

criterion_group!(benches, parallel, general);
criterion_main!(benches);
