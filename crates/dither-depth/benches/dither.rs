//! Dithered depth for one point against four plain triangulations; rendering and detecting a
//! 640 × 480 frame with 100 markers.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use dither_depth::imss_core::Intrinsics;
use dither_depth::nalgebra::Point3;
use dither_depth::stereo_geom::{StereoPair, StereoPoint};
use dither_depth::{Actuation, Dither, DitherPlan, Marker, SensorNoise, detect, render};
use rand::SeedableRng;
use rand_chacha::ChaCha12Rng;

fn point(c: &mut Criterion) {
    let pair = StereoPair::parallel(Intrinsics::new(8e-3, 6e-6, 640, 480).expect("valid"), 0.1).expect("valid");
    let dither = Dither::new(pair, DitherPlan::four_pairs(), Actuation::SensorShift).expect("valid");
    let q = Point3::new(0.0321, 0.011, 2.013);
    let captures = dither.captures(2.0).expect("valid");
    let obs: Vec<StereoPoint> =
        captures.iter().map(|c| c.pair.pixel_centres(&c.pair.quantise(&q).expect("finite").expect("seen"))).collect();
    c.bench_function("dither_combine_four_pairs", |b| {
        b.iter(|| black_box(dither.combine(black_box(&captures), black_box(&obs)).expect("valid")))
    });
    c.bench_function("four_plain_triangulations", |b| {
        b.iter(|| {
            for o in &obs {
                black_box(pair.triangulate(black_box(o)).expect("finite"));
            }
        })
    });
    c.bench_function("dither_four_step_point", |b| {
        b.iter(|| black_box(dither.estimate_point(black_box(&q)).expect("seen")))
    });
}

fn frame(c: &mut Criterion) {
    let pair = StereoPair::parallel(Intrinsics::new(8e-3, 6e-6, 640, 480).expect("valid"), 0.1).expect("valid");
    let markers: Vec<Marker> = (0..100)
        .map(|k| Marker {
            position: Point3::new(-0.3 + 0.06 * (k % 10) as f64, -0.22 + 0.045 * (k / 10) as f64, 2.0),
            radius: 0.3e-3,
            flux: 20_000.0,
        })
        .collect();
    let mut rng = ChaCha12Rng::seed_from_u64(3);
    let noise = SensorNoise::typical();
    c.bench_function("render_and_detect_640x480_100_markers", |b| {
        b.iter(|| {
            let img = render(pair.left(), &pair.rig_to_left().retag(), &markers, &noise, &mut rng).expect("valid");
            black_box(detect(&img, noise.background, 60.0, 2, noise.full_well).expect("valid"))
        })
    });
}

criterion_group!(benches, point, frame);
criterion_main!(benches);
