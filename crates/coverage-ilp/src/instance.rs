//! The set-cover instance: which candidate covers which target, computed once, in parallel,
//! stored sparsely and serialisable (the `plan --export` format).

use imss_core::check;
use imss_core::nalgebra::Point3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use stereo_geom::StereoPair;

use crate::camera::CameraModel;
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

    /// The depth quantisation step of a candidate at `p`: the plane spacing of the parallel pair
    /// with the baseline component perpendicular to the optical axis, from `stereo-geom`.
    pub fn depth_step(&self, c: &StereoCandidate, p: &Point3<f64>) -> Option<f64> {
        let (x, y, z) = c.poses.0.axes();
        let base = c.poses.1.position - c.poses.0.position;
        let b = base.dot(&x);
        let pair = StereoPair::parallel(self.camera.intrinsics, b.abs().max(1e-9)).ok()?;
        let d = p - c.poses.0.position;
        let q = Point3::new(d.dot(&x) - b / 2.0, d.dot(&y), d.dot(&z));
        pair.depth_interval(&q).ok().flatten().map(|i| i.length)
    }

    /// Whether candidate `c` covers target `t`: both cameras see it and its depth step is within
    /// the accuracy demand.
    pub fn covers(&self, c: &StereoCandidate, t: &Target) -> bool {
        c.poses.0.sees(&self.camera, t, &self.space)
            && c.poses.1.sees(&self.camera, t, &self.space)
            && self.depth_step(c, &t.point).is_some_and(|s| s <= self.accuracy)
    }

    /// Builds the covering instance for `targets` with coverage demand `k`.
    ///
    /// # Errors
    /// Invalid rail or baselines; `accuracy` not positive.
    pub fn build(&self, targets: Vec<Target>, k: u32) -> Result<Built> {
        check::positive("accuracy", self.accuracy)?;
        let mounts = self.rail.mounts(&self.space)?;
        let cands = candidates(&mounts, &self.rail, self.b_min, self.b_max)?;
        let covers: Vec<Vec<u32>> = cands
            .par_iter()
            .map(|c| targets.iter().enumerate().filter(|(_, t)| self.covers(c, t)).map(|(i, _)| i as u32).collect())
            .collect();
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
