//! The whole system in the built-in care-home room for 20 s: pairs planned on the rail,
//! simulated stereo detections and RFID fixes, and the people tracked by vision alone, RFID
//! alone and both fused, each scored against the truth.
//!
//! `cargo run -p imss-system --release --example care_home`

use imss_system::Dithering;
use imss_system::{Mode, Scenario, System};

fn main() -> Result<(), imss_system::Error> {
    let mut scenario = Scenario::care_home();
    scenario.duration = 20.0;
    let system = System::new(scenario)?;
    println!(
        "{} pairs planned, covering {} of {} floor points",
        system.plan().pairs.len(),
        system.plan().covered,
        system.plan().points
    );
    let streams = system.simulate(Dithering::Off)?;
    for mode in Mode::ALL {
        let score = system.track(&streams, mode)?;
        let people: Vec<String> =
            score.per_person.iter().map(|(name, p)| format!("{name} {:.0} %", 100.0 * p.tracked)).collect();
        println!(
            "{:>6}: mean OSPA {:.3} m, GOSPA {:.3} m, {} label switches; tracked: {}",
            mode.name(),
            score.mean_ospa,
            score.mean_gospa,
            score.switches,
            people.join(", ")
        );
    }
    Ok(())
}
