//! A floor of rooms planned together: a care home's bedrooms, bathrooms, day room and
//! corridor from one floor map.
//!
//! The map is a set of rectangular rooms on the floor (their corners `origin` in the floor's
//! frame), which must not overlap; gaps between them are walls, shafts and cupboards. Each room
//! is planned by its own [`Planner`] in its own frame: its rail runs along its own walls, and
//! its walls occlude everything beyond them, so a camera belongs to one room and sees only it.
//! Each room has its own demand `k` (0: a private room, where no pair is placed and none looks
//! in) and may hold privacy zones, boxes no camera of the room may see: a candidate pair either
//! of whose cameras sees a point of the faces of the zone grown by [`PRIVACY_GRID`] (sampled
//! as finely) is not offered, and the targets that fall in a zone are not demanded.
//!
//! The rooms' covering problems are joined into one [`Instance`] (targets and candidates
//! numbered room after room, a target's demand its room's), which any backend solves as it
//! stands; [`Floor::solve`] solves it room by room instead, since the rooms share no
//! candidate, target or mount: one time limit and one proven gap for the whole floor, and a
//! search per room far smaller than the joined one.

use imss_core::Aabb;
use imss_core::nalgebra::{Point3, Vector3};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::camera::CameraPose;
use crate::check::{CheckReport, verify};
use crate::error::Result;
use crate::instance::{Built, Demand, Instance, Planner, bad};
use crate::person::Target;
use crate::presets::Position;
use crate::solve::{Solution, SolveConfig, SolveParams, Status, gap, solve_with};

/// The spacing (m) of the points on a privacy zone's faces that the planner tests a camera
/// against; [`Floor::peeking`] checks on a grid 2.5 times finer.
pub const PRIVACY_GRID: f64 = 0.025;

/// One room of a floor.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FloorRoom {
    /// Its name (unique on the floor).
    pub name: String,
    /// Its corner on the floor (m): the room covers `[origin, origin + size]` in `x` and `y`.
    pub origin: (f64, f64),
    /// How it is planned, in its own frame (corner at the origin).
    pub planner: Planner,
    /// The person positions to be seen, in its frame.
    #[serde(default)]
    pub positions: Vec<Position>,
    /// How many pairs must see each target: 0 for a private room.
    pub demand: u32,
    /// Boxes of the room (its frame) that no camera may see.
    #[serde(default)]
    pub privacy: Vec<Aabb>,
}

/// A floor map: rooms that do not overlap.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Floor {
    /// The rooms.
    pub rooms: Vec<FloorRoom>,
}

/// A floor's joined instance and each room's own.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FloorBuilt {
    /// Each room's built instance, in the floor's order (`None` for a room of demand 0).
    pub rooms: Vec<Option<Built>>,
    /// The rooms' instances joined: room `r`'s candidates and targets follow room `r − 1`'s.
    pub instance: Instance,
}

impl FloorBuilt {
    /// The first joined index of each room's items (`count` of them in a built room, none in
    /// a room of demand 0), and one past the last room's.
    fn starts(&self, count: fn(&Built) -> usize) -> Vec<usize> {
        let mut starts = vec![0];
        for r in &self.rooms {
            starts.push(starts[starts.len() - 1] + r.as_ref().map_or(0, count));
        }
        starts
    }

    /// The first joined candidate index of each room, and one past the last room's.
    fn candidate_starts(&self) -> Vec<usize> {
        self.starts(|b| b.candidates.len())
    }

    /// Joined indices (of `count` items a room: candidates or targets, `noun` in an error)
    /// split by room, each in its room's own numbering; `field` names the list in an error.
    fn split_by(
        &self,
        joined: &[usize],
        count: fn(&Built) -> usize,
        (field, noun): (&str, &str),
    ) -> Result<Vec<Vec<usize>>> {
        let starts = self.starts(count);
        let total = starts[starts.len() - 1];
        let mut out = vec![Vec::new(); self.rooms.len()];
        for &s in joined {
            if s >= total {
                return Err(bad(field, format!("{noun} {s} of a floor of {total}")));
            }
            let r = starts.partition_point(|&b| b <= s) - 1;
            out[r].push(s - starts[r]);
        }
        Ok(out)
    }

    /// A plan of the joined instance split by room: each room's selected candidates, in its
    /// own numbering.
    ///
    /// # Errors
    /// A candidate index beyond the joined instance (field `selected`).
    pub fn split(&self, selected: &[usize]) -> Result<Vec<Vec<usize>>> {
        self.split_by(selected, |b| b.candidates.len(), ("selected", "candidate"))
    }

    /// Joined target indices (an infeasible plan's uncoverable ones) split by room, each in
    /// its room's own numbering ([`Built::targets`]).
    ///
    /// # Errors
    /// A target index beyond the joined instance (field `targets`).
    pub fn split_targets(&self, targets: &[usize]) -> Result<Vec<Vec<usize>>> {
        self.split_by(targets, |b| b.targets.len(), ("targets", "target"))
    }

    /// Per-room plans (each room's candidates in its own numbering, as [`FloorBuilt::split`]
    /// gives them) joined into one plan of the joined instance.
    ///
    /// # Errors
    /// Not one list per room (field `per_room`); a candidate beyond its room's, or any in a
    /// room of demand 0 (field `per_room[r]`).
    pub fn join(&self, per_room: &[Vec<usize>]) -> Result<Vec<usize>> {
        if per_room.len() != self.rooms.len() {
            return Err(bad("per_room", format!("{} lists for a floor of {} rooms", per_room.len(), self.rooms.len())));
        }
        let starts = self.candidate_starts();
        let mut joined = Vec::new();
        for (r, chosen) in per_room.iter().enumerate() {
            let n = starts[r + 1] - starts[r];
            if let Some(&s) = chosen.iter().find(|&&s| s >= n) {
                return Err(bad(format!("per_room[{r}]"), format!("candidate {s} of a room of {n}")));
            }
            joined.extend(chosen.iter().map(|&s| s + starts[r]));
        }
        Ok(joined)
    }
}

/// Whether the camera at `pose` sees a point of `zone`, in `planner`'s room with the camera
/// `model` of its lens: sampled on the zone's six faces, a millimetre inside, every `grid`
/// metres or closer. A camera outside the zone that sees a point inside it sees the point where
/// that ray enters it, on a face; the inset keeps a face that lies on an occluder (a screen)
/// behind it.
pub(crate) fn sees_zone(
    planner: &Planner,
    model: &crate::camera::CameraModel,
    pose: &CameraPose,
    zone: &Aabb,
    grid: f64,
) -> bool {
    const INSET: f64 = 1e-3;
    let (lo, hi) = (zone.lo() + Vector3::repeat(INSET), zone.hi() - Vector3::repeat(INSET));
    let steps = |a: f64, b: f64| ((b - a) / grid).ceil().max(1.0) as usize;
    let at = |a: f64, b: f64, n: usize, i: usize| a + (b - a) * i as f64 / n as f64;
    let frustum = pose.frustum(model);
    let sees = |point: Point3<f64>| frustum.sees(&Target { point, normal: None, position: 0 }, &planner.space);
    // Each axis in turn is held at its two ends while the other two sweep the face.
    (0..3).any(|axis| {
        let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
        let (nu, nv) = (steps(lo[u], hi[u]), steps(lo[v], hi[v]));
        [lo[axis], hi[axis]].into_iter().any(|w| {
            (0..=nu).any(|i| {
                (0..=nv).any(|j| {
                    let mut p = Point3::origin();
                    (p[axis], p[u], p[v]) = (w, at(lo[u], hi[u], nu, i), at(lo[v], hi[v], nv, j));
                    sees(p)
                })
            })
        })
    })
}

impl FloorRoom {
    /// The room's rectangle on the floor: `(x₀, y₀, x₁, y₁)`.
    pub fn footprint(&self) -> (f64, f64, f64, f64) {
        let size = self.planner.space.room.hi();
        (self.origin.0, self.origin.1, self.origin.0 + size.x, self.origin.1 + size.y)
    }

    /// Whether target `t` (room frame) lies in one of the room's privacy zones.
    fn private(&self, t: &Target) -> bool {
        self.privacy.iter().any(|z| z.contains(&t.point))
    }

    /// The room's instance: its targets outside the privacy zones, its candidates that see
    /// into none of them.
    fn build(&self, index: usize) -> Result<Built> {
        let field = |f: &str| format!("rooms[{index}] ({}).{f}", self.name);
        let targets = self.planner.targets(&self.positions).map_err(|e| bad(field("positions"), e.to_string()))?;
        let targets: Vec<Target> = targets.into_iter().filter(|t| !self.private(t)).collect();
        if targets.is_empty() {
            return Err(bad(field("positions"), "no target outside the privacy zones to be seen"));
        }
        let mut built = self.planner.build(targets, self.demand).map_err(|e| bad(field("planner"), e.to_string()))?;
        if !self.privacy.is_empty() {
            let models = self.planner.models()?;
            // The zones grown by the grid's spacing (within the room): a camera that glimpses
            // a zone between two samples of its faces sees the grown zone's.
            let room = &self.planner.space.room;
            let grown: Vec<Aabb> = self
                .privacy
                .iter()
                .map(|z| {
                    let g = Vector3::repeat(PRIVACY_GRID);
                    Aabb::new((z.lo() - g).sup(&room.lo()), (z.hi() + g).inf(&room.hi()))
                })
                .collect::<std::result::Result<_, _>>()?;
            // Each candidate is tested on its own (thousands of rays each): in parallel.
            let keep: Vec<bool> = built
                .candidates
                .par_iter()
                .map(|c| {
                    let model = &models[c.lens];
                    !grown.iter().any(|z| {
                        sees_zone(&self.planner, model, &c.poses.0, z, PRIVACY_GRID)
                            || sees_zone(&self.planner, model, &c.poses.1, z, PRIVACY_GRID)
                    })
                })
                .collect();
            built = keep_candidates(built, &keep);
        }
        Ok(built)
    }
}

/// `built` with only the candidates `keep` marks (the mount groups renumbered).
fn keep_candidates(built: Built, keep: &[bool]) -> Built {
    let mut index = vec![u32::MAX; keep.len()];
    let mut n = 0u32;
    for (s, &k) in keep.iter().enumerate() {
        if k {
            index[s] = n;
            n += 1;
        }
    }
    let Built { mounts, candidates, targets, instance } = built;
    let candidates = candidates.into_iter().zip(keep).filter(|(_, k)| **k).map(|(c, _)| c).collect();
    let covers = instance.covers.into_iter().zip(keep).filter(|(_, k)| **k).map(|(c, _)| c).collect();
    let conflicts = instance
        .conflicts
        .into_iter()
        .map(|g| g.into_iter().filter(|&s| keep[s as usize]).map(|s| index[s as usize]).collect::<Vec<u32>>())
        .filter(|g| g.len() > 1)
        .collect();
    Built { mounts, candidates, targets, instance: Instance { covers, conflicts, ..instance } }
}

impl Floor {
    /// Checks the map: at least one room, unique non-empty names, finite corners, rooms that
    /// do not overlap, privacy zones inside their room.
    ///
    /// # Errors
    /// The first offending field, named by room (`rooms[3] (bath-2).origin`).
    pub fn check(&self) -> Result<()> {
        if self.rooms.is_empty() {
            return Err(bad("rooms", "a floor needs at least one room"));
        }
        for (i, r) in self.rooms.iter().enumerate() {
            let field = |f: &str| format!("rooms[{i}] ({}).{f}", r.name);
            if r.name.trim().is_empty() {
                return Err(bad(format!("rooms[{i}].name"), "empty"));
            }
            if let Some(j) = self.rooms[..i].iter().position(|o| o.name == r.name) {
                return Err(bad(field("name"), format!("the name of rooms[{j}] too")));
            }
            if !(r.origin.0.is_finite() && r.origin.1.is_finite()) {
                return Err(bad(field("origin"), format!("{:?} is not finite", r.origin)));
            }
            r.planner.check().map_err(|e| bad(field("planner"), e.to_string()))?;
            for (z, zone) in r.privacy.iter().enumerate() {
                let inside = r.planner.space.room.contains(&zone.lo()) && r.planner.space.room.contains(&zone.hi());
                if !inside {
                    return Err(bad(field(&format!("privacy[{z}]")), "the zone does not lie in the room"));
                }
            }
            let (a0, b0, a1, b1) = r.footprint();
            for (j, o) in self.rooms[..i].iter().enumerate() {
                let (c0, d0, c1, d1) = o.footprint();
                let overlap = (a1.min(c1) - a0.max(c0)).min(b1.min(d1) - b0.max(d0));
                if overlap > 1e-9 {
                    return Err(bad(
                        field("origin"),
                        format!("the room overlaps rooms[{j}] ({}) by {overlap:.3} m", o.name),
                    ));
                }
            }
        }
        Ok(())
    }

    /// Builds every room's instance (rooms of demand 0 have none) and joins them.
    ///
    /// # Errors
    /// As [`Floor::check`]; a room whose build fails, or that has no target outside its
    /// privacy zones, named by room; a floor with no demand anywhere.
    pub fn build(&self) -> Result<FloorBuilt> {
        self.check()?;
        let rooms: Vec<Option<Built>> = self
            .rooms
            .iter()
            .enumerate()
            .map(|(i, r)| if r.demand == 0 { Ok(None) } else { r.build(i).map(Some) })
            .collect::<Result<_>>()?;
        let (mut covers, mut conflicts, mut demand) = (Vec::new(), Vec::new(), Vec::new());
        let (mut targets, mut candidates) = (0u32, 0u32);
        for (r, b) in self.rooms.iter().zip(&rooms) {
            let Some(b) = b else { continue };
            covers.extend(b.instance.covers.iter().map(|c| c.iter().map(|&t| t + targets).collect::<Vec<u32>>()));
            conflicts
                .extend(b.instance.conflicts.iter().map(|g| g.iter().map(|&s| s + candidates).collect::<Vec<u32>>()));
            demand.extend(std::iter::repeat_n(r.demand, b.instance.targets));
            targets += b.instance.targets as u32;
            candidates += b.instance.covers.len() as u32;
        }
        if demand.is_empty() {
            return Err(bad("rooms", "no room has a demand: there is nothing to plan"));
        }
        let instance =
            Instance { targets: demand.len(), covers, demand: Demand::PerTarget(demand), cost: None, conflicts };
        instance.validate()?;
        Ok(FloorBuilt { rooms, instance })
    }

    /// Solves `built` room by room with `config`'s backend: the optimum of the joined instance
    /// is the sum of the rooms' (they share no candidate, target or mount), and each room's
    /// search is far smaller (on [`care_home_floor`], with [`Backend::SetCover`], room by room
    /// proves 78 pairs in 0.7 s, the joined search in 3.9 s; test profile). Each room gets an
    /// equal share of the time still left; the plan is in the joined numbering, its bound the
    /// sum of the rooms', its status optimal when every room's is, infeasible (with the joined
    /// indices of the targets no plan covers) when any is.
    ///
    /// [`care_home_floor`]: crate::presets::care_home_floor
    /// [`Backend::SetCover`]: crate::Backend::SetCover
    ///
    /// # Errors
    /// As [`solve_with`], named by room.
    pub fn solve(&self, built: &FloorBuilt, config: &SolveConfig) -> Result<Solution> {
        let start = std::time::Instant::now();
        let starts = built.candidate_starts();
        let solving: Vec<(usize, &Built)> =
            built.rooms.iter().enumerate().filter_map(|(r, b)| b.as_ref().map(|b| (r, b))).collect();
        let (mut selected, mut objective, mut bound, mut greedy) = (Vec::new(), 0.0, 0.0, Some(0.0));
        let target_starts = built.starts(|b| b.targets.len());
        let (mut uncoverable, mut infeasible, mut optimal) = (Vec::new(), false, true);
        for (n, &(r, b)) in solving.iter().enumerate() {
            let left = config.time_limit - start.elapsed().as_secs_f64();
            let share = (left / (solving.len() - n) as f64).max(1e-3);
            let params = SolveParams { time_limit: share, ..**config }.check()?;
            let name = self.rooms.get(r).map_or("", |room| room.name.as_str());
            let sol =
                solve_with(&b.instance, &params).map_err(|e| bad(format!("rooms[{r}] ({name})"), e.to_string()))?;
            match &sol.status {
                Status::Infeasible { uncoverable: u } => {
                    infeasible = true;
                    uncoverable.extend(u.iter().map(|t| t + target_starts[r]));
                }
                Status::Feasible { .. } => optimal = false,
                Status::Optimal => {}
            }
            selected.extend(sol.selected.iter().map(|s| s + starts[r]));
            objective += sol.objective;
            bound += sol.bound;
            greedy = greedy.zip(sol.greedy).map(|(a, g)| a + g);
        }
        let status = if infeasible {
            Status::Infeasible { uncoverable }
        } else if optimal {
            Status::Optimal
        } else {
            Status::Feasible { gap: gap(objective, bound, true) }
        };
        if infeasible {
            (objective, bound, greedy) = (f64::NAN, f64::INFINITY, None);
            selected.clear();
        }
        Ok(Solution { status, selected, objective, greedy, bound })
    }

    /// Re-checks a floor plan (`selected` of the joined instance) room by room with
    /// [`verify`], and counts its cameras that see into a privacy zone ([`Floor::peeking`]).
    ///
    /// # Errors
    /// As [`FloorBuilt::split`] and [`verify`].
    pub fn verify(&self, built: &FloorBuilt, selected: &[usize], slack: f64) -> Result<FloorCheck> {
        let per_room = built.split(selected)?;
        let mut rooms = Vec::new();
        for ((r, b), chosen) in self.rooms.iter().zip(&built.rooms).zip(&per_room) {
            rooms.push(match b {
                Some(b) => Some(verify(&r.planner, b, chosen, slack)?),
                None => None,
            });
        }
        Ok(FloorCheck { rooms, peeking: self.peeking(built, selected)? })
    }

    /// The cameras of `selected` (joined numbering) that see into a privacy zone of their room,
    /// tested on a grid of its own, 2.5 times finer than the planner's ([`PRIVACY_GRID`]).
    ///
    /// # Errors
    /// As [`FloorBuilt::split`]; a lens outside its planner's set.
    pub fn peeking(&self, built: &FloorBuilt, selected: &[usize]) -> Result<usize> {
        let per_room = built.split(selected)?;
        let mut peeking = 0;
        for ((r, b), chosen) in self.rooms.iter().zip(&built.rooms).zip(&per_room) {
            let Some(b) = b else { continue };
            for &s in chosen {
                let c = &b.candidates[s];
                let model = r.planner.model_of(c)?;
                for pose in [&c.poses.0, &c.poses.1] {
                    if r.privacy.iter().any(|z| sees_zone(&r.planner, &model, pose, z, PRIVACY_GRID / 2.5)) {
                        peeking += 1;
                    }
                }
            }
        }
        Ok(peeking)
    }
}

/// The outcome of [`Floor::verify`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FloorCheck {
    /// Each room's check (`None` for a room of demand 0).
    pub rooms: Vec<Option<CheckReport>>,
    /// Selected cameras that see into a privacy zone.
    pub peeking: usize,
}

impl FloorCheck {
    /// The smallest covered share over the rooms with a demand.
    pub fn share(&self) -> f64 {
        self.rooms.iter().flatten().map(CheckReport::share).fold(1.0, f64::min)
    }
}

/// A point of room `r` in the floor's frame.
pub fn on_floor(room: &FloorRoom, p: &Point3<f64>) -> Point3<f64> {
    p + Vector3::new(room.origin.0, room.origin.1, 0.0)
}
