//! Planning the stereo pairs of a room (J. Chen, Papers V and VI).
//!
//! The person is a tetrahedron whose three upward faces must each be seen by a stereo pair;
//! cameras ride on a rail around the upper walls; a camera sees a face when it lies in its field
//! of view (spherical coordinates about the optical axis), within range, facing it and
//! unoccluded; a stereo pair covers the face when both cameras see it and its depth quantisation
//! step (from `stereo-geom`) is within the required accuracy. The binary coverage data are
//! computed once (in parallel) and the number of pairs is minimised by integer linear
//! programming:
//! ```math
//! \min \sum_s x_s \quad \text{s.t.} \quad \sum_{s \ni t} x_s \ge k\ \ \forall t, \qquad
//! \sum_{s \ni m} x_s \le 1\ \ \forall \text{ mounts } m, \qquad x_s \in \{0,1\}.
//! ```
//!
//! | concept | items |
//! | --- | --- |
//! | space | [`Space`], [`Aabb`] (from `imss-core`) |
//! | person | [`Tetrahedron`], [`Target`], [`TargetKind`] |
//! | cameras and rail | [`CameraModel`], [`CameraPose`], [`Rail`], [`Mount`], [`StereoCandidate`], [`candidates`] |
//! | instance | [`Planner`], [`Built`], [`Instance`], [`Demand`]; its bounds [`MAX_TARGETS`], [`MAX_CANDIDATES`], [`MAX_ENTRIES`], [`MAX_COST`] |
//! | solving | [`greedy`], [`solve`], [`solve_with`], [`SolveParams`], [`SolveConfig`], [`Backend`], [`presolve`], [`Presolved`], [`max_coverage`], [`max_coverage_with`], [`Covered`], [`brute_force`], [`Solution`], [`Status`], [`MAX_TIME_LIMIT`], [`GRACE`] |
//! | moving cameras | [`MovingPlan`], [`MovingStep`], [`Planner::plan_moving`], [`Planner::retarget`], [`Retarget`] |
//! | plan views | [`FloorMap`], [`Planner::floor_map`] |
//! | checking | [`verify`], [`CheckReport`] |
//! | ready-made rooms | [`presets`] |
//!
//! # Example
//! ```
//! use coverage_ilp::{Demand, Instance, Status, greedy, solve};
//! // Four targets; candidate 3 covers three of them but conflicts with candidate 0.
//! let inst = Instance {
//!     targets: 4,
//!     covers: vec![vec![0, 1], vec![2], vec![0, 3], vec![1, 2, 3]],
//!     demand: Demand::Uniform(1),
//!     cost: None,
//!     conflicts: vec![vec![0, 3]],
//! };
//! let plan = solve(&inst, 5.0)?;
//! assert_eq!(plan.status, Status::Optimal);
//! assert_eq!(plan.objective, 2.0); // {2, 3} or an equivalent pair
//! assert!(greedy(&inst).is_some());
//! # Ok::<(), coverage_ilp::Error>(())
//! ```
//!
//! Before solving, [`presolve`] drops dominated targets and candidates; an objective with
//! integer costs is proven optimal as soon as incumbent − bound < 1. Cameras may also move:
//! [`Planner::plan_moving`] keeps a path of person positions covered with the fewest pairs
//! while minimising rail travel (an assignment ILP per step).
//!
//! # Solvers
//! The pure-Rust `microlp` backend is the default, so nothing but the Rust toolchain is needed.
//! The `highs` feature adds the `Backend::Highs` variant of [`Backend`] (HiGHS through `good_lp`; building it needs
//! `cmake` and `libclang-dev`). Every solve has a time limit; [`Status::Feasible`] carries the
//! gap to the LP-relaxation bound when the limit stops it.
//!
//! # Where we depart from the thesis
//! Papers V and VI's constraint equations are not available; the formulation is reconstructed
//! (after Hörster & Lienhart's camera-placement ILP). The spherical field of view is the box
//! inscribed in the rectangular frustum (the paper's box is slightly generous at the corners),
//! and a stereo pair is two mounts on one wall with a shared pan and tilt. Paper V's rooms,
//! angles and grids are unknown; [`presets`] holds the rooms we use instead.
//!
//! # References
//! - J. Chen et al., "Optimal camera planning under versatile user constraints in multi-camera
//!   image processing systems", VISAPP 2007 (Paper V), and Paper VI (variable baseline).
//! - E. Hörster, R. Lienhart, "On the optimal placement of multiple visual sensors", VSSN 2006.
#![deny(missing_docs)]
#![forbid(unsafe_code)]

pub use crate::{
    camera::{CameraModel, CameraPose},
    check::{CheckReport, verify},
    error::{Error, Result},
    instance::{Built, Demand, Instance, MAX_CANDIDATES, MAX_COST, MAX_ENTRIES, MAX_TARGETS, Planner},
    map::FloorMap,
    moving::{CHANGE, MovingPlan, MovingStep, Retarget},
    person::{Target, TargetKind, Tetrahedron},
    presolve::{Presolved, presolve},
    rail::{Mount, Rail, StereoCandidate, candidates},
    solve::{
        Backend, Covered, GRACE, MAX_TIME_LIMIT, Solution, SolveConfig, SolveParams, Status, brute_force, greedy,
        max_coverage, max_coverage_with, solve, solve_with,
    },
    space::Space,
};
pub use imss_core::Aabb;
pub use stereo_geom::{self, imss_core, nalgebra};

mod camera;
mod check;
mod error;
mod instance;
mod map;
mod moving;
mod person;
pub mod presets;
mod presolve;
mod rail;
mod solve;
mod space;

/// The README's example, compiled and run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
