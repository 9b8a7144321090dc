//! Plan the fewest stereo pairs on the wall rail of a 5 × 5 × 3 m room so that every floor
//! point at 0.5 m spacing (a person as a tetrahedron: head and feet) is seen by at least one
//! pair within its depth accuracy, then check the plan independently of the solver.
//!
//! `cargo run -p coverage-ilp --release --example plan_a_room`

use coverage_ilp::presets::default_room;
use coverage_ilp::{solve, verify};

fn main() -> Result<(), coverage_ilp::Error> {
    let (planner, positions) = default_room()?;
    let built = planner.build(planner.targets(&positions)?, 1)?;
    println!("{} candidate pairs, {} targets", built.candidates.len(), built.targets.len());
    let plan = solve(&built.instance, 30.0)?;
    println!(
        "{:?}: {} pairs (greedy: {}), proven lower bound {}",
        plan.status,
        plan.selected.len(),
        plan.greedy.map_or("none".to_owned(), |g| g.to_string()),
        plan.bound
    );
    for &s in &plan.selected {
        let c = &built.candidates[s];
        let (l, _) = c.poses;
        println!(
            "  mounts {:?}: left camera at ({:.2}, {:.2}, {:.2}) m, pan {:.0}°, tilt {:.0}°, baseline {:.2} m",
            c.mounts,
            l.position.x,
            l.position.y,
            l.position.z,
            l.pan.to_degrees(),
            l.tilt.to_degrees(),
            c.baseline
        );
    }
    let check = verify(&planner, &built, &plan.selected, 0.1)?;
    println!("independent check: {} of {} targets covered", check.covered, check.targets);
    Ok(())
}
