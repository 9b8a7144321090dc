//! `imss plan`: plan the default room, a room file or a floor map of rooms (the plan as JSON and
//! SVG views), export its covering instance, or solve any instance file (the way other solvers
//! are compared).

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context as _, Result};
use coverage_ilp::presets::{Position, default_room};
use coverage_ilp::{
    Backend, Floor, Instance, Planner, Progress, Solution, SolveParams, Status, solve_observed, verify,
};
use serde::{Deserialize, Serialize};

/// A room file of `imss plan --room` (what `--print-room` prints for the default room): the
/// planner (room, camera, rail with its pans, tilts, vergences and corners, lens set,
/// baselines, accuracy, person), the person positions `[x, y, heading]` and the demand `k`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RoomFile {
    /// What is planned and how.
    pub planner: Planner,
    /// Person positions `(x, y, heading)` (m, m, radians).
    pub positions: Vec<Position>,
    /// Pairs each target needs.
    #[serde(default = "one")]
    pub demand: u32,
}

/// The demand of a room file without one.
fn one() -> u32 {
    1
}

impl RoomFile {
    /// The default 5 × 5 × 3 m room.
    ///
    /// # Errors
    /// Never for the preset's constants.
    pub fn default_room() -> Result<Self> {
        let (planner, positions) = default_room()?;
        Ok(Self { planner, positions, demand: 1 })
    }

    /// Reads a room file.
    ///
    /// # Errors
    /// An unreadable file; malformed JSON or an unknown field (with its line and column); no
    /// positions; a demand of 0.
    pub fn read(path: &std::path::Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
        let room: Self = serde_json::from_str(&text).with_context(|| format!("room file {}", path.display()))?;
        anyhow::ensure!(!room.positions.is_empty(), "room file {}: `positions` is empty", path.display());
        anyhow::ensure!(room.demand > 0, "room file {}: `demand` is 0, which asks for nothing", path.display());
        Ok(room)
    }

    /// The room's covering problem.
    ///
    /// # Errors
    /// Positions outside the room; an invalid planner (field named).
    pub fn build(&self) -> Result<coverage_ilp::Built> {
        Ok(self.planner.build(self.planner.targets(&self.positions)?, self.demand)?)
    }
}

/// Command-line options of `imss plan`.
#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    /// Write the set-cover instance of the room (the default 5 × 5 × 3 m room, or `--room`) to
    /// this file.
    #[arg(long, conflicts_with = "instance")]
    pub export: Option<PathBuf>,
    /// Plan this room file instead of the default room (see `--print-room`).
    #[arg(long, conflicts_with = "instance")]
    pub room: Option<PathBuf>,
    /// Print the default room as a room file (to edit, then plan with `--room`).
    #[arg(long, conflicts_with_all = ["instance", "export", "room", "out"])]
    pub print_room: bool,
    /// Plan this floor map instead of one room: rooms, each with its corner on the floor, its
    /// own planner, positions, demand (0: private) and privacy zones (see `--print-floor`).
    #[arg(long, conflicts_with_all = ["instance", "room"])]
    pub floor: Option<PathBuf>,
    /// Print the built-in 14 × 14 m care-home floor as a floor map (to edit, then plan with
    /// `--floor`).
    #[arg(long, conflicts_with_all = ["instance", "export", "room", "out", "floor", "print_room"])]
    pub print_floor: bool,
    /// Solve this instance file (`{"targets", "covers", "demand", "cost"?, "conflicts"?}`).
    #[arg(long)]
    pub instance: Option<PathBuf>,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
    /// Solver time limit (s), for every phase together.
    #[arg(long, default_value_t = 60.0)]
    pub time_limit: f64,
    /// The solver: `set-cover` (our own, the default, which shows its incumbent and bound as it
    /// goes), `microlp`, or `highs` (when built with the `highs` feature).
    #[arg(long, value_enum, default_value_t = Solver::SetCover)]
    pub solver: Solver,
    /// Where the room's plan goes (`plan.json`, `plan-top.svg`, `plan-side.svg`; a floor's:
    /// `floor.json`, `floor-top.svg`); default `imss-plan` in the current folder.
    #[arg(long, conflicts_with_all = ["export", "instance"])]
    pub out: Option<PathBuf>,
}

/// The solvers of `imss plan --solver`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Solver {
    /// `microlp` through `good_lp`.
    Microlp,
    /// Our own covering solver (Lagrangian and LP bounds, branch and bound); the default.
    SetCover,
    /// HiGHS (needs the `highs` feature).
    Highs,
}

impl Solver {
    fn backend(self) -> Result<Backend> {
        Ok(match self {
            Self::Microlp => Backend::Microlp,
            Self::SetCover => Backend::SetCover,
            #[cfg(feature = "highs")]
            Self::Highs => Backend::Highs,
            #[cfg(not(feature = "highs"))]
            Self::Highs => {
                anyhow::bail!("this imss was built without the `highs` feature: --solver highs is not available")
            }
        })
    }
}

/// Solves `inst` with the chosen solver under a spinner that shows the search's incumbent and
/// bound (on a terminal only).
fn solving(inst: &Instance, args: &Args) -> Result<Solution> {
    let params = SolveParams { backend: args.solver.backend()?, ..SolveParams::within(args.time_limit) }.check()?;
    let bar = crate::progress::spinner("solving the covering problem".to_owned());
    let sol = solve_observed(inst, &params, &mut |p: &Progress| {
        bar.set_message(format!(
            "solving: best plan {}, bound {:.2}, {} nodes, {} open",
            p.incumbent, p.bound, p.nodes, p.open
        ));
    });
    bar.finish_and_clear();
    Ok(sol?)
}

/// Plans `room` into `out`.
fn plan_room(out: &crate::output::OutputFolder, args: &Args, room: &RoomFile, caption: &str) -> Result<()> {
    let planner = &room.planner;
    let built = room.build()?;
    let start = Instant::now();
    let sol = solving(&built.instance, args)?;
    let seconds = start.elapsed().as_secs_f64();
    let check = verify(planner, &built, &sol.selected, 0.01)?;
    let pairs: Vec<_> = sol.selected.iter().map(|&s| built.candidates[s]).collect();
    let plan = serde_json::json!({
        "planner": planner,
        "solution": sol,
        "pairs": pairs,
        "check": check,
        "candidates": built.candidates.len(),
        "targets": built.targets.len(),
        "seconds": seconds,
    });
    let size = planner.space.room.hi();
    let centre = [(size.x / 2.0, size.y / 2.0, 0.0)];
    out.write("imss plan", |dir| {
        std::fs::write(dir.join("plan.json"), serde_json::to_string_pretty(&plan)? + "\n")?;
        crate::plan_views::write(
            &crate::plan_views::Scene { planner, built: &built, selected: &sol.selected, people: &centre, caption },
            &dir.join("plan-top.svg"),
            &dir.join("plan-side.svg"),
        )
    })?;
    println!(
        "{} pairs (greedy {}), {:?}, {} of {} targets pass the independent check, {seconds:.2} s; written to {}",
        sol.selected.len(),
        sol.greedy.map_or("none".into(), |g| g.to_string()),
        sol.status,
        check.covered,
        check.targets,
        out.path().display()
    );
    Ok(())
}

/// Reads a floor map file.
///
/// # Errors
/// An unreadable file; malformed JSON or an unknown field (with its line and column); a map
/// [`Floor::check`] rejects (the room and field named).
pub fn read_floor(path: &std::path::Path) -> Result<Floor> {
    let text = std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let floor: Floor = serde_json::from_str(&text).with_context(|| format!("floor map {}", path.display()))?;
    floor.check().with_context(|| format!("floor map {}", path.display()))?;
    Ok(floor)
}

/// The targets (joined numbering) no plan covers, room by room: how many, and the first's
/// place and person position, against the room's demand.
fn uncovered(floor: &Floor, built: &coverage_ilp::FloorBuilt, uncoverable: &[usize]) -> Result<String> {
    let per_room = built.split_targets(uncoverable)?;
    let parts: Vec<String> = floor
        .rooms
        .iter()
        .zip(&built.rooms)
        .zip(&per_room)
        .enumerate()
        .filter_map(|(r, ((room, b), here))| {
            let (b, &t) = (b.as_ref()?, here.first()?);
            let target = &b.targets[t];
            let p = target.point;
            Some(format!(
                "rooms[{r}] ({}): {} of its {} targets are seen by fewer than its demand of {} candidate pairs (the first at ({:.2}, {:.2}, {:.2}) m, of person position {})",
                room.name,
                here.len(),
                b.targets.len(),
                room.demand,
                p.x,
                p.y,
                p.z,
                target.position
            ))
        })
        .collect();
    Ok(parts.join("; "))
}

/// Plans `floor` into `out`: the rooms planned together ([`Floor::solve`]), checked room by
/// room by re-projection and for cameras that see into a privacy zone.
fn plan_floor(out: &crate::output::OutputFolder, args: &Args, floor: &Floor, caption: &str) -> Result<()> {
    let start = Instant::now();
    let built = floor.build()?;
    let params = SolveParams { backend: args.solver.backend()?, ..SolveParams::within(args.time_limit) }.check()?;
    let bar = crate::progress::spinner(format!("solving the floor's {} rooms one by one", floor.rooms.len()));
    let sol = floor.solve(&built, &params);
    bar.finish_and_clear();
    let sol = sol?;
    let seconds = start.elapsed().as_secs_f64();
    if let Status::Infeasible { uncoverable } = &sol.status {
        anyhow::bail!("the floor's demand cannot be met: {}", uncovered(floor, &built, uncoverable)?);
    }
    let check = floor.verify(&built, &sol.selected, 0.01)?;
    let per_room = built.split(&sol.selected)?;
    let rooms: Vec<_> = floor
        .rooms
        .iter()
        .zip(&built.rooms)
        .zip(per_room.iter().zip(&check.rooms))
        .map(|((r, b), (chosen, c))| {
            let pairs: Vec<_> = b.iter().flat_map(|b| chosen.iter().map(|&s| b.candidates[s])).collect();
            serde_json::json!({"name": r.name, "demand": r.demand, "pairs": pairs, "check": c})
        })
        .collect();
    let plan = serde_json::json!({
        "floor": floor,
        "solution": sol,
        "rooms": rooms,
        "peeking": check.peeking,
        "candidates": built.instance.covers.len(),
        "targets": built.instance.targets,
        "seconds": seconds,
    });
    out.write("imss plan", |dir| {
        std::fs::write(dir.join("floor.json"), serde_json::to_string_pretty(&plan)? + "\n")?;
        crate::plan_views::write_floor(floor, &built, &sol.selected, caption, &dir.join("floor-top.svg"))
    })?;
    println!(
        "{} pairs in {} rooms (bound {:.1}), {:?}; smallest share of a room's targets passing the independent check {:.3}, {} cameras seeing into a privacy zone; {seconds:.2} s; written to {}",
        sol.selected.len(),
        floor.rooms.len(),
        sol.bound,
        sol.status,
        check.share(),
        check.peeking,
        out.path().display()
    );
    Ok(())
}

/// Writes `instance` (of `what`: the room, or the floor's rooms) to `path`.
fn export(instance: &Instance, what: &str, path: &std::path::Path) -> Result<()> {
    std::fs::write(path, serde_json::to_string(instance)? + "\n")
        .with_context(|| format!("writing {}", path.display()))?;
    println!("{} candidates, {} targets{what} written to {}", instance.covers.len(), instance.targets, path.display());
    Ok(())
}

/// Runs the task.
///
/// # Errors
/// Unreadable or invalid files; solver failures.
pub fn run(args: &Args) -> Result<()> {
    if args.print_room {
        println!("{}", serde_json::to_string_pretty(&RoomFile::default_room()?)?);
        return Ok(());
    }
    if args.print_floor {
        println!("{}", serde_json::to_string_pretty(&coverage_ilp::presets::care_home_floor()?)?);
        return Ok(());
    }
    if let Some(path) = &args.floor {
        let floor = read_floor(path)?;
        if let Some(to) = &args.export {
            return export(&floor.build()?.instance, &format!(" of {} rooms", floor.rooms.len()), to);
        }
        let dir = args.out.clone().unwrap_or_else(|| PathBuf::from("imss-plan"));
        let folder = crate::output::OutputFolder::claim(&dir)?;
        return plan_floor(&folder, args, &floor, &format!("floor map {}", path.display()));
    }
    let (room, caption) = match &args.room {
        Some(path) => (RoomFile::read(path)?, format!("room file {}", path.display())),
        None => (RoomFile::default_room()?, "default 5 × 5 × 3 m room".to_owned()),
    };
    if let Some(path) = &args.export {
        return export(&room.build()?.instance, "", path);
    }
    let Some(path) = args.instance.as_ref() else {
        let dir = args.out.clone().unwrap_or_else(|| PathBuf::from("imss-plan"));
        let folder = crate::output::OutputFolder::claim(&dir)?;
        return plan_room(&folder, args, &room, &caption);
    };
    let text = std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let inst = Instance::from_json(&text)?;
    let start = Instant::now();
    let sol = solving(&inst, args)?;
    let seconds = start.elapsed().as_secs_f64();
    let (status, gap) = match &sol.status {
        Status::Optimal => ("optimal", 0.0),
        Status::Feasible { gap } => ("feasible", *gap),
        Status::Infeasible { .. } => ("infeasible", f64::NAN),
        _ => ("unknown", f64::NAN),
    };
    if args.json {
        // A number only where it is defined: an infeasible instance has no objective or gap,
        // and lists the targets no candidate set can cover instead.
        let mut out = serde_json::json!({"status": status, "seconds": seconds, "selected": sol.selected});
        for (key, v) in [("objective", sol.objective), ("gap", gap), ("bound", sol.bound)] {
            if v.is_finite() {
                out[key] = serde_json::json!(v);
            }
        }
        if let Some(g) = sol.greedy {
            out["greedy"] = serde_json::json!(g);
        }
        if let Status::Infeasible { uncoverable } = &sol.status {
            out["uncoverable"] = serde_json::json!(uncoverable);
        }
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
