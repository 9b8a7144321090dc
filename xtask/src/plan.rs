//! `cargo xtask plan`: export the covering instance of the default room, or solve any instance
//! file (the way other solvers are compared).

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context as _, Result};
use coverage_ilp::imss_core::Intrinsics;
use coverage_ilp::nalgebra::Vector3;
use coverage_ilp::{CameraModel, Instance, Planner, Rail, Space, Status, TargetKind, Tetrahedron, solve};

/// Command-line options of `cargo xtask plan`.
#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    /// Write the set-cover instance of the default 5 × 5 × 3 m room to this file.
    #[arg(long, conflicts_with = "instance")]
    pub export: Option<PathBuf>,
    /// Solve this instance file (`{"targets", "covers", "demand", "cost"?, "conflicts"?}`).
    #[arg(long)]
    pub instance: Option<PathBuf>,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
    /// Solver time limit (s).
    #[arg(long, default_value_t = 60.0)]
    pub time_limit: f64,
}

/// A person position `(x, y, heading)`.
pub type Position = (f64, f64, f64);

/// The default room: 5 × 5 × 3 m, rail at 2.8 m every 0.5 m, pans every 30°, tilts −30°/−50°,
/// 3.6 mm lenses on 640 × 480 × 6 µm sensors, baselines 0.5–1 m, 10 cm depth accuracy, a person
/// (tetrahedron 0.3 m × 1.7 m) on a 0.5 m grid with two headings.
///
/// # Errors
/// Never for these constants; the `Result` carries the model's validation.
pub fn default_room() -> Result<(Planner, Vec<Position>)> {
    let deg = std::f64::consts::PI / 180.0;
    let planner = Planner {
        space: Space::new(Vector3::new(5.0, 5.0, 3.0), vec![])?,
        camera: CameraModel::new(Intrinsics::new(3.6e-3, 6e-6, 640, 480)?, 0.3, 9.0, 75.0 * deg)?,
        rail: Rail {
            height: 2.8,
            spacing: 0.5,
            inset: 0.05,
            pans: [-60.0, -30.0, 0.0, 30.0, 60.0].map(|p| p * deg).to_vec(),
            tilts: vec![-30.0 * deg, -50.0 * deg],
        },
        b_min: 0.5,
        b_max: 1.0,
        accuracy: 0.1,
        person: Tetrahedron::new(0.3, 1.7)?,
        kind: TargetKind::Faces,
    };
    let positions = (0..7)
        .flat_map(|i| {
            (0..7).flat_map(move |j| {
                [0.0, std::f64::consts::PI].map(move |h| (1.0 + 0.5 * i as f64, 1.0 + 0.5 * j as f64, h))
            })
        })
        .collect();
    Ok((planner, positions))
}

/// Runs the task.
///
/// # Errors
/// Unreadable or invalid files; solver failures.
pub fn run(args: &Args) -> Result<()> {
    if let Some(path) = &args.export {
        let (planner, positions) = default_room()?;
        let built = planner.build(planner.targets(&positions)?, 1)?;
        std::fs::write(path, serde_json::to_string(&built.instance)? + "\n")
            .with_context(|| format!("writing {}", path.display()))?;
        println!(
            "{} candidates, {} targets written to {}",
            built.instance.covers.len(),
            built.instance.targets,
            path.display()
        );
        return Ok(());
    }
    let path = args.instance.as_ref().context("give --export FILE or --instance FILE")?;
    let text = std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let inst = Instance::from_json(&text)?;
    let start = Instant::now();
    let sol = solve(&inst, args.time_limit)?;
    let seconds = start.elapsed().as_secs_f64();
    let (status, gap) = match &sol.status {
        Status::Optimal => ("optimal", 0.0),
        Status::Feasible { gap } => ("feasible", *gap),
        Status::Infeasible { .. } => ("infeasible", f64::NAN),
        _ => ("unknown", f64::NAN),
    };
    if args.json {
        let out = serde_json::json!({"status": status, "objective": sol.objective, "greedy": sol.greedy, "gap": gap, "seconds": seconds, "selected": sol.selected});
        println!("{out}");
    } else {
        println!(
            "{status}: objective {} (greedy {}), gap {gap:.3}, LP bound {:.3}, {seconds:.3} s, selected {:?}",
            sol.objective,
            sol.greedy.map_or("none".into(), |g| g.to_string()),
            sol.bound,
            sol.selected
        );
        if let Status::Infeasible { uncoverable } = &sol.status {
            println!("targets no candidate set can cover: {uncoverable:?}");
        }
    }
    Ok(())
}
