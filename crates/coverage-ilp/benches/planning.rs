//! Building and solving the default 5 × 5 × 3 m room (and building it with the wide design
//! space: vergences, pairs across a corner, three lenses), building the 10 × 10 × 3 m room's
//! coverage matrix at 0.25 m resolution, the care-home floor (`presets::care_home_floor`)
//! built and solved, and each backend on instances of the scaling family (`presets::scaling`)
//! to a proven optimum (on the hardest of them, 7 m with two tilts and k = 2 and 10 m with two
//! tilts and k = 1, our solver and HiGHS only).

use coverage_ilp::presets::{care_home_floor, default_room, room, scaling};
use coverage_ilp::{Backend, SolveConfig, SolveParams, greedy, presolve, solve_with};
use criterion::{Criterion, criterion_group, criterion_main};

fn planning(c: &mut Criterion) {
    let (planner, positions) = default_room().expect("valid");
    let targets = planner.targets(&positions).expect("inside");
    let built = planner.build(targets.clone(), 1).expect("builds");
    let mut g = c.benchmark_group("room 5x5x3");
    g.sample_size(10);
    g.bench_function("build", |b| b.iter(|| planner.build(targets.clone(), 1).expect("builds")));
    g.bench_function("presolve", |b| b.iter(|| presolve(&built.instance).expect("valid")));
    g.bench_function("greedy", |b| b.iter(|| greedy(&built.instance)));
    g.bench_function("solve (microlp, presolve)", |b| {
        b.iter(|| solve_with(&built.instance, &SolveConfig::default()).expect("solves"))
    });
    g.bench_function("build + solve", |b| {
        b.iter(|| {
            let built = planner.build(targets.clone(), 1).expect("builds");
            solve_with(&built.instance, &SolveConfig::default()).expect("solves")
        })
    });
    let mut wide = planner.clone();
    wide.rail.vergences = [0.0_f64, 15.0, 30.0].map(f64::to_radians).to_vec();
    wide.rail.corners = true;
    wide.lenses = vec![2.8e-3, 3.6e-3, 6e-3];
    g.bench_function("build, wide design space", |b| b.iter(|| wide.build(targets.clone(), 1).expect("builds")));
    g.finish();
    let (big, positions) = room(10.0, 10.0, 3.0, 0.25).expect("valid");
    let targets = big.targets(&positions).expect("inside");
    let mut g = c.benchmark_group("room 10x10x3 @0.25 m");
    g.sample_size(10);
    g.bench_function("build", |b| b.iter(|| big.build(targets.clone(), 1).expect("builds")));
    g.finish();
    // The care-home floor (14 × 14 m, twelve rooms, a privacy zone), built and solved room by
    // room with SetCover: the budget is 30 s.
    let floor = care_home_floor().expect("valid");
    let config = SolveParams { backend: Backend::SetCover, ..SolveParams::within(120.0) }.check().expect("valid");
    let mut g = c.benchmark_group("care-home floor 14x14 m");
    g.sample_size(10);
    g.bench_function("build + solve", |b| {
        b.iter(|| {
            let built = floor.build().expect("builds");
            floor.solve(&built, &config).expect("solves")
        })
    });
    g.finish();
    // Instances each backend proves within a minute (7 m, two tilts, k = 1: 18 pairs; 10 m,
    // one tilt, k = 2: 80 pairs).
    let backends = [
        ("set cover", Backend::SetCover),
        ("microlp", Backend::Microlp),
        #[cfg(feature = "highs")]
        ("highs", Backend::Highs),
    ];
    for (width, tilts, k) in [(7.0, 2, 1), (10.0, 1, 2)] {
        let inst = scaling(width, tilts, k).expect("valid");
        let mut g = c.benchmark_group(format!("scaling {width} m, {tilts} tilts, k = {k}"));
        g.sample_size(10);
        for (name, backend) in backends {
            let params = SolveParams { backend, ..SolveParams::within(120.0) }.check().expect("valid");
            g.bench_function(name, |b| b.iter(|| solve_with(&inst, &params).expect("solves")));
        }
        g.finish();
    }
    // The hardest instances both our solver and HiGHS prove (7 m, two tilts, k = 2: 31 pairs;
    // 10 m, two tilts, k = 1: 34 pairs), where microlp does not finish within two minutes.
    for (width, tilts, k) in [(7.0, 2, 2), (10.0, 2, 1)] {
        let inst = scaling(width, tilts, k).expect("valid");
        let mut g = c.benchmark_group(format!("scaling {width} m, {tilts} tilts, k = {k}"));
        g.sample_size(10);
        for (name, backend) in backends.into_iter().filter(|(_, b)| *b != Backend::Microlp) {
            let params = SolveParams { backend, ..SolveParams::within(120.0) }.check().expect("valid");
            g.bench_function(name, |b| b.iter(|| solve_with(&inst, &params).expect("solves")));
        }
        g.finish();
    }
}

criterion_group!(benches, planning);
criterion_main!(benches);
