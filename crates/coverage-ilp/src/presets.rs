//! Ready-made rooms: the defaults of `imss plan` and `validate`, and the benchmarks.

use imss_core::Intrinsics;
use imss_core::nalgebra::Vector3;

use crate::camera::CameraModel;
use crate::error::Result;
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
/// all). Rooms of 5, 7 and
/// 10 m with one or two tilts and `k` of 1 or 2 are the instances on which the backends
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
