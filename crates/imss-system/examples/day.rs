//! A simulated day of the care-home room: the evening of normal activity
//! (`Scenario::care_home_normal_evening`: walking, standing, crouching, sitting, lying in bed,
//! leaving) as ten-minute runs of one room (planned once, [`System::reseeded`] at each run's
//! seed), each simulated and tracked by fused sensing with its events recognised as the room
//! runs them ([`System::events`]: no scores against the truth), the runs shared among the
//! machine's cores. Prints the false fall alarms per day and the time the day took.
//!
//! `cargo run -p imss-system --release --example day -- 24` (hours; one when not given)

use std::time::Instant;

use imss_system::{Dithering, EventKind, Mode, Scenario, System};
use rayon::prelude::*;

/// One ten-minute run of normal activity at `seed`: its false fall alarms and its hours.
fn evening(room: &System, seed: u64) -> Result<(usize, f64), imss_system::Error> {
    let system = room.reseeded(seed)?;
    let streams = system.simulate(Dithering::Off)?;
    let events = system.events(&streams, Mode::Fused)?;
    let falls = events.iter().filter(|e| e.kind == EventKind::Fall).count();
    Ok((falls, system.scenario().duration / 3600.0))
}

fn main() -> Result<(), imss_system::Error> {
    let hours: f64 = std::env::args().nth(1).and_then(|a| a.parse().ok()).filter(|h: &f64| *h > 0.0).unwrap_or(1.0);
    let runs = (hours * 6.0).ceil() as usize;
    let start = Instant::now();
    let room = System::new(Scenario::care_home_normal_evening())?;
    let results = (0..runs).into_par_iter().map(|k| evening(&room, 1000 + k as u64)).collect::<Result<Vec<_>, _>>()?;
    let falls: usize = results.iter().map(|r| r.0).sum();
    let simulated: f64 = results.iter().map(|r| r.1).sum();
    println!(
        "{simulated:.1} h of normal activity ({runs} runs of 10 min on {} cores) in {:.1} s: {falls} false fall alarms ({:.2} a day)",
        rayon::current_num_threads(),
        start.elapsed().as_secs_f64(),
        falls as f64 / simulated * 24.0
    );
    Ok(())
}
