//! One tag solve (the figure compared with SciPy's `least_squares(method="lm")`), and the
//! robust multi-start localisation.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use rand::{SeedableRng, rngs::StdRng};
use rfid_lm::imss_core::TagId;
use rfid_lm::nalgebra::{Point3, Vector2};
use rfid_lm::{Layout, Localiser, PathLoss, ReadSettings, Start, simulate_readings};

fn solve(c: &mut Criterion) {
    let model = PathLoss::new(-40.0, 1.0, 2.2, 2.0).expect("valid model");
    let corners = [(0.0, 0.0), (6.0, 0.0), (6.0, 5.0), (0.0, 5.0)].map(|(x, y)| Point3::new(x, y, 2.5));
    let layout = Layout::with_model(&corners, model).expect("valid layout");
    let mut rng = StdRng::seed_from_u64(42);
    let settings = ReadSettings { sensitivity_dbm: -90.0, miss_probability: 0.0 };
    let readings =
        simulate_readings(&layout, TagId(1), &Point3::new(2.0, 3.0, 1.0), 0.0, &settings, &mut rng).expect("valid");
    let from_centre =
        Localiser::<2>::new(layout.clone(), 1.0).expect("valid").with_start(Start::Point(Vector2::new(3.0, 2.5)));
    let robust = Localiser::<2>::new(layout, 1.0).expect("valid");
    c.bench_function("lm_one_solve_4_readers", |b| {
        b.iter(|| black_box(from_centre.locate(black_box(&readings)).expect("solves")))
    });
    c.bench_function("robust_11_starts_4_readers", |b| {
        b.iter(|| black_box(robust.locate(black_box(&readings)).expect("solves")))
    });
}

criterion_group!(benches, solve);
criterion_main!(benches);
