//! One tag solve (the figure compared with SciPy's `least_squares(method="lm")`), and the
//! robust multi-start localisation, in 2-D and in 3-D on a flat layout (the side-by-side of
//! `xtask/peers/scipy_rfid_lm.py`: SciPy takes 0.34–0.39 ms a 3-D solve there).

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use rand::SeedableRng;
use rand_chacha::ChaCha12Rng;
use rfid_lm::imss_core::TagId;
use rfid_lm::nalgebra::{Point3, Vector2, Vector3};
use rfid_lm::{Layout, Localiser, PathLoss, ReadParams, Start, simulate_readings};

fn solve(c: &mut Criterion) {
    let model = PathLoss::new(-40.0, 1.0, 2.2, 2.0).expect("valid model");
    let corners = [(0.0, 0.0), (6.0, 0.0), (6.0, 5.0), (0.0, 5.0)].map(|(x, y)| Point3::new(x, y, 2.5));
    let layout = Layout::with_model(&corners, model).expect("valid layout");
    let mut rng = ChaCha12Rng::seed_from_u64(42);
    let settings = ReadParams { sensitivity_dbm: -90.0, miss_probability: 0.0 }.check().expect("valid");
    let readings =
        simulate_readings(&layout, TagId(1), &Point3::new(2.0, 3.0, 1.0), 0.0, &settings, &mut rng).expect("valid");
    let from_centre =
        Localiser::<2>::new(layout.clone(), 1.0).expect("valid").with_start(Start::Point(Vector2::new(3.0, 2.5)));
    let robust = Localiser::<2>::new(layout.clone(), 1.0).expect("valid");
    c.bench_function("lm_one_solve_4_readers", |b| {
        b.iter(|| black_box(from_centre.locate(black_box(&readings)).expect("solves")))
    });
    c.bench_function("robust_11_starts_4_readers", |b| {
        b.iter(|| black_box(robust.locate(black_box(&readings)).expect("solves")))
    });
    // 3-D: x, y and z, every reader at 2.5 m; from SciPy's start, unbounded (a box of ±100 m).
    let far = Vector3::repeat(100.0);
    let eight: Vec<Point3<f64>> = corners
        .iter()
        .copied()
        .chain([(3.0, 0.0), (6.0, 2.5), (3.0, 5.0), (0.0, 2.5)].map(|(x, y)| Point3::new(x, y, 2.5)))
        .collect();
    for (name, layout) in [("4", layout), ("8", Layout::with_model(&eight, model).expect("valid layout"))] {
        let readings =
            simulate_readings(&layout, TagId(1), &Point3::new(2.0, 3.0, 1.0), 0.0, &settings, &mut rng).expect("valid");
        let plain = Localiser::<3>::new(layout.clone(), 1.0)
            .expect("valid")
            .with_start(Start::Point(Vector3::new(3.0, 2.5, 1.75)))
            .with_bounds(-far, far)
            .expect("valid bounds");
        let robust = Localiser::<3>::new(layout, 1.0).expect("valid");
        c.bench_function(&format!("lm_3d_one_solve_{name}_readers_flat"), |b| {
            b.iter(|| black_box(plain.locate(black_box(&readings)).expect("solves")))
        });
        c.bench_function(&format!("robust_3d_{name}_readers_flat"), |b| {
            b.iter(|| black_box(robust.locate(black_box(&readings)).expect("solves")))
        });
    }
}

criterion_group!(benches, solve);
criterion_main!(benches);
