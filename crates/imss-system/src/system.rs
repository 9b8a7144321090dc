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

use std::collections::BTreeMap;

use coverage_ilp::{
    Built, CameraModel, Demand, Instance, Planner, Status, StereoCandidate, Target, TargetKind, Tetrahedron,
};
use gmphd::{TrackPoint, gospa, label_statistics, ospa};
use imss_core::nalgebra::{Matrix2, Point3, Vector2};
use imss_core::{Intrinsics, TagId};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha12Rng;
use rand_distr::{Distribution, Poisson};
use rfid_lm::{Layout, Localiser, PathLoss, ReadSettings, simulate_readings};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::fusion::{Mode, Track, Tracker};
use crate::paths::Path;
use crate::quality::{Assessment, Episode, FrameQuality, active, episodes};
use crate::scenario::Scenario;
use crate::vision::{CameraPair, Measurement, View};

/// What covering a tracked person is worth when the moving pairs are retargeted (m of rail
/// travel): more than any move.
pub const TRACKED_WORTH: f64 = 1000.0;

/// What covering one free-floor planning point (0.5 m grid) is worth (m of rail travel).
pub const FLOOR_WORTH: f64 = 0.02;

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

/// One frame of the simulated sensors.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Time (s).
    pub time: f64,
    /// True floor positions, by person index.
    pub truth: Vec<Vector2<f64>>,
    /// Per pair, its detections (clutter included); `None` when the pair delivered no frame
    /// (moving on the rail).
    pub vision: Vec<Option<Vec<Measurement>>>,
    /// Per pair, the quality index of its latest assessed frame (1–5).
    pub quality: Vec<f64>,
    /// Per pair, the panel's latent impairment of this frame's condition (0 when clean).
    pub impairment: Vec<f64>,
    /// The RFID fixes, when a scan completed in this frame.
    pub rfid: Option<Vec<Measurement>>,
    /// Per person, whether any pair could see them.
    pub seen: Vec<bool>,
}

/// The simulated sensor streams of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct Streams {
    /// The frames.
    pub frames: Vec<Frame>,
    /// Depth errors (along each pair's axis) of the true detections (m).
    pub depth_errors: Vec<f64>,
    /// Whether the pairs dithered.
    pub dithered: bool,
}

/// The score of one tracker.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModeScore {
    /// Mean OSPA over the frames (m).
    pub mean_ospa: f64,
    /// Mean GOSPA over the frames (m).
    pub mean_gospa: f64,
    /// OSPA per frame.
    pub ospa: Vec<f64>,
    /// GOSPA per frame (`$\alpha = 2$`).
    pub gospa: Vec<f64>,
    /// Label switches over all people.
    pub switches: usize,
    /// Per person (by name), the labels assigned, in order of first use.
    pub labels: BTreeMap<String, Vec<u64>>,
    /// Per frame, the estimates `(label, x, y)`.
    pub tracks: Vec<Vec<(u64, f64, f64)>>,
    /// Per frame and person, the label of the estimate matched to them (optimal assignment,
    /// within the OSPA cut-off).
    pub assigned: Vec<Vec<Option<u64>>>,
    /// Per person (by name): the share of frames with an estimate matched to them, and the
    /// mean distance of the matched estimates (m).
    pub per_person: BTreeMap<String, PersonScore>,
    /// Pair frames the quality gate dropped.
    pub gated: usize,
}

/// How well one person was tracked.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PersonScore {
    /// Share of frames with an estimate matched within the OSPA cut-off.
    pub tracked: f64,
    /// Mean distance of the matched estimates (m).
    pub mean_error: f64,
}

/// A pair's move along the rail in a moving-camera run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Move {
    /// When it set off (s).
    pub time: f64,
    /// The physical pair.
    pub pair: usize,
    /// Where it stood.
    pub from: StereoCandidate,
    /// Where it goes.
    pub to: StereoCandidate,
    /// Rail distance of both cameras together (m).
    pub distance: f64,
    /// Travel time: the longer camera's distance at rail speed (s).
    pub seconds: f64,
}

/// A closed-loop run with moving cameras.
#[derive(Debug, Clone, PartialEq)]
pub struct MovingRun {
    /// What the sensors reported.
    pub streams: Streams,
    /// The fused tracker's score.
    pub score: ModeScore,
    /// Every move of a pair.
    pub moves: Vec<Move>,
    /// Per frame, the candidate each pair stands at or travels to.
    pub poses: Vec<Vec<StereoCandidate>>,
}

/// A stretch of frames `[start, end)` in which a person is out of every camera's view.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Hidden {
    /// The person's index.
    pub person: usize,
    /// First unseen frame.
    pub start: usize,
    /// First frame seen again (or the number of frames).
    pub end: usize,
}

impl Streams {
    /// The stretches of at least `min_frames` frames in which person `i` is seen by no pair.
    pub fn hidden(&self, i: usize, min_frames: usize) -> Vec<Hidden> {
        let mut out = Vec::new();
        let mut start = None;
        for (k, f) in self.frames.iter().enumerate() {
            match (f.seen[i], start) {
                (false, None) => start = Some(k),
                (true, Some(s)) => {
                    if k - s >= min_frames {
                        out.push(Hidden { person: i, start: s, end: k });
                    }
                    start = None;
                }
                _ => {}
            }
        }
        if let Some(s) = start.filter(|s| self.frames.len() - s >= min_frames) {
            out.push(Hidden { person: i, start: s, end: self.frames.len() });
        }
        out
    }
}

impl ModeScore {
    /// Whether person `h.person` carries the same identity before and after the hidden
    /// stretch: the identity they were matched to most often in the `window` frames before it
    /// equals the one most often matched in the `window` frames after it (`None` when either
    /// side has no match or the stretch runs to the end).
    pub fn kept_through(&self, h: &Hidden, window: usize) -> Option<bool> {
        let before = self.dominant(h.person, h.start.saturating_sub(window)..h.start)?;
        let after = self.dominant(h.person, h.end..(h.end + window).min(self.assigned.len()))?;
        Some(before == after)
    }

    /// The identity matched to person `person` most often over `frames` (ties to the lower
    /// identity); `None` when they were matched to none.
    pub fn dominant(&self, person: usize, frames: std::ops::Range<usize>) -> Option<u64> {
        let mut count: BTreeMap<u64, usize> = BTreeMap::new();
        for k in frames {
            if let Some(id) = self.assigned[k][person] {
                *count.entry(id).or_insert(0) += 1;
            }
        }
        count.into_iter().max_by_key(|(id, n)| (*n, std::cmp::Reverse(*id))).map(|(id, _)| id)
    }
}

/// Per truth point, the label of the estimate assigned to it within `gate` and its distance.
fn assigned_labels(
    truth: &[Vector2<f64>],
    est: &[(u64, Vector2<f64>)],
    gate: f64,
) -> (Vec<Option<u64>>, Vec<Option<f64>>) {
    let (mut ids, mut dists) = (vec![None; truth.len()], vec![None; truth.len()]);
    if truth.is_empty() || est.is_empty() {
        return (ids, dists);
    }
    let big = 10.0 * gate;
    let d = |i: usize, j: usize| (truth[i] - est[j].1).norm().min(big);
    let pairs: Vec<(usize, usize)> = if truth.len() <= est.len() {
        let cost: Vec<f64> =
            (0..truth.len()).flat_map(|i| (0..est.len()).map(move |j| (i, j))).map(|(i, j)| d(i, j)).collect();
        gmphd::assign(&cost, truth.len(), est.len()).into_iter().enumerate().collect()
    } else {
        let cost: Vec<f64> =
            (0..est.len()).flat_map(|j| (0..truth.len()).map(move |i| (i, j))).map(|(i, j)| d(i, j)).collect();
        gmphd::assign(&cost, est.len(), truth.len()).into_iter().enumerate().map(|(j, i)| (i, j)).collect()
    };
    for (i, j) in pairs {
        if d(i, j) <= gate {
            ids[i] = Some(est[j].0);
            dists[i] = Some(d(i, j));
        }
    }
    (ids, dists)
}

/// The whole system of a scenario, planned and ready to simulate.
pub struct System {
    /// The scenario.
    pub scenario: Scenario,
    /// The plan.
    pub plan: PlanSummary,
    views: Vec<View>,
    paths: Vec<Path>,
    localiser: Localiser<2>,
    layout: Layout,
    pub(crate) planner: Planner,
    /// The full-floor instance: every candidate on the rail (the moving pairs' universe).
    pub(crate) built: Built,
    quality: FrameQuality,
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
    })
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
        let sol = coverage_ilp::solve(&instance, 20.0)?;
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
            })
            .collect::<Result<Vec<_>>>()?;
        let slots = views.len().max(scenario.moving.pairs);
        let quality = FrameQuality::new(&scenario.quality, slots, scenario.seed)?;
        let paths = scenario
            .people
            .iter()
            .enumerate()
            .map(|(i, p)| Path::new(&p.path, &scenario, i))
            .collect::<Result<Vec<_>>>()?;
        let r = &scenario.rfid;
        let model = PathLoss::new(r.p0_dbm, 1.0, r.exponent, r.shadowing_db)?;
        let layout = Layout::with_model(&r.readers.iter().map(|p| Point3::from(*p)).collect::<Vec<_>>(), model)?;
        // Fixes are kept on the floor: a tag is never outside the room.
        let localiser = Localiser::<2>::new(layout.clone(), r.tag_height)?
            .with_bounds(imss_core::nalgebra::Vector2::zeros(), imss_core::nalgebra::Vector2::new(w, d))?;
        let built = coverage_ilp::Built { instance, ..built };
        Ok(Self { scenario, plan, views, paths, localiser, layout, planner, built, quality })
    }

    /// The pairs' views.
    pub fn views(&self) -> &[View] {
        &self.views
    }

    /// The true floor position of person `i` at `time`.
    pub fn position(&self, i: usize, time: f64) -> Vector2<f64> {
        self.paths[i].position(time)
    }

    /// Simulates every sensor over the run with the planned pairs, dithered or not;
    /// deterministic in the scenario's seed (the detection draws do not depend on `dither`).
    ///
    /// # Errors
    /// Invalid sensor settings.
    pub fn simulate(&self, dither: bool) -> Result<Streams> {
        let pairs = self.views.iter().map(|v| CameraPair::new(v.clone(), dither)).collect::<Result<Vec<_>>>()?;
        let slots: Vec<Option<&CameraPair>> = pairs.iter().map(Some).collect();
        let mut sim = Simulator::new(self, pairs.len())?;
        let frames = (0..self.scenario.frames()).map(|k| sim.frame(k, &slots)).collect::<Result<Vec<_>>>()?;
        Ok(Streams { frames, depth_errors: sim.depth_errors, dithered: dither })
    }

    /// The closed loop with moving cameras: `moving.pairs` pairs start at the plan that covers
    /// the most of the floor, and every `moving.replan_seconds` they are retargeted to the fused
    /// tracker's confirmed positions ([`Planner::retarget_weighted`]: the most tracked
    /// positions covered, then the most free floor, then the least rail movement). A moving
    /// pair delivers no frames until it arrives.
    ///
    /// # Errors
    /// Invalid settings; planner or tracker failures.
    pub fn run_moving(&self, dither: bool) -> Result<MovingRun> {
        let s = &self.scenario;
        let mut rail = self.rail_start()?;
        let views = rail.held().iter().map(|&c| self.candidate_view(c)).collect::<Result<Vec<_>>>()?;
        let mut pairs: Vec<Option<CameraPair>> =
            views.iter().map(|v| CameraPair::new(v.clone(), dither).map(Some)).collect::<Result<_>>()?;
        let mut tracker = Tracker::new(s, &views, Mode::Fused)?;
        let mut sim = Simulator::new(self, rail.pairs())?;
        let mut scorer = Scorer::default();
        let (mut frames, mut moves, mut poses) = (Vec::new(), Vec::new(), Vec::new());
        let replan_every = self.replan_every();
        for k in 0..s.frames() {
            let time = k as f64 / s.frame_rate;
            for (j, pair) in pairs.iter_mut().enumerate() {
                if pair.is_none() && rail.standing(j, time) {
                    let v = self.candidate_view(rail.held()[j])?;
                    tracker.set_view(j, Some(&v))?;
                    *pair = Some(CameraPair::new(v, dither)?);
                }
            }
            let slots: Vec<Option<&CameraPair>> = pairs.iter().map(Option::as_ref).collect();
            let frame = sim.frame(k, &slots)?;
            let est = tracker.step(time, &self.gated(&frame, s.quality.gate), frame.rfid.as_deref())?;
            scorer.push(&frame, &est, s.tracker.ospa_cutoff, self.gate_drops(&frame, s.quality.gate))?;
            frames.push(frame);
            poses.push(rail.held().iter().map(|&c| self.built.candidates[c]).collect());
            if k % replan_every != replan_every - 1 {
                continue;
            }
            for (j, to) in self.retarget(&rail, &est)?.into_iter().enumerate() {
                if let Some(m) = self.send(&mut rail, j, to, time)? {
                    moves.push(m);
                    pairs[j] = None;
                    tracker.set_view(j, None)?;
                }
            }
        }
        let streams = Streams { frames, depth_errors: sim.depth_errors, dithered: dither };
        Ok(MovingRun { score: scorer.finish(s)?, streams, moves, poses })
    }

    /// The tracked positions' instance joined with the free floor's, and what covering each is
    /// worth in rail travel: a tracked position [`TRACKED_WORTH`], a floor point
    /// [`FLOOR_WORTH`]; so the pairs cover the people first and, with what they can spare, the
    /// floor where new people appear, without wandering for a few floor points.
    pub(crate) fn with_floor(&self, tracked: Built) -> (Built, Vec<f64>) {
        let (m, floor) = (tracked.instance.targets, &self.built.instance);
        let covers = tracked
            .instance
            .covers
            .iter()
            .zip(&floor.covers)
            .map(|(a, b)| a.iter().copied().chain(b.iter().map(|t| t + m as u32)).collect())
            .collect();
        let demand =
            Demand::PerTarget((0..m).map(|_| 1).chain((0..floor.targets).map(|t| floor.demand.of(t))).collect());
        let weights = (0..m).map(|_| TRACKED_WORTH).chain((0..floor.targets).map(|_| FLOOR_WORTH)).collect();
        let instance = Instance { targets: m + floor.targets, covers, demand, ..tracked.instance };
        (Built { instance, ..tracked }, weights)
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
    }

    /// The frame's pair detections as the tracker gets them: `None` for a pair without a frame
    /// or whose quality index is below `gate`.
    fn gated<'f>(&self, frame: &'f Frame, gate: Option<f64>) -> Vec<Option<&'f [Measurement]>> {
        frame
            .vision
            .iter()
            .zip(&frame.quality)
            .map(|(ms, q)| ms.as_deref().filter(|_| gate.is_none_or(|g| *q >= g)))
            .collect()
    }

    /// Pair frames of `frame` the gate drops.
    fn gate_drops(&self, frame: &Frame, gate: Option<f64>) -> usize {
        frame.vision.iter().zip(&frame.quality).filter(|(ms, q)| ms.is_some() && gate.is_some_and(|g| **q < g)).count()
    }

    fn rfid_scan(
        &self,
        time: f64,
        truth: &[Vector2<f64>],
        settings: &ReadSettings,
        clutter: &Poisson<f64>,
        rng: &mut ChaCha12Rng,
    ) -> Result<Vec<Measurement>> {
        let s = &self.scenario;
        let mut fixes = Vec::new();
        for (person, q) in s.people.iter().zip(truth) {
            let Some(tag) = person.tag else { continue };
            let readings = simulate_readings(
                &self.layout,
                TagId(u64::from(tag)),
                &Point3::new(q.x, q.y, s.rfid.tag_height),
                time,
                settings,
                rng,
            )?;
            match self.localiser.locate(&readings) {
                // A fix pinned to the room's edge can have a degenerate covariance: drop it.
                Ok(f) if f.covariance.iter().all(|v| v.is_finite()) && f.covariance.cholesky().is_some() => {
                    let r = (f.covariance + f.covariance.transpose()) * (0.5 * s.tracker.rfid_inflation);
                    fixes.push(Measurement { z: f.position, r, tag: Some(tag) });
                }
                Ok(_) | Err(rfid_lm::Error::TooFewReadings { .. }) => {}
                Err(e) => return Err(e.into()),
            }
        }
        let [w, d, _] = s.room.size;
        for _ in 0..clutter.sample(rng) as usize {
            let z = Vector2::new(rng.random_range(0.0..w), rng.random_range(0.0..d));
            fixes.push(Measurement { z, r: Matrix2::identity() * 0.3, tag: None });
        }
        Ok(fixes)
    }

    /// Tracks `streams` with the sensors of `mode`, gated at the scenario's `quality.gate`,
    /// and scores the result.
    ///
    /// # Errors
    /// A tracker failure.
    pub fn track(&self, streams: &Streams, mode: Mode) -> Result<ModeScore> {
        self.track_with(streams, mode, self.scenario.quality.gate)
    }

    /// Tracks `streams` with the sensors of `mode`, dropping pair frames whose quality index
    /// is below `gate` (`None` keeps every frame), and scores the result.
    ///
    /// # Errors
    /// A gate outside the 1–5 scale; a tracker failure.
    pub fn track_with(&self, streams: &Streams, mode: Mode, gate: Option<f64>) -> Result<ModeScore> {
        if let Some(g) = gate.filter(|g| !(1.0..=5.0).contains(g)) {
            return Err(Error::invalid("quality.gate", format!("{g} is outside the 1–5 scale")));
        }
        let s = &self.scenario;
        let n = streams.frames.first().map_or(0, |f| f.vision.len());
        let views: Vec<View> = self.views.iter().take(n).cloned().collect();
        if views.len() != n {
            return Err(Error::invalid("streams", format!("{n} pairs for a plan of {}", self.views.len())));
        }
        let mut tracker = Tracker::new(s, &views, mode)?;
        let mut scorer = Scorer::default();
        for f in &streams.frames {
            let vision = if mode == Mode::Rfid { vec![None; n] } else { self.gated(f, gate) };
            let est = tracker.step(f.time, &vision, f.rfid.as_deref())?;
            let drops = if mode == Mode::Rfid { 0 } else { self.gate_drops(f, gate) };
            scorer.push(f, &est, s.tracker.ospa_cutoff, drops)?;
        }
        scorer.finish(s)
    }
}

/// The per-frame scores of a tracker, accumulated.
#[derive(Default)]
struct Scorer {
    ospa: Vec<f64>,
    gospa: Vec<f64>,
    tracks: Vec<Vec<(u64, f64, f64)>>,
    assigned: Vec<Vec<Option<u64>>>,
    errors: Vec<Vec<Option<f64>>>,
    truth: Vec<Vec<TrackPoint<2>>>,
    est: Vec<Vec<TrackPoint<2>>>,
    gated: usize,
}

impl Scorer {
    fn push(&mut self, f: &Frame, est: &[Track], c: f64, gated: usize) -> Result<()> {
        let xs: Vec<Vector2<f64>> = f.truth.clone();
        let ys: Vec<Vector2<f64>> = est.iter().map(|e| Vector2::new(e.x, e.y)).collect();
        self.ospa.push(ospa(&xs, &ys, c, 2.0)?.total);
        self.gospa.push(gospa(&xs, &ys, c, 2.0)?.total);
        self.truth.push(xs.iter().enumerate().map(|(i, x)| TrackPoint { id: i as u64, x: *x }).collect());
        self.est.push(est.iter().zip(&ys).map(|(e, y)| TrackPoint { id: e.id, x: *y }).collect());
        self.tracks.push(est.iter().map(|e| (e.id, e.x, e.y)).collect());
        let labelled: Vec<(u64, Vector2<f64>)> = est.iter().zip(&ys).map(|(e, y)| (e.id, *y)).collect();
        let (ids, dists) = assigned_labels(&xs, &labelled, c);
        self.assigned.push(ids);
        self.errors.push(dists);
        self.gated += gated;
        Ok(())
    }

    fn finish(self, s: &Scenario) -> Result<ModeScore> {
        let c = s.tracker.ospa_cutoff;
        let stats = label_statistics(&self.truth, &self.est, c)?;
        let labels = stats.per_target.iter().map(|(i, l)| (s.people[*i as usize].name.clone(), l.clone())).collect();
        let n = self.ospa.len().max(1) as f64;
        let per_person = s
            .people
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let hits: Vec<f64> = self.errors.iter().filter_map(|e| e[i]).collect();
                let mean_error = if hits.is_empty() { f64::NAN } else { hits.iter().sum::<f64>() / hits.len() as f64 };
                (p.name.clone(), PersonScore { tracked: hits.len() as f64 / n, mean_error })
            })
            .collect();
        Ok(ModeScore {
            mean_ospa: self.ospa.iter().sum::<f64>() / n,
            mean_gospa: self.gospa.iter().sum::<f64>() / n,
            ospa: self.ospa,
            gospa: self.gospa,
            switches: stats.switches,
            labels,
            tracks: self.tracks,
            assigned: self.assigned,
            per_person,
            gated: self.gated,
        })
    }
}

/// The simulated sensors, frame by frame: one generator for the detection draws and clutter,
/// one for the feature jitter, one for the frame-quality assessments.
pub(crate) struct Simulator<'a> {
    system: &'a System,
    rng: ChaCha12Rng,
    jitter: ChaCha12Rng,
    quality_rng: ChaCha12Rng,
    rfid_clutter: Poisson<f64>,
    settings: ReadSettings,
    scan_every: usize,
    episodes: Vec<Vec<Episode>>,
    /// Per pair and episode, the panel's latent impairment (computed once per episode).
    impairments: Vec<Vec<f64>>,
    assessed: Vec<Assessment>,
    pub(crate) depth_errors: Vec<f64>,
}

fn poisson(rate: f64) -> Result<Poisson<f64>> {
    Poisson::new(rate.max(1e-12)).map_err(|e| Error::invalid("clutter", e.to_string()))
}

impl<'a> Simulator<'a> {
    pub(crate) fn new(system: &'a System, pairs: usize) -> Result<Self> {
        let s = &system.scenario;
        let episodes = episodes(&s.quality, pairs, s.duration, s.seed)?;
        Ok(Self {
            system,
            rng: ChaCha12Rng::seed_from_u64(s.seed),
            jitter: ChaCha12Rng::seed_from_u64(s.seed ^ 0x6a09_e667_f3bc_c908),
            quality_rng: ChaCha12Rng::seed_from_u64(s.seed ^ 0xbb67_ae85_84ca_a73b),
            rfid_clutter: poisson(s.tracker.rfid_clutter)?,
            settings: ReadSettings {
                sensitivity_dbm: s.rfid.sensitivity_dbm,
                miss_probability: s.rfid.miss_probability,
            },
            scan_every: s.scan_every(),
            impairments: episodes
                .iter()
                .enumerate()
                .map(|(j, es)| es.iter().map(|e| system.quality.impairment(j, Some(e.distortion))).collect())
                .collect::<Result<_>>()?,
            episodes,
            assessed: vec![Assessment { qi: 5.0, impairment: 0.0 }; pairs],
            depth_errors: Vec::new(),
        })
    }

    /// The number of pair slots.
    pub(crate) fn pairs(&self) -> usize {
        self.assessed.len()
    }

    /// Frame `k` as seen by the pairs in `slots` (`None`: a pair that delivers no frame).
    pub(crate) fn frame(&mut self, k: usize, slots: &[Option<&CameraPair>]) -> Result<Frame> {
        let sys = self.system;
        let s = &sys.scenario;
        let time = k as f64 / s.frame_rate;
        let truth: Vec<Vector2<f64>> = (0..sys.paths.len()).map(|i| sys.position(i, time)).collect();
        let h = s.cameras.feature_height;
        let [w, d, _] = s.room.size;
        let clutter_r = Matrix2::identity() * 0.05f64.powi(2);
        let mut seen = vec![false; truth.len()];
        let (mut vision, mut impairment) = (Vec::with_capacity(slots.len()), Vec::with_capacity(slots.len()));
        for (j, slot) in slots.iter().enumerate() {
            let now = active(&self.episodes[j], time);
            if k.is_multiple_of(s.quality.assess_every) {
                let cond = now.map(|e| self.episodes[j][e].distortion);
                self.assessed[j] = sys.quality.assess(j, cond, &mut self.quality_rng)?;
            }
            let i_now = now.map_or(0.0, |e| self.impairments[j][e]);
            impairment.push(i_now);
            let p_d = s.cameras.detection_probability * (1.0 - 0.6 * i_now);
            let jitter = s.cameras.feature_noise * (1.0 + 6.0 * i_now);
            let clutter = poisson(s.cameras.clutter_per_frame * (1.0 + 15.0 * i_now))?;
            let mut ms = Vec::new();
            for (i, q) in truth.iter().enumerate() {
                let p = Point3::new(q.x, q.y, h);
                let visible = slot.is_some_and(|pair| pair.view.sees(&p));
                seen[i] |= visible;
                // Draw the detection whether or not it is visible, so the stream of draws
                // is the same for every plan and dither setting.
                let hit = self.rng.random_bool(p_d);
                if let (true, true, Some(pair)) = (visible, hit, slot) {
                    if let Some(det) = pair.detect(&p, jitter, &mut self.jitter)? {
                        self.depth_errors.push(det.depth_error);
                        ms.push(det.measurement);
                    }
                }
            }
            for _ in 0..clutter.sample(&mut self.rng) as usize {
                let z = Vector2::new(self.rng.random_range(0.0..w), self.rng.random_range(0.0..d));
                ms.push(Measurement { z, r: clutter_r, tag: None });
            }
            vision.push(slot.map(|_| ms));
        }
        let rfid = if k.is_multiple_of(self.scan_every) {
            Some(sys.rfid_scan(time, &truth, &self.settings, &self.rfid_clutter, &mut self.rng)?)
        } else {
            None
        };
        let quality = self.assessed.iter().map(|a| a.qi).collect();
        Ok(Frame { time, truth, vision, rfid, seen, quality, impairment })
    }
}
