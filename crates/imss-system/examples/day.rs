//! A simulated day of the care-home room: the evening of `Scenario::care_home_evening` without
//! its falls (walking, standing, crouching, sitting, lying in bed, leaving), as ten-minute runs
//! of their own seeds, each simulated and tracked by fused sensing with its events recognised,
//! the runs shared among the machine's cores. Prints the false fall alarms per day and the
//! time the day took.
//!
//! `cargo run -p imss-system --release --example day -- 24` (hours; one when not given)

use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use imss_system::{Action, Dithering, EventKind, Mode, Scenario, System};

/// One ten-minute run of normal activity: its false fall alarms and its hours.
fn evening(seed: u64) -> Result<(usize, f64), imss_system::Error> {
    let mut scenario = Scenario::care_home_evening();
    scenario.seed = seed;
    for p in &mut scenario.people {
        p.actions.retain(|a| a.action != Action::Fall);
    }
    let system = System::new(scenario)?;
    let streams = system.simulate(Dithering::Off)?;
    let score = system.track(&streams, Mode::Fused)?;
    let falls = score.events.iter().filter(|e| e.kind == EventKind::Fall).count();
    Ok((falls, system.scenario().duration / 3600.0))
}

fn main() -> Result<(), imss_system::Error> {
    let hours: f64 = std::env::args().nth(1).and_then(|a| a.parse().ok()).filter(|h: &f64| *h > 0.0).unwrap_or(1.0);
    let runs = (hours * 6.0).ceil() as usize;
    let cores = std::thread::available_parallelism().map_or(1, |c| c.get()).min(runs);
    let start = Instant::now();
    // Each thread takes the next run as it finishes one; the results go back by run.
    let (next, results) = (AtomicUsize::new(0), Mutex::new((0..runs).map(|_| None).collect::<Vec<_>>()));
    std::thread::scope(|scope| {
        for _ in 0..cores {
            scope.spawn(|| {
                loop {
                    let k = next.fetch_add(1, Ordering::Relaxed);
                    if k >= runs {
                        break;
                    }
                    let result = evening(1000 + k as u64);
                    if let Ok(mut r) = results.lock() {
                        r[k] = Some(result);
                    }
                }
            });
        }
    });
    let (mut falls, mut simulated) = (0, 0.0);
    for r in results.into_inner().unwrap_or_default().into_iter().flatten() {
        let (f, h) = r?;
        falls += f;
        simulated += h;
    }
    println!(
        "{simulated:.1} h of normal activity ({runs} runs of 10 min on {cores} cores) in {:.1} s: {falls} false fall alarms ({:.2} a day)",
        start.elapsed().as_secs_f64(),
        falls as f64 / simulated * 24.0
    );
    Ok(())
}
