//! The set-cover instance: which candidate covers which target, computed once, in parallel,
//! stored sparsely and serialisable (the `plan --export` format).

use imss_core::nalgebra::Point3;
use imss_core::{Intrinsics, check};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use stereo_geom::StereoPair;

use crate::camera::{CameraModel, Frustum};
use crate::error::{Error, Result};
use crate::person::{Target, TargetKind, Tetrahedron};
use crate::rail::{Mount, Rail, StereoCandidate, candidates};
use crate::space::Space;

/// How many candidates must cover each target.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Demand {
    /// The same `k` for every target.
    Uniform(u32),
    /// One `k` per target.
    PerTarget(Vec<u32>),
}

impl Demand {
    /// The demand of target `t`.
    pub fn of(&self, t: usize) -> u32 {
        match self {
            Self::Uniform(k) => *k,
            Self::PerTarget(v) => v.get(t).copied().unwrap_or(0),
        }
    }
}

/// The most targets of one instance.
pub const MAX_TARGETS: usize = 5_000_000;
/// The most candidates of one instance.
pub const MAX_CANDIDATES: usize = 1_000_000;
/// The most (candidate, target) pairs of one instance.
pub const MAX_ENTRIES: usize = 100_000_000;
/// The largest cost of one candidate.
pub const MAX_COST: f64 = 1e6;

/// A covering instance: `covers[s]` lists the targets candidate `s` covers (each once).
///
/// Its size is bounded ([`MAX_TARGETS`], [`MAX_CANDIDATES`], [`MAX_ENTRIES`]) and so are its
/// costs ([`MAX_COST`]): a slip in a file is an error, not a run out of memory.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Instance {
    /// Number of targets.
    pub targets: usize,
    /// Covered targets per candidate.
    pub covers: Vec<Vec<u32>>,
    /// Coverage required per target.
    pub demand: Demand,
    /// Cost per candidate (all 1 when absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cost: Option<Vec<f64>>,
    /// Groups of candidates of which at most one may be chosen (candidates sharing a mount).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub conflicts: Vec<Vec<u32>>,
}

/// The transpose of index lists: for each of `len` items, the lists (by index) that name it, in
/// order (the candidates covering each target from `covers`, the groups of each candidate from
/// `conflicts`).
pub(crate) fn transpose(lists: &[Vec<u32>], len: usize) -> Vec<Vec<u32>> {
    let mut out = vec![Vec::new(); len];
    for (i, list) in lists.iter().enumerate() {
        for &j in list {
            out[j as usize].push(i as u32);
        }
    }
    out
}

/// An [`Error::BadInstance`] at `field`.
pub(crate) fn bad(field: impl Into<String>, reason: impl Into<String>) -> Error {
    Error::BadInstance { field: field.into(), reason: reason.into() }
}

impl Instance {
    /// Checks indices, lengths and costs.
    ///
    /// # Errors
    /// [`Error::BadInstance`] naming the problem.
    pub fn validate(&self) -> Result<()> {
        if self.targets > MAX_TARGETS {
            return Err(bad("targets", format!("{} is above the bound of {MAX_TARGETS} per instance", self.targets)));
        }
        if self.covers.len() > MAX_CANDIDATES {
            return Err(bad(
                "covers",
                format!("{} candidates is above the bound of {MAX_CANDIDATES} per instance", self.covers.len()),
            ));
        }
        let entries: usize = self.covers.iter().map(Vec::len).sum();
        if entries > MAX_ENTRIES {
            return Err(bad(
                "covers",
                format!("{entries} (candidate, target) pairs is above the bound of {MAX_ENTRIES} per instance"),
            ));
        }
        let mut seen = vec![usize::MAX; self.targets];
        for (s, c) in self.covers.iter().enumerate() {
            for &t in c {
                let Some(last) = seen.get_mut(t as usize) else {
                    return Err(bad(
                        format!("covers[{s}]"),
                        format!("target {t} does not exist ({} targets)", self.targets),
                    ));
                };
                if *last == s {
                    return Err(bad(format!("covers[{s}]"), format!("target {t} is listed twice")));
                }
                *last = s;
            }
        }
        if let Demand::PerTarget(v) = &self.demand {
            if v.len() != self.targets {
                return Err(bad("demand", format!("{} demands for {} targets", v.len(), self.targets)));
            }
        }
        if let Some(cost) = &self.cost {
            if cost.len() != self.covers.len() {
                return Err(bad("cost", format!("{} costs for {} candidates", cost.len(), self.covers.len())));
            }
            for (s, &c) in cost.iter().enumerate() {
                if !(c.is_finite() && (0.0..=MAX_COST).contains(&c)) {
                    return Err(bad(
                        format!("cost[{s}]"),
                        format!(
                            "{} is not a cost in [0, {MAX_COST:e}] (costs are relative: scale them)",
                            imss_core::Shown(c)
                        ),
                    ));
                }
            }
        }
        for (i, g) in self.conflicts.iter().enumerate() {
            if let Some(&s) = g.iter().find(|&&s| s as usize >= self.covers.len()) {
                return Err(bad(
                    format!("conflicts[{i}]"),
                    format!("candidate {s} does not exist ({} candidates)", self.covers.len()),
                ));
            }
        }
        Ok(())
    }

    /// The cost of candidate `s`.
    pub fn cost_of(&self, s: usize) -> f64 {
        self.cost.as_ref().map_or(1.0, |c| c[s])
    }

    /// The instance restricted to the targets some plan can cover (those not in
    /// [`Status::Infeasible`]'s list: enough covering candidates, on distinct mounts where
    /// the demand is at most [`PACKING_CHECK`](crate::PACKING_CHECK)), with the kept targets'
    /// indices in `self`: what a planner asks for when the room has blind spots.
    ///
    /// [`Status::Infeasible`]: crate::Status::Infeasible
    ///
    /// # Errors
    /// An invalid instance.
    pub fn coverable(&self) -> Result<(Self, Vec<usize>)> {
        self.validate()?;
        let dropped = crate::solve::uncoverable(self);
        let kept: Vec<usize> = (0..self.targets).filter(|t| dropped.binary_search(t).is_err()).collect();
        let mut index = vec![u32::MAX; self.targets];
        for (i, &t) in kept.iter().enumerate() {
            index[t] = i as u32;
        }
        let covers = self
            .covers
            .iter()
            .map(|c| c.iter().map(|&t| index[t as usize]).filter(|&i| i != u32::MAX).collect())
            .collect();
        let demand = match &self.demand {
            Demand::Uniform(k) => Demand::Uniform(*k),
            Demand::PerTarget(v) => Demand::PerTarget(kept.iter().map(|&t| v[t]).collect()),
        };
        let inst =
            Self { targets: kept.len(), covers, demand, cost: self.cost.clone(), conflicts: self.conflicts.clone() };
        Ok((inst, kept))
    }

    /// Parses and validates an instance from JSON.
    ///
    /// # Errors
    /// [`Error::BadInstance`] for malformed JSON or inconsistent contents.
    pub fn from_json(text: &str) -> Result<Self> {
        let de = &mut serde_json::Deserializer::from_str(text);
        let inst: Self =
            serde_path_to_error::deserialize(de).map_err(|e| bad(e.path().to_string(), e.inner().to_string()))?;
        inst.validate()?;
        Ok(inst)
    }
}

/// Everything needed to plan a room.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Planner {
    /// The room.
    pub space: Space,
    /// The cameras.
    pub camera: CameraModel,
    /// The rail.
    pub rail: Rail,
    /// Smallest baseline (m).
    pub b_min: f64,
    /// Largest baseline (m).
    pub b_max: f64,
    /// Required depth quantisation step at a target (m).
    pub accuracy: f64,
    /// The person model.
    pub person: Tetrahedron,
    /// Faces or vertices.
    pub kind: TargetKind,
    /// The lens set (focal lengths, m): each pair carries one of them on both cameras, on the
    /// camera's sensor. Empty (and absent from a file): the camera's own lens only.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub lenses: Vec<f64>,
    /// Dither stages `$N$` per camera (Papers II, III; `dither_depth::DitherPlan::stages`):
    /// every pair fuses `$N^2$` image pairs whose pixel grids are offset by `$k\,p/N$`, so its
    /// disparity is quantised at `$p/N$` and its depth step shrinks accordingly (the thesis's
    /// two-stage dither, `$N = 2$`, halves it). 1 (and absent from a file): no dither.
    #[serde(default = "no_dither", skip_serializing_if = "is_no_dither")]
    pub dither: u32,
}

/// The largest number of dither stages a planner takes: beyond it the sub-pixel shifts are
/// below what a sensor shift or a camera translation sets reliably (Paper III's actuator
/// resolves about a tenth of a pixel).
pub const MAX_DITHER: u32 = 8;

fn no_dither() -> u32 {
    1
}

fn is_no_dither(n: &u32) -> bool {
    *n == 1
}

/// The result of building an instance: mounts, candidates, targets and the instance.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Built {
    /// The rail mounts.
    pub mounts: Vec<Mount>,
    /// The stereo candidates.
    pub candidates: Vec<StereoCandidate>,
    /// The targets.
    pub targets: Vec<Target>,
    /// The covering instance.
    pub instance: Instance,
}

impl Planner {
    /// The targets of persons at `positions` (`x, y, heading`).
    ///
    /// # Errors
    /// A position whose tetrahedron leaves the room ([`Error::OutsideRoom`]).
    pub fn targets(&self, positions: &[(f64, f64, f64)]) -> Result<Vec<Target>> {
        let mut out = Vec::new();
        for (k, &(x, y, h)) in positions.iter().enumerate() {
            check::finite("position.x", x)?;
            check::finite("position.y", y)?;
            check::finite("position.heading", h)?;
            for t in self.person.targets(x, y, h, self.kind, k) {
                self.space.check_inside(out.len(), &t.point)?;
                out.push(t);
            }
        }
        Ok(out)
    }

    /// The camera models of the lens set, in its order: the camera with each lens's focal
    /// length (its fields of view follow), or the camera alone when the set is empty.
    ///
    /// # Errors
    /// A focal length that is not positive and finite (field `lenses`).
    pub fn models(&self) -> Result<Vec<CameraModel>> {
        if self.lenses.is_empty() {
            return Ok(vec![self.camera]);
        }
        let i = &self.camera.intrinsics;
        let (nx, ny) = i.resolution();
        let shift = i.sensor_shift();
        self.lenses
            .iter()
            .map(|&f| {
                check::positive("lenses", f)?;
                let intrinsics = Intrinsics::new(f, i.pixel_pitch(), nx, ny)?.with_sensor_shift(shift.x, shift.y)?;
                Ok(CameraModel { intrinsics, ..self.camera })
            })
            .collect()
    }

    /// The camera model of candidate `c`'s lens.
    ///
    /// # Errors
    /// As [`Planner::models`]; a lens index outside the set.
    pub fn model_of(&self, c: &StereoCandidate) -> Result<CameraModel> {
        let models = self.models()?;
        let n = models.len();
        models.into_iter().nth(c.lens).ok_or_else(|| bad("lens", format!("lens {} of a set of {n}", c.lens)))
    }

    /// Candidate `c` as a `stereo-geom` pair in the world frame (the rig frame is the world's):
    /// its two poses as they are, parallel, convergent or across a corner, each camera's pixel
    /// grid as the pair's dither fuses it (pitch `$p/N$` on the same sensor, see
    /// [`Planner::dither`]).
    ///
    /// # Errors
    /// A pose that is not finite; coinciding lens centres.
    pub fn pair(&self, c: &StereoCandidate, model: &CameraModel) -> Result<StereoPair> {
        let left = c.poses.0.world_to_camera()?.retag();
        let right = c.poses.1.world_to_camera()?.retag();
        let grid = self.fused_grid(&model.intrinsics)?;
        Ok(StereoPair::general(grid, grid, left, right)?)
    }

    /// The pixel grid a dither of [`Planner::dither`] stages fuses: the same lens and sensor
    /// (`$N$` times the pixels at `$1/N$` of the pitch), so the same field of view.
    fn fused_grid(&self, i: &Intrinsics) -> Result<Intrinsics> {
        if self.dither == 1 {
            return Ok(*i);
        }
        let n = self.dither;
        let (nx, ny) = i.resolution();
        let shift = i.sensor_shift();
        let (Some(nx), Some(ny)) = (nx.checked_mul(n), ny.checked_mul(n)) else {
            return Err(bad("dither", format!("{n} stages on a sensor of {nx} × {ny} pixels: too many pixels")));
        };
        Ok(Intrinsics::new(i.focal_length(), i.pixel_pitch() / f64::from(n), nx, ny)?
            .with_sensor_shift(shift.x, shift.y)?)
    }

    /// The depth quantisation step of `pair` at `p`: the distance along the viewing ray between
    /// the quantised iso-disparity surfaces that bracket `p` (`stereo-geom`'s
    /// [`StereoPair::depth_interval`] for the pair's actual geometry), or `None` where they are
    /// not met.
    pub fn depth_step(pair: &StereoPair, p: &Point3<f64>) -> Option<f64> {
        pair.depth_interval(p).ok().flatten().map(|i| i.length)
    }

    /// Whether candidate `c` covers target `t`: both cameras see it (with the candidate's lens)
    /// and its depth step is within the accuracy demand.
    ///
    /// # Errors
    /// As [`Planner::model_of`] and [`Planner::pair`].
    pub fn covers(&self, c: &StereoCandidate, t: &Target) -> Result<bool> {
        let model = self.model_of(c)?;
        Ok(self.covers_with(&c.frustums(&model), &self.pair(c, &model)?, t))
    }

    /// [`Planner::covers`] with the candidate's view tests `frustums`
    /// ([`StereoCandidate::frustums`]) and `pair` made once.
    pub(crate) fn covers_with(&self, frustums: &[Frustum; 2], pair: &StereoPair, t: &Target) -> bool {
        frustums.iter().all(|f| f.sees(t, &self.space))
            && Self::depth_step(pair, &t.point).is_some_and(|s| s <= self.accuracy)
    }

    /// Checks what a file may get wrong and the constructors would not let through: the
    /// camera's ranges and view angle, the person, the room's corner at the origin, the
    /// accuracy, the lens set, the dither and the rail.
    ///
    /// # Errors
    /// As [`CameraModel::new`], [`Tetrahedron::new`] and [`Planner::models`]; a room whose
    /// corner is not the origin; a non-positive accuracy; a dither of no stages or more than
    /// [`MAX_DITHER`] (field `dither`); an invalid rail (as [`Rail::mounts`]).
    pub fn check(&self) -> Result<()> {
        let c = &self.camera;
        CameraModel::new(c.intrinsics, c.min_range, c.max_range, c.max_view_angle)?;
        Tetrahedron::new(self.person.base_radius, self.person.height)?;
        if self.space.room.lo() != Point3::origin() {
            return Err(bad("space.room", "the room's corner must be the origin"));
        }
        check::positive("accuracy", self.accuracy)?;
        if !(1..=MAX_DITHER).contains(&self.dither) {
            return Err(bad("dither", format!("{} stages: from 1 (no dither) to {MAX_DITHER}", self.dither)));
        }
        self.models()?;
        self.rail.mounts(&self.space)?;
        Ok(())
    }

    /// Builds the covering instance for `targets` with coverage demand `k`.
    ///
    /// # Errors
    /// As [`Planner::check`]; invalid baselines.
    pub fn build(&self, targets: Vec<Target>, k: u32) -> Result<Built> {
        self.check()?;
        let models = self.models()?;
        let mounts = self.rail.mounts(&self.space)?;
        let cands = candidates(&mounts, &self.rail, self.b_min, self.b_max, models.len())?;
        let covers: Vec<Vec<u32>> = cands
            .par_iter()
            .map(|c| {
                let model = &models[c.lens];
                let (frustums, pair) = (c.frustums(model), self.pair(c, model)?);
                Ok(targets
                    .iter()
                    .enumerate()
                    .filter(|(_, t)| self.covers_with(&frustums, &pair, t))
                    .map(|(i, _)| i as u32)
                    .collect())
            })
            .collect::<Result<_>>()?;
        let mut by_mount: Vec<Vec<u32>> = vec![Vec::new(); mounts.len()];
        for (s, c) in cands.iter().enumerate() {
            by_mount[c.mounts.0].push(s as u32);
            by_mount[c.mounts.1].push(s as u32);
        }
        let conflicts = by_mount.into_iter().filter(|g| g.len() > 1).collect();
        let instance = Instance { targets: targets.len(), covers, demand: Demand::Uniform(k), cost: None, conflicts };
        Ok(Built { mounts, candidates: cands, targets, instance })
    }
}
