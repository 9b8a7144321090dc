//! The default care-home scenario end to end: planning, simulating two minutes at 25 frames per
//! second (frame quality included), fused tracking, and the closed loop with a moving pair (the
//! real-time factor is 120 s over the measured time); and the care-home evening's ten minutes
//! (scripted falls): simulating, fused tracking, and the event recogniser over the fused tracks,
//! whose time over the tracking's is the events' share of a run (`imss_system::events`).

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

fn evening(c: &mut Criterion) {
    let mut g = c.benchmark_group("care-home evening, 600 s");
    g.sample_size(10);
    let scenario = Scenario::care_home_evening();
    let system = System::new(scenario.clone()).expect("plans");
    g.bench_function("simulate", |b| b.iter(|| system.simulate(Dithering::Off).expect("simulates")));
    let streams = system.simulate(Dithering::Off).expect("simulates");
    g.bench_function("track fused", |b| b.iter(|| system.track(&streams, Mode::Fused).expect("tracks")));
    let tracks = system.track(&streams, Mode::Fused).expect("tracks").tracks;
    g.bench_function("recognise events", |b| {
        b.iter(|| imss_system::recognise(&scenario, &tracks).expect("recognises"))
    });
    g.finish();
}

criterion_group!(benches, run, evening);
criterion_main!(benches);
