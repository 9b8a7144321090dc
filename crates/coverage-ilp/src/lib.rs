//! Planning the stereo pairs of a room (J. Chen, Papers V and VI).
//!
//! The person is a tetrahedron whose three upward faces must each be seen by a stereo pair;
//! cameras ride on a rail around the upper walls; a camera sees a face when it lies in its field
//! of view (spherical coordinates about the optical axis), within range, facing it and
//! unoccluded; a stereo pair covers the face when both cameras see it and its depth quantisation
//! step is within the required accuracy. The step is `stereo-geom`'s
//! [`StereoPair::depth_interval`](stereo_geom::StereoPair::depth_interval) for the pair's actual
//! geometry: the distance along the viewing ray between the quantised iso-disparity surfaces
//! `$D = u_l - u_r = k\,p + D_0$` that bracket the target, for parallel pairs, convergent pairs
//! and pairs across a corner alike.
//!
//! The design space: pairs of two mounts with a baseline in `$[B_{min}, B_{max}]$` on one wall or
//! (with [`Rail::corners`]) on two adjacent walls; the pair's azimuth `$\psi_0$` is its
//! baseline's inward normal, and with pan offset `$\phi$` and vergence `$v$` from
//! [`Rail::vergences`] the cameras look along `$\psi_0 + \phi \mp v/2$` (left, right) at one tilt;
//! both carry one lens of [`Planner::lenses`] (focal lengths on the camera's sensor, with the
//! fields of view they give). With [`Planner::dither`] `$= N$` stages per camera (Papers II,
//! III) every pair fuses `$N^2$` image pairs whose grids are offset by `$k\,p/N$`: the levels
//! `$D_k$` are `$p/N$` apart, and the step shrinks by `$N$` to first order (the thesis's
//! two-stage dither halves it). The binary coverage data are computed once (in parallel) and the
//! number of pairs is minimised by integer linear programming:
//! ```math
//! \min \sum_s x_s \quad \text{s.t.} \quad \sum_{s \ni t} x_s \ge k\ \ \forall t, \qquad
//! \sum_{s \ni m} x_s \le 1\ \ \forall \text{ mounts } m, \qquad x_s \in \{0,1\}.
//! ```
//!
//! | concept | items |
//! | --- | --- |
//! | space | [`Space`], [`Aabb`] (from `imss-core`) |
//! | person | [`Tetrahedron`], [`Target`], [`TargetKind`] |
//! | cameras and rail | [`CameraModel`], [`CameraPose`], [`Frustum`], [`Rail`] (pans, tilts, vergences, corners), [`Mount`], [`StereoCandidate`], [`candidates`] |
//! | lenses and depth | [`Planner::lenses`], [`Planner::dither`], [`MAX_DITHER`], [`Planner::models`], [`Planner::pair`], [`Planner::depth_step`] |
//! | instance | [`Planner`], [`Built`], [`Instance`], [`Demand`]; its bounds [`MAX_TARGETS`], [`MAX_CANDIDATES`], [`MAX_ENTRIES`], [`MAX_COST`] |
//! | solving | [`greedy`], [`solve`], [`solve_with`], [`solve_observed`], [`Progress`], [`SolveParams`], [`SolveConfig`], [`Backend`], [`presolve`], [`Presolved`], [`max_coverage`], [`max_coverage_with`], [`Covered`], [`brute_force`], [`Solution`], [`Status`], [`MAX_TIME_LIMIT`], [`GRACE`], [`PACKING_CHECK`] |
//! | moving cameras | [`MovingPlan`], [`MovingStep`], [`Planner::plan_moving`], [`Planner::retarget`], [`Retarget`] |
//! | a floor of rooms | [`Floor`], [`FloorRoom`], [`FloorBuilt`], [`FloorCheck`], [`PRIVACY_GRID`], [`on_floor`], [`presets::care_home_floor`] |
//! | plan views | [`FloorMap`], [`Planner::floor_map`] |
//! | checking | [`verify`], [`CheckReport`], [`MARCH`] |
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
//! A whole floor ([`Floor`], e.g. [`presets::care_home_floor`]: five bedrooms, a day room, a
//! corridor and five private bathrooms on 14 × 14 m) is a set of rectangular rooms that must
//! not overlap, each with its own planner, demand (0 for a private room) and privacy zones (no
//! camera of an offered pair sees them); the rooms' instances are joined, and
//! [`Floor::solve`] proves the optimum room by room (78 pairs on that floor in 0.7 s after
//! building it, where the joined search takes 3.9 s; test profile, criterion bench `planning`
//! for building and solving).
//!
//! # Solvers
//! Three backends ([`Backend`]) solve the same model; every solve has one time limit for all
//! its phases, and [`Status::Feasible`] carries the proven gap when the limit stops it.
//! - `microlp` (pure Rust, through `good_lp`): a general branch and bound over its dual simplex.
//! - [`Backend::SetCover`], the default, our own exact covering solver (pure Rust): at the root, Lagrangian
//!   bounds of the covering and group rows (the groups' triangle cliques added) maximised by the
//!   volume algorithm, plans from a Lagrangian greedy with 2-for-1 exchanges, from refining
//!   around the best plan (Caprara, Fischetti & Toth 1999) and from a row-weighting local
//!   search (Gao et al. 2015), and reduced-cost fixing; below it, depth-first branch and bound
//!   with each node's LP re-solved from its parent's basis (`microlp`'s dual simplex) and
//!   reliability branching (Achterberg, Koch & Martin 2005). [`solve_observed`] reports its
//!   incumbent and bound as it goes.
//! - HiGHS (C++, feature `highs`, through `good_lp`; building it needs `cmake` and
//!   `libclang-dev`).
//!
//! Before any backend, infeasibility is diagnosed: the targets with fewer covering candidates
//! than their demand, or (demand up to [`PACKING_CHECK`]) with no `$k_t$` of them on distinct
//! mounts, are named ([`Status::Infeasible`]), and [`Instance::coverable`] drops them.
//!
//! Seconds to a proven optimum on the scaling family ([`presets::scaling`]; sizes after
//! presolve; each backend after our presolve, one thread, test profile, this project's 2-core
//! machine, limits 60 s, HiGHS 120 s; `>` marks the limit, with the plan then returned).
//! HiGHS run on the raw instances by `xtask/peers/highs_cover.py` (highspy) gives similar
//! times; the claim `coverage.solver.highs` checks the optima:
//!
//! | room, tilts, k | candidates × targets | optimum | HiGHS 1.16 | microlp | SetCover |
//! | --- | --- | --- | --- | --- | --- |
//! | 5 m, 1, 1 | 22 × 22 | 22 | 0.00 | 0.00 | 0.00 |
//! | 5 m, 1, 2 | 222 × 114 | 24 | 0.03 | 0.01 | 0.01 |
//! | 5 m, 2, 1 | 166 × 108 | 11 | 0.11 | 0.02 | 0.07 |
//! | 5 m, 2, 2 | 496 × 260 | 18 | 0.16 | 0.15 | 0.05 |
//! | 7 m, 1, 1 | 48 × 48 | 38 | 0.02 | 0.01 | 0.01 |
//! | 7 m, 1, 2 | 384 × 456 | 40 | 0.14 | 0.09 | 0.07 |
//! | 7 m, 2, 1 | 484 × 502 | 18 | 3.29 | 16.5 | 0.81 |
//! | 7 m, 2, 2 | 816 × 676 | 31 | 16.5 | > 60 (32) | 8.17 |
//! | 10 m, 1, 1 | 378 × 616 | 56 | 0.29 | 0.84 | 0.15 |
//! | 10 m, 1, 2 | 614 × 1146 | 80 | 1.83 | 6.27 | 0.72 |
//! | 10 m, 2, 1 | 874 × 1324 | 34 | 29.4 | > 60 (36) | 17.7 |
//! | 10 m, 2, 2 | 1292 × 1516 | ≤ 64 | > 120 (64) | > 60 (66) | > 60 (64) |
//! | 14 m, 1, 1 | 1020 × 3608 | 159 | 0.52 | 0.08 | 0.22 |
//! | 14 m, 1, 2 | 1020 × 3514 | 232 | 5.18 | 20.5 | 3.56 |
//! | 14 m, 2, 1 | 2040 × 3630 | 129 | 3.91 | 1.15 | 0.67 |
//! | 14 m, 2, 2 | 2040 × 3562 | ≤ 194 | > 120 (194) | > 60 (194) | > 60 (194) |
//!
//! The 14 m rows give the sizes before presolve and HiGHS's times from `highs_cover.py`. At
//! the limit each backend returns its best plan (in parentheses) with its proven gap.
//! `SetCover` proves every instance that HiGHS proves; the instances proven within a second
//! or two take either a few tenths of a second. Run side by side in one session (our solver in
//! the test profile, HiGHS through `highs_cover.py`'s model, both one thread), the five hardest
//! instances HiGHS proves took HiGHS / `SetCover`: 7 m, two tilts, k = 1 2.40 s / 0.81 s; k = 2
//! 12.9 s / 8.17 s; 10 m, two tilts, k = 1 25.8 s / 17.7 s; 14 m, one tilt, k = 2 4.39 s /
//! 3.56 s; 14 m, two tilts, k = 1 3.74 s / 0.67 s (times vary by up to a third between runs on
//! this machine). Criterion (bench `planning`, the bench profile, both after our presolve, HiGHS
//! through `good_lp` with one thread) gives 16.6 s [16.5, 16.7] for `SetCover` and 20.9 s
//! [19.5, 22.3] for HiGHS on the 10 m, two-tilt, k = 1 instance. On the 10 m room with two
//! tilts the LP's bound (31.83 for k = 1, the optimum 34) leaves a gap of more than two, and
//! on the 14 m room 229.0 against 232 (one tilt, k = 2) and 127.0 against 129 (two tilts,
//! k = 1); the root's Lagrangian bound is within 0.2 of the LP's.
//! What closes such gaps is the bound at the nodes and the branching rule:
//! - with Lagrangian bounds at the nodes (a short ascent from the parent's multipliers, this
//!   solver's earlier search), branching on the averaged subproblem solution's most fractional
//!   candidate left the 10 m, k = 1 instance unproven after 60 s, and reliability branching on
//!   those bounds proved it in 38 096 nodes and 253 s;
//! - with HiGHS's LP at every node of a depth-first search given the optimum
//!   (`xtask/peers/lp_branching.py`, `figures/lp_branching.json`), branching on the most
//!   fractional LP value leaves it unproven after 5030 nodes (150 s), strong branching (both
//!   children's LPs for the eight most fractional) proves it in 571 nodes and 5131 LPs, and
//!   reliability branching in 661 nodes and 1293 LPs;
//! - this solver, with `microlp`'s LP at the nodes and reliability branching (strong branching
//!   on the four leading candidates), proves it in 419 nodes, about 35 ms an LP (HiGHS
//!   re-solves a child in a median of 17 ms).
//!
//! HiGHS also finds the square room's symmetry (an orbitope: the room's reflections map plans
//! to plans), which this solver does not use. `SetCover` is the default; where two backends
//! prove the same fewest pairs they may choose different pairs (the system, whose figures were
//! made with `microlp`'s plans, keeps planning with `microlp`). The depth test of the pair's actual geometry (not the
//! parallel approximation of earlier versions) changed these instances; the table and the
//! committed HiGHS figures are of the current model.
//!
//! # Where we depart from the thesis
//! Papers V and VI's constraint equations are not available; the formulation is reconstructed
//! (after Hörster & Lienhart's camera-placement ILP). The spherical field of view is the box
//! inscribed in the rectangular frustum (the paper's box is slightly generous at the corners).
//! The two cameras of a pair share a tilt and a lens and turn symmetrically by half the vergence
//! (Paper V lets each camera take any azimuth; a vergence set with the pan set covers the
//! symmetric pairs of it); pairs across a corner are Paper VI's cameras on different walls, with
//! the same baseline bounds. Paper V's rooms, angles and grids are unknown; [`presets`] holds the
//! rooms we use instead. A dither is a setting of the whole room (every pair dithers, with
//! uniform stages on both cameras), not a choice per pair; its grid is the fused one, whatever
//! the actuation (a sensor shift, or Paper II's camera translation, whose offset holds at the
//! rough depth only). A floor map is rectangles (so it closes by construction; walls at any
//! angle are not modelled), and a camera sees only its own room (no view through a door).
//! Privacy zones are sampled on their faces: the planner's test on the zone grown by
//! [`PRIVACY_GRID`], the check's on a finer grid of the zone itself.
//!
//! # References
//! - J. Chen et al., "Optimal camera planning under versatile user constraints in multi-camera
//!   image processing systems", VISAPP 2007 (Paper V), and Paper VI (variable baseline).
//! - E. Hörster, R. Lienhart, "On the optimal placement of multiple visual sensors", VSSN 2006.
#![deny(missing_docs)]
#![forbid(unsafe_code)]

pub use crate::{
    branch::Progress,
    camera::{CameraModel, CameraPose, Frustum},
    check::{CheckReport, MARCH, verify},
    error::{Error, Result},
    floor::{Floor, FloorBuilt, FloorCheck, FloorRoom, PRIVACY_GRID, on_floor},
    instance::{Built, Demand, Instance, MAX_CANDIDATES, MAX_COST, MAX_DITHER, MAX_ENTRIES, MAX_TARGETS, Planner},
    map::FloorMap,
    moving::{CHANGE, MovingPlan, MovingStep, Retarget},
    person::{Target, TargetKind, Tetrahedron},
    presolve::{Presolved, presolve},
    rail::{Mount, Rail, StereoCandidate, candidates},
    solve::{
        Backend, Covered, GRACE, MAX_TIME_LIMIT, PACKING_CHECK, Solution, SolveConfig, SolveParams, Status,
        brute_force, greedy, max_coverage, max_coverage_with, solve, solve_observed, solve_with,
    },
    space::Space,
};
pub use imss_core::Aabb;
pub use stereo_geom::{self, imss_core, nalgebra};

mod branch;
mod camera;
mod check;
mod error;
mod floor;
mod instance;
mod lagrange;
mod lp;
mod map;
mod moving;
mod person;
pub mod presets;
mod presolve;
mod primal;
mod rail;
mod solve;
mod space;

/// The README's example, compiled and run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
