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
//! [`Floor::solve`] proves the optimum room by room (78 pairs in about 4 s on that floor,
//! criterion bench `planning`, where the joined search with SetCover stopped after 60 s at 79).
//!
//! # Solvers
//! Three backends ([`Backend`]) solve the same model; every solve has one time limit for all
//! its phases, and [`Status::Feasible`] carries the proven gap when the limit stops it.
//! - `microlp` (pure Rust, through `good_lp`), the default: nothing but the Rust toolchain is
//!   needed.
//! - [`Backend::SetCover`], our own exact covering solver (pure Rust): Lagrangian bounds of the
//!   covering and group rows (the groups' triangle cliques added) maximised by the volume
//!   algorithm; plans from a Lagrangian greedy with 2-for-1 exchanges, from refining around
//!   the best plan (Caprara, Fischetti & Toth 1999) and from a row-weighting local search (Gao
//!   et al. 2015); reduced-cost fixing; depth-first branch and bound on the averaged solution's
//!   most fractional candidate. [`solve_observed`] reports its incumbent and bound as it goes.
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
//! | 5 m, 1, 2 | 222 × 114 | 24 | 0.03 | 0.01 | 0.02 |
//! | 5 m, 2, 1 | 166 × 108 | 11 | 0.11 | 0.02 | 0.18 |
//! | 5 m, 2, 2 | 496 × 260 | 18 | 0.16 | 0.15 | 0.07 |
//! | 7 m, 1, 1 | 48 × 48 | 38 | 0.02 | 0.01 | 0.01 |
//! | 7 m, 1, 2 | 384 × 456 | 40 | 0.14 | 0.09 | 0.10 |
//! | 7 m, 2, 1 | 484 × 502 | 18 | 3.29 | 16.5 | 2.68 |
//! | 7 m, 2, 2 | 816 × 676 | 31 | 16.5 | > 60 (32) | 23.9 |
//! | 10 m, 1, 1 | 378 × 616 | 56 | 0.29 | 0.84 | 0.24 |
//! | 10 m, 1, 2 | 614 × 1146 | 80 | 1.83 | 6.27 | 0.97 |
//! | 10 m, 2, 1 | 874 × 1324 | 34 | 29.4 | > 60 (36) | > 60 (34) |
//! | 10 m, 2, 2 | 1292 × 1516 | ≤ 64 | > 120 (64) | > 60 (66) | > 60 (64) |
//! | 14 m, 1, 1 | 1020 × 3608 | 159 | 0.52 | 0.08 | 1.14 |
//! | 14 m, 1, 2 | 1020 × 3514 | 232 | 5.18 | 20.5 | > 60 (232) |
//! | 14 m, 2, 1 | 2040 × 3630 | 129 | 3.91 | 1.15 | > 60 (129) |
//! | 14 m, 2, 2 | 2040 × 3562 | ≤ 194 | > 120 (194) | > 60 (194) | > 60 (195) |
//!
//! The 14 m rows give the sizes before presolve and HiGHS's times from `highs_cover.py`. At
//! the limit each backend returns its best plan (in parentheses) with its proven gap.
//! `SetCover` is the fastest on the rooms up to 10 m where the instance is proven within
//! seconds, but not on the 14 m room: there the LP's bound is 229.0 against the optimum 232
//! (one tilt, k = 2) and 127.0 against 129 (two tilts, k = 1); `microlp`, with an LP at every
//! node, proves them in 21 s and 1.2 s, and ours, with Lagrangian bounds within 0.2 of the
//! LP's at the root and branching on the averaged subproblem solution, does not within 60 s.
//! On the 7 m, k = 2 instance its row-weighting local search, continued during the branch and
//! bound, finds the optimum after about 140 000 iterations, and the proof from there takes 11 s
//! (before the search was continued, the branch and bound had not found it in 60 s); criterion
//! (bench `planning`, the bench profile) gives 21.0 s, where HiGHS through highspy took 12.4 s and
//! 13.9 s on the same machine at the same time. On the 10 m rooms with two tilts its Lagrangian
//! bound (31.62 for k = 1; the LP's 31.83, the optimum 34) leaves a gap of more than two that
//! depth-first branching on single candidates does not close within 60 s. HiGHS does not close it
//! at the root either (its cuts leave the bound at the LP's): it proves the optimum in 456 nodes by
//! strong branching and by the square room's symmetry (it finds an orbitope: the room's reflections
//! map plans to plans), which this solver does not use yet. The branching rule is what it lacks:
//! with HiGHS's LP as the bound at every node of a depth-first search given the optimum
//! (`xtask/peers/lp_branching.py`, `figures/lp_branching.json`), branching on the most fractional
//! LP value leaves the instance unproven after 5030 nodes (150 s), strong branching (both
//! children's LPs for the eight most fractional) proves it in 571 nodes and 5131 LPs, and
//! reliability branching (Achterberg, Koch & Martin 2005: strong branching until a candidate's
//! pseudo-costs rest on two observations each way) in 661 nodes and 1293 LPs, 40 s, about HiGHS's
//! own 36.8 s. This solver's strong branching on short Lagrangian ascents ranked the candidates no
//! better than the averaged solution does. A child's LP re-solved from its parent's basis takes
//! HiGHS a median of 137 dual simplex iterations and 17 ms there, and `microlp`'s
//! `Solution::fix_var` 55 ms on the presolved instance: LP bounds at the nodes with reliability
//! branching is the next step. `microlp` stays the default: it is the faster on the 14 m room, and
//! a change of default changes the plan (another of the equally few pairs) of every room planned
//! with the defaults, and with it the system's figures. The depth test of the pair's actual
//! geometry (not the parallel approximation of earlier versions) changed these instances; the table
//! and the committed HiGHS figures are of the current model.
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
