//! Ready-made rooms: the defaults of `imss plan` and `validate`, and the benchmarks.

use imss_core::nalgebra::{Point3, Vector3};
use imss_core::{Aabb, Intrinsics};

use crate::camera::CameraModel;
use crate::error::Result;
use crate::floor::{Floor, FloorRoom};
use crate::instance::{Instance, Planner};
use crate::person::{TargetKind, Tetrahedron};
use crate::rail::Rail;
use crate::space::Space;

/// A person position `(x, y, heading)` (m, m, radians).
pub type Position = (f64, f64, f64);

/// A `width × depth × height` room with no obstacles, a rail 0.2 m below the ceiling every
/// 0.5 m (5 cm from the walls), pans −60°…60° every 30°, tilts −30° and −50°, 3.6 mm lenses on
/// 640 × 480 sensors of 6 µm pixels (0.3–9 m range, faces seen up to 75° off their normal),
/// baselines 0.5–1 m, a 10 cm depth-accuracy demand and a person 1.7 m tall (base radius
/// 0.3 m); person positions every `grid` metres at least 1 m from the walls, each with
/// headings 0 and π.
///
/// # Errors
/// Non-positive sizes or grid.
pub fn room(width: f64, depth: f64, height: f64, grid: f64) -> Result<(Planner, Vec<Position>)> {
    imss_core::check::positive("grid", grid)?;
    let deg = std::f64::consts::PI / 180.0;
    let planner = Planner {
        space: Space::new(Vector3::new(width, depth, height), vec![])?,
        camera: CameraModel::new(Intrinsics::new(3.6e-3, 6e-6, 640, 480)?, 0.3, 9.0, 75.0 * deg)?,
        rail: Rail {
            height: height - 0.2,
            spacing: 0.5,
            inset: 0.05,
            pans: [-60.0, -30.0, 0.0, 30.0, 60.0].map(|p| p * deg).to_vec(),
            tilts: vec![-30.0 * deg, -50.0 * deg],
            vergences: vec![0.0],
            corners: false,
        },
        b_min: 0.5,
        b_max: 1.0,
        accuracy: 0.1,
        person: Tetrahedron::new(0.3, 1.7)?,
        kind: TargetKind::Faces,
        lenses: Vec::new(),
        dither: 1,
    };
    let steps = |len: f64| ((len - 2.0) / grid + 1e-9).floor().max(0.0) as usize + 1;
    let (nx, ny) = (steps(width), steps(depth));
    let positions = (0..nx)
        .flat_map(|i| {
            (0..ny).flat_map(move |j| {
                [0.0, std::f64::consts::PI].map(move |h| (1.0 + grid * i as f64, 1.0 + grid * j as f64, h))
            })
        })
        .collect();
    Ok((planner, positions))
}

/// The default room of `imss plan`: [`room`]`(5, 5, 3, 0.5)`, 7 × 7 positions, 294
/// targets.
///
/// # Errors
/// Never for these constants; the `Result` carries the model's validation.
pub fn default_room() -> Result<(Planner, Vec<Position>)> {
    room(5.0, 5.0, 3.0, 0.5)
}

/// The solvers' scaling family: the covering core of [`room`]`(width, width, 3, 0.5)` with the
/// first `tilts` of its tilts (−30°, then −50°) and demand `k`: restricted to the targets some
/// plan can cover under the mount groups ([`Instance::coverable`]), and then without the groups
/// (a mount may carry several cameras; with the groups most of these rooms have no plan at
/// all). Rooms of 5, 7, 10
/// and 14 m with one or two tilts and `k` of 1 or 2 are the instances on which the backends
/// ([`Backend`]) are compared.
///
/// [`Backend`]: crate::Backend
///
/// # Errors
/// A non-positive width, `tilts` not 1 or 2, or `k` = 0.
pub fn scaling(width: f64, tilts: usize, k: u32) -> Result<Instance> {
    if !(1..=2).contains(&tilts) {
        return Err(crate::instance::bad("tilts", format!("{tilts} tilts: the family has 1 or 2")));
    }
    if k == 0 {
        return Err(crate::instance::bad("demand", "k = 0 asks for nothing"));
    }
    let (mut planner, positions) = room(width, width, 3.0, 0.5)?;
    planner.rail.tilts.truncate(tilts);
    let built = planner.build(planner.targets(&positions)?, k)?;
    let mut core = built.instance.coverable()?.0;
    core.conflicts.clear();
    Ok(core)
}

/// A care-home floor of 14 × 14 × 3 m for [`Floor`]: five bedrooms (4.5 × 4.5 m, the last
/// 5 × 4.5 m) and a day room (5 × 6 m), each of demand 1 with [`room`]'s cameras, rail and
/// positions; a corridor of 14 × 2 m across the middle (demand 1, positions along its axis);
/// five private bathrooms of 2.5 × 1.5 m (demand 0) beside the bedrooms; and in bedroom 1 a
/// wash corner of 0.8 × 0.8 m behind a 2 m screen (two occluding boxes), a privacy zone up to
/// 1.8 m (no position within 0.5 m of the screen). Gaps between the rooms are walls and
/// cupboards.
///
/// # Errors
/// Never for these constants; the `Result` carries the model's validation.
pub fn care_home_floor() -> Result<Floor> {
    let mut rooms = Vec::new();
    let mut add = |name: &str, origin: (f64, f64), (w, d): (f64, f64), demand: u32| -> Result<()> {
        let (planner, positions) = room(w, d, 3.0, 0.5)?;
        let positions = if demand == 0 { Vec::new() } else { positions };
        rooms.push(FloorRoom { name: name.into(), origin, planner, positions, demand, privacy: Vec::new() });
        Ok(())
    };
    let bedroom = (4.5, 4.5);
    let bathroom = (2.5, 1.5);
    add("bedroom-1", (0.0, 0.0), bedroom, 1)?;
    add("bedroom-2", (4.5, 0.0), bedroom, 1)?;
    add("day-room", (9.0, 0.0), (5.0, 6.0), 1)?;
    add("bathroom-1", (0.0, 4.5), bathroom, 0)?;
    add("bathroom-2", (4.5, 4.5), bathroom, 0)?;
    add("corridor", (0.0, 6.0), (14.0, 2.0), 1)?;
    add("bedroom-3", (0.0, 8.0), bedroom, 1)?;
    add("bedroom-4", (4.5, 8.0), bedroom, 1)?;
    add("bedroom-5", (9.0, 8.0), (5.0, 4.5), 1)?;
    add("bathroom-3", (0.0, 12.5), bathroom, 0)?;
    add("bathroom-4", (4.5, 12.5), bathroom, 0)?;
    add("bathroom-5", (9.0, 12.5), bathroom, 0)?;
    // Bedroom 1's wash corner, behind a 2 m screen on its two open sides.
    let corner = &mut rooms[0];
    corner.planner.space.obstacles.extend([
        Aabb::new(Point3::new(0.0, 3.65, 0.0), Point3::new(0.85, 3.7, 2.0))?,
        Aabb::new(Point3::new(0.8, 3.7, 0.0), Point3::new(0.85, 4.5, 2.0))?,
    ]);
    corner.privacy.push(Aabb::new(Point3::new(0.0, 3.7, 0.0), Point3::new(0.8, 4.5, 1.8))?);
    // Nobody stands within half a metre of the screen, as of a wall.
    corner.positions.retain(|&(x, y, _)| (x - 0.85).max(0.0).hypot((3.65 - y).max(0.0)) >= 0.5);
    Ok(Floor { rooms })
}
