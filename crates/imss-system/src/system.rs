//! The loop: plan the pairs, simulate what every sensor reports frame by frame, track with
//! each choice of sensors, and score the tracks against the truth.
//!
//! 1. **Plan** (`coverage-ilp`): candidates on the rail, point targets at the feature height on
//!    a 0.5 m grid of the free floor outside the privacy zones, the fewest pairs covering them
//!    (ILP, 20 s limit).
//! 2. **Simulate** (one stream, shared by every tracker): per frame and pair, each visible
//!    person is detected with probability `$p_D$` (`stereo-geom`, optionally dithered with
//!    `dither-depth`), plus Poisson clutter; per RFID scan, each tag's signal strengths at the
//!    readers (log-distance path loss, shadowing, misses) are located by Levenberg–Marquardt
//!    (`rfid-lm`), plus Poisson false fixes.
//!    Every few frames each pair's frame is scored by the FDV quality index
//!    ([`crate::FrameQuality`]); degradation episodes impair the detector.
//! 3. **Track** (`gmphd`): vision only, RFID only and fused, see [`crate::Tracker`]; frames whose
//!    quality index is below the gate are dropped.
//! 4. **Move** (optional, [`System::run_moving`]): fewer pairs ride the rail and follow the
//!    tracked people; every replan, `coverage-ilp`'s [`coverage_ilp::Planner::retarget`] covers
//!    as many tracked positions as it can with the least rail movement, and a pair delivers no
//!    frames while it travels. This closes the loop: what the cameras see depends on what the
//!    tracker believes.
//! 5. **Score**: OSPA and GOSPA (`$c$` from the scenario, `$p = 2$`) per frame, label switches,
//!    the labels each person was given, and per person the share of frames tracked and the
//!    mean error.
//!
//! This module plans (step 1) and holds the [`System`]; `simulate.rs` (2), `score.rs` (3 and
//! 5), `moving.rs` (4) and `rail.rs` (the moving pairs' pieces for a distributed run) add to it.

use coverage_ilp::{
    Backend, Built, CameraModel, Demand, Instance, Planner, SolveParams, Status, StereoCandidate, Target, TargetKind,
    Tetrahedron,
};
use imss_core::nalgebra::{Point3, Vector2};
use imss_core::{Intrinsics, Validate};
use rand::SeedableRng;
use rfid_lm::{Channel, Layout, Localiser, PathLoss};
use serde::{Deserialize, Serialize};

/// The solver of the room's plan and of its replans: `microlp`, not `coverage-ilp`'s default
/// (its own covering solver). Both prove the same fewest pairs, but not always the same pairs;
/// the system's figures (claims `system.*`, `mismatch.system.*`, `events.*`) were made with
/// `microlp`'s plan, and some of them move with the plan (with the other solver's plan of the
/// care-home room, the share of the carer's hidden stretches after which the identity holds
/// fell from 0.889 to 0.556 on one quick seed and from 0.861 to 0.778 over the full sweep, and
/// `mismatch.system.fusion`'s ratio rose from 1.002 to 1.083 on one quick seed).
pub const PLAN_BACKEND: Backend = Backend::Microlp;

use crate::error::{Error, Result};
use crate::paths::Path;
use crate::quality::FrameQuality;
use crate::scenario::Scenario;
use crate::script::{ActionSpec, Pose, Script};
use crate::vision::View;
use crate::world::PoseError;

/// The plan the loop runs with.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlanSummary {
    /// The chosen pairs.
    pub pairs: Vec<StereoCandidate>,
    /// Planning points covered / all.
    pub covered: usize,
    /// Planning points.
    pub points: usize,
    /// Whether the ILP proved its plan optimal.
    pub optimal: bool,
}

/// The whole system of a scenario, planned and ready to simulate.
pub struct System {
    pub(crate) scenario: Scenario,
    pub(crate) plan: PlanSummary,
    pub(crate) views: Vec<View>,
    pub(crate) scripts: Vec<Script>,
    pub(crate) localiser: Localiser<2>,
    pub(crate) layout: Layout,
    /// The room's radio channel, when it is not the localiser's model.
    pub(crate) channel: Option<Channel>,
    /// Per pair slot, its calibration error.
    pub(crate) pose_errors: Vec<PoseError>,
    pub(crate) planner: Planner,
    /// The full-floor instance: every candidate on the rail (the moving pairs' universe).
    pub(crate) built: Built,
    pub(crate) quality: FrameQuality,
}

fn planner(s: &Scenario) -> Result<Planner> {
    let c = &s.cameras;
    let intrinsics = Intrinsics::new(c.focal_length, c.pixel_pitch, c.width, c.height)?;
    Ok(Planner {
        space: s.space()?,
        camera: CameraModel::new(intrinsics, c.range[0], c.range[1], std::f64::consts::FRAC_PI_2)?,
        rail: s.rail()?,
        b_min: c.baseline[0],
        b_max: c.baseline[1],
        accuracy: c.accuracy,
        person: Tetrahedron::new(0.3, 1.7)?,
        kind: TargetKind::Vertices,
        lenses: Vec::new(),
        dither: 1,
    })
}

/// The people's scripts: their paths (a random walk is drawn from the scenario's seed) with
/// their actions.
fn scripts(scenario: &Scenario) -> Result<Vec<Script>> {
    scenario.people.iter().enumerate().map(|(i, p)| scenario.script(i, Path::new(&p.path, scenario, i)?)).collect()
}

/// Why no candidate pair covers any planning point: no camera sees the floor, or none meets
/// the accuracy.
fn nothing_covered(scenario: &Scenario, planner: &coverage_ilp::Planner, built: &coverage_ilp::Built) -> Error {
    let c = &scenario.cameras;
    let mut seeing = planner.clone();
    seeing.accuracy = f64::MAX.sqrt();
    let seen = seeing
        .build(built.targets.clone(), 1)
        .map(|b| b.instance.covers.iter().flatten().collect::<std::collections::BTreeSet<_>>().len())
        .unwrap_or(0);
    if seen == 0 {
        Error::invalid(
            "cameras",
            format!(
                "no camera pair sees any of the {} planning points at {} m height: with pans {:?}° and tilts {:?}° from the rail at {} m, range {:?} m, the floor is out of view (tilt the cameras down, e.g. tilts_deg [-35])",
                built.targets.len(),
                c.feature_height,
                c.pans_deg,
                c.tilts_deg,
                c.rail_height,
                c.range
            ),
        )
    } else {
        Error::invalid(
            "cameras.accuracy",
            format!(
                "{} m cannot be met at any planning point by any pair (baselines {:?} m); the pairs see {seen} of the {} points at a coarser accuracy",
                c.accuracy,
                c.baseline,
                built.targets.len()
            ),
        )
    }
}

impl System {
    /// Plans the pairs of `scenario`.
    ///
    /// # Errors
    /// An invalid scenario; a room the cameras cannot cover at all (the error says why: no
    /// camera sees the floor, or none meets `cameras.accuracy`).
    pub fn new(scenario: Scenario) -> Result<Self> {
        scenario.validate()?;
        let planner = planner(&scenario)?;
        let [w, d, _] = scenario.room.size;
        let free = |x: f64, y: f64| {
            !scenario.privacy_zones.iter().any(|z| z.contains(x, y))
                && !scenario
                    .room
                    .obstacles
                    .iter()
                    .any(|o| x > o.lo[0] - 0.2 && x < o.hi[0] + 0.2 && y > o.lo[1] - 0.2 && y < o.hi[1] + 0.2)
        };
        let h = scenario.cameras.feature_height;
        let grid = |len: f64| (0..).map(|k| 0.5 + 0.5 * f64::from(k)).take_while(move |v| *v <= len - 0.5 + 1e-9);
        let targets: Vec<Target> = grid(w)
            .flat_map(|x| grid(d).map(move |y| (x, y)))
            .filter(|&(x, y)| free(x, y))
            .enumerate()
            .map(|(k, (x, y))| Target { point: Point3::new(x, y, h), normal: None, position: k })
            .collect();
        if targets.is_empty() {
            return Err(Error::invalid("room", "no free floor to plan for"));
        }
        let built = planner.build(targets, 1)?;
        // Points no candidate covers are dropped from the demand (reported as uncovered).
        let mut count = vec![0u32; built.instance.targets];
        built.instance.covers.iter().flatten().for_each(|&t| count[t as usize] += 1);
        if count.iter().all(|&c| c == 0) {
            return Err(nothing_covered(&scenario, &planner, &built));
        }
        let demand = Demand::PerTarget(count.iter().map(|&c| u32::from(c > 0)).collect());
        let instance = Instance { demand, ..built.instance.clone() };
        let sol = coverage_ilp::solve_with(
            &instance,
            &SolveParams { backend: PLAN_BACKEND, ..SolveParams::within(20.0) }.check()?,
        )?;
        if let Status::Infeasible { .. } = sol.status {
            return Err(Error::invalid("cameras", "no plan satisfies the mount constraints"));
        }
        let pairs: Vec<StereoCandidate> = sol.selected.iter().map(|&s| built.candidates[s]).collect();
        let covered = count.iter().filter(|&&c| c > 0).count();
        let plan =
            PlanSummary { pairs: pairs.clone(), covered, points: count.len(), optimal: sol.status == Status::Optimal };
        let views = pairs
            .iter()
            .map(|c| {
                View::new(
                    *c,
                    planner.camera.intrinsics,
                    planner.camera,
                    planner.space.clone(),
                    scenario.privacy_zones.clone(),
                )
                .map(|v| v.with_budget(scenario.cameras.error_budget))
            })
            .collect::<Result<Vec<_>>>()?;
        let slots = views.len().max(scenario.moving.pairs);
        let quality = FrameQuality::new(&scenario.quality, slots, scenario.seed)?;
        let scripts = scripts(&scenario)?;
        let r = &scenario.rfid;
        let model = PathLoss::new(r.p0_dbm, 1.0, r.exponent, r.shadowing_db)?;
        let layout = Layout::with_model(&r.readers.iter().map(|p| Point3::from(*p)).collect::<Vec<_>>(), model)?;
        // Fixes are kept on the floor: a tag is never outside the room.
        let localiser = Localiser::<2>::new(layout.clone(), r.tag_height)?
            .with_bounds(imss_core::nalgebra::Vector2::zeros(), imss_core::nalgebra::Vector2::new(w, d))?
            .with_robust(r.robust.check()?);
        // The room's radio channel, drawn once from its own stream.
        let channel = match &scenario.world.radio {
            Some(params) => {
                let area = imss_core::Aabb::new(Point3::origin(), Point3::new(w, d, scenario.room.size[2]))?;
                let params = params.clone().check().map_err(|e| Error::rfid_at("world.radio", e))?;
                let mut rng = rand_chacha::ChaCha12Rng::seed_from_u64(scenario.seed ^ 0xa54f_f53a_5f1d_36f1);
                Some(Channel::draw(&layout, &area, &params, &mut rng)?)
            }
            None => None,
        };
        let pose_errors = PoseError::draw(&scenario.world.calibration, slots, scenario.seed);
        let built = coverage_ilp::Built { instance, ..built };
        Ok(Self { scenario, plan, views, scripts, localiser, layout, channel, pose_errors, planner, built, quality })
    }

    /// The same room at another seed: the people's paths, the detections, the RFID readings
    /// and the frames' degradation episodes are drawn from `seed`, while the room stays as it
    /// was built (the plan and views, the quality network and its clean-frame bank, the radio
    /// channel, the pairs' calibration errors). The runs of one room through a day: a
    /// [`System::new`] per run would also plan the room and train its network again.
    ///
    /// # Errors
    /// None in practice (the scenario was checked when the system was built); a path that
    /// cannot be drawn at `seed`.
    pub fn reseeded(&self, seed: u64) -> Result<Self> {
        let scenario = Scenario { seed, ..self.scenario.clone() };
        Ok(Self {
            scripts: scripts(&scenario)?,
            scenario,
            plan: self.plan.clone(),
            views: self.views.clone(),
            localiser: self.localiser.clone(),
            layout: self.layout.clone(),
            channel: self.channel.clone(),
            pose_errors: self.pose_errors.clone(),
            planner: self.planner.clone(),
            built: self.built.clone(),
            quality: self.quality.clone(),
        })
    }

    /// The scenario it was planned for.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The plan: the chosen pairs and what they cover.
    pub fn plan(&self) -> &PlanSummary {
        &self.plan
    }

    /// The pairs' views.
    pub fn views(&self) -> &[View] {
        &self.views
    }

    /// The true floor position of person `i` at `time`.
    pub fn position(&self, i: usize, time: f64) -> Vector2<f64> {
        self.scripts[i].pose(time).position
    }

    /// Person `i`'s true pose at `time`: floor position, torso height, presence and action.
    pub fn pose(&self, i: usize, time: f64) -> Pose {
        self.scripts[i].pose(time)
    }

    /// Person `i`'s scripted actions, each with its place filled in, and the seconds the walk
    /// to that place takes (the action proper starts that much later).
    pub fn actions(&self, i: usize) -> impl Iterator<Item = (&ActionSpec, f64)> {
        self.scripts[i].actions()
    }

    /// Whether a floor point can be planned for: inside the room, off the obstacles' margins
    /// and outside the privacy zones.
    pub(crate) fn plannable(&self, x: f64, y: f64) -> bool {
        let s = &self.scenario;
        let [w, d, _] = s.room.size;
        x > 0.05
            && y > 0.05
            && x < w - 0.05
            && y < d - 0.05
            && !s.privacy_zones.iter().any(|z| z.contains(x, y))
            && !s.room.obstacles.iter().any(|o| x > o.lo[0] && x < o.hi[0] && y > o.lo[1] && y < o.hi[1])
    }

    /// The view of a candidate.
    pub(crate) fn view_of(&self, c: StereoCandidate) -> Result<View> {
        View::new(
            c,
            self.planner.camera.intrinsics,
            self.planner.camera,
            self.planner.space.clone(),
            self.scenario.privacy_zones.clone(),
        )
        .map(|v| v.with_budget(self.scenario.cameras.error_budget))
    }
}
