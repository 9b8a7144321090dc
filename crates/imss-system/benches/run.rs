//! The default care-home scenario end to end: planning, simulating two minutes at 25 frames per
//! second (frame quality included), fused tracking, and the closed loop with a moving pair (the
//! real-time factor is 120 s over the measured time).

use criterion::{Criterion, criterion_group, criterion_main};
use imss_system::Dithering;
use imss_system::{Mode, Scenario, System};

fn run(c: &mut Criterion) {
    let mut g = c.benchmark_group("care home, 120 s");
    g.sample_size(10);
    g.bench_function("plan", |b| b.iter(|| System::new(Scenario::care_home()).expect("plans")));
    let system = System::new(Scenario::care_home()).expect("plans");
    g.bench_function("simulate", |b| b.iter(|| system.simulate(Dithering::Off).expect("simulates")));
    let streams = system.simulate(Dithering::Off).expect("simulates");
    g.bench_function("track fused", |b| b.iter(|| system.track(&streams, Mode::Fused).expect("tracks")));
    g.bench_function("moving pair, closed loop", |b| b.iter(|| system.run_moving(Dithering::Off).expect("runs")));
    g.bench_function("end to end (plan, simulate, fused)", |b| {
        b.iter(|| {
            let s = System::new(Scenario::care_home()).expect("plans");
            let streams = s.simulate(Dithering::Off).expect("simulates");
            s.track(&streams, Mode::Fused).expect("tracks")
        })
    });
    g.finish();
}

criterion_group!(benches, run);
criterion_main!(benches);
