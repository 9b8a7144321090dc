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
//! 3. **Track** (`gmphd`): vision only, RFID only and fused, see [`crate::Tracker`].
//! 4. **Score**: OSPA and GOSPA (`$c$` from the scenario, `$p = 2$`) per frame, label switches
//!    and the labels each person was given.

use std::collections::BTreeMap;

use coverage_ilp::{CameraModel, Demand, Instance, Planner, Status, StereoCandidate, Target, TargetKind, Tetrahedron};
use gmphd::{TrackPoint, gospa, label_statistics, ospa};
use imss_core::nalgebra::{Matrix2, Point3, Vector2};
use imss_core::{Intrinsics, TagId};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use rand_distr::{Distribution, Poisson};
use rfid_lm::{Layout, Localiser, PathLoss, ReadSettings, simulate_readings};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::fusion::{Mode, Tracker};
use crate::paths::Path;
use crate::scenario::Scenario;
use crate::vision::{CameraPair, Measurement, View};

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
    /// Per pair, its detections (clutter included).
    pub vision: Vec<Vec<Measurement>>,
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
    /// Label switches over all people.
    pub switches: usize,
    /// Per person (by name), the labels assigned, in order of first use.
    pub labels: BTreeMap<String, Vec<u64>>,
    /// Per frame, the estimates `(label, x, y)`.
    pub tracks: Vec<Vec<(u64, f64, f64)>>,
    /// Per frame and person, the label of the estimate matched to them (optimal assignment,
    /// within the OSPA cut-off).
    pub assigned: Vec<Vec<Option<u64>>>,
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
        let dominant = |range: std::ops::Range<usize>| {
            let mut count: BTreeMap<u64, usize> = BTreeMap::new();
            for k in range {
                if let Some(id) = self.assigned[k][h.person] {
                    *count.entry(id).or_insert(0) += 1;
                }
            }
            count.into_iter().max_by_key(|(id, n)| (*n, std::cmp::Reverse(*id))).map(|(id, _)| id)
        };
        let before = dominant(h.start.saturating_sub(window)..h.start)?;
        let after = dominant(h.end..(h.end + window).min(self.assigned.len()))?;
        Some(before == after)
    }
}

/// Per truth point, the label of the estimate assigned to it within `gate`.
fn assigned_labels(truth: &[Vector2<f64>], est: &[(u64, Vector2<f64>)], gate: f64) -> Vec<Option<u64>> {
    let mut out = vec![None; truth.len()];
    if truth.is_empty() || est.is_empty() {
        return out;
    }
    let big = 10.0 * gate;
    let d = |i: usize, j: usize| (truth[i] - est[j].1).norm().min(big);
    if truth.len() <= est.len() {
        let cost: Vec<f64> =
            (0..truth.len()).flat_map(|i| (0..est.len()).map(move |j| (i, j))).map(|(i, j)| d(i, j)).collect();
        for (i, j) in gmphd::assign(&cost, truth.len(), est.len()).into_iter().enumerate() {
            if d(i, j) <= gate {
                out[i] = Some(est[j].0);
            }
        }
    } else {
        let cost: Vec<f64> =
            (0..est.len()).flat_map(|j| (0..truth.len()).map(move |i| (i, j))).map(|(i, j)| d(i, j)).collect();
        for (j, i) in gmphd::assign(&cost, est.len(), truth.len()).into_iter().enumerate() {
            if d(i, j) <= gate {
                out[i] = Some(est[j].0);
            }
        }
    }
    out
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

impl System {
    /// Plans the pairs of `scenario`.
    ///
    /// # Errors
    /// An invalid scenario; a room the cameras cannot cover at all.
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
        Ok(Self { scenario, plan, views, paths, localiser, layout })
    }

    /// The pairs' views.
    pub fn views(&self) -> &[View] {
        &self.views
    }

    /// The true floor position of person `i` at `time`.
    pub fn position(&self, i: usize, time: f64) -> Vector2<f64> {
        self.paths[i].position(time)
    }

    /// Simulates every sensor over the run, dithered or not; deterministic in the scenario's
    /// seed (the detection draws do not depend on `dither`).
    ///
    /// # Errors
    /// Invalid sensor settings.
    pub fn simulate(&self, dither: bool) -> Result<Streams> {
        let s = &self.scenario;
        let pairs = self.views.iter().map(|v| CameraPair::new(v.clone(), dither)).collect::<Result<Vec<_>>>()?;
        let mut rng = StdRng::seed_from_u64(s.seed);
        let mut jitter_rng = StdRng::seed_from_u64(s.seed ^ 0x6a09_e667_f3bc_c908);
        let h = s.cameras.feature_height;
        let (p_d, clutter) = (s.cameras.detection_probability, s.cameras.clutter_per_frame);
        let poisson = |rate: f64| Poisson::new(rate.max(1e-12)).map_err(|e| Error::invalid("clutter", e.to_string()));
        let (vision_clutter, rfid_clutter) = (poisson(clutter)?, poisson(s.tracker.rfid_clutter)?);
        let settings =
            ReadSettings { sensitivity_dbm: s.rfid.sensitivity_dbm, miss_probability: s.rfid.miss_probability };
        let scan_every = (s.frame_rate / s.rfid.rate).round().max(1.0) as usize;
        let [w, d, _] = s.room.size;
        let clutter_r = Matrix2::identity() * 0.05f64.powi(2);
        let mut frames = Vec::with_capacity(s.frames());
        let mut depth_errors = Vec::new();
        for k in 0..s.frames() {
            let time = k as f64 / s.frame_rate;
            let truth: Vec<Vector2<f64>> = (0..self.paths.len()).map(|i| self.position(i, time)).collect();
            let mut seen = vec![false; truth.len()];
            let mut vision = Vec::with_capacity(pairs.len());
            for pair in &pairs {
                let mut ms = Vec::new();
                for (i, q) in truth.iter().enumerate() {
                    let p = Point3::new(q.x, q.y, h);
                    let visible = pair.view.sees(&p);
                    seen[i] |= visible;
                    // Draw the detection whether or not it is visible, so the stream of draws
                    // is the same for every plan and dither setting.
                    let hit = rng.random_bool(p_d);
                    if visible && hit {
                        if let Some(det) = pair.detect(&p, s.cameras.feature_noise, &mut jitter_rng)? {
                            depth_errors.push(det.depth_error);
                            ms.push(det.measurement);
                        }
                    }
                }
                for _ in 0..vision_clutter.sample(&mut rng) as usize {
                    let z = Vector2::new(rng.random_range(0.0..w), rng.random_range(0.0..d));
                    ms.push(Measurement { z, r: clutter_r, tag: None });
                }
                vision.push(ms);
            }
            let rfid = if k % scan_every == 0 {
                Some(self.rfid_scan(time, &truth, &settings, &rfid_clutter, &mut rng)?)
            } else {
                None
            };
            frames.push(Frame { time, truth, vision, rfid, seen });
        }
        Ok(Streams { frames, depth_errors, dithered: dither })
    }

    fn rfid_scan(
        &self,
        time: f64,
        truth: &[Vector2<f64>],
        settings: &ReadSettings,
        clutter: &Poisson<f64>,
        rng: &mut StdRng,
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

    /// Tracks `streams` with the sensors of `mode` and scores the result.
    ///
    /// # Errors
    /// A tracker failure.
    pub fn track(&self, streams: &Streams, mode: Mode) -> Result<ModeScore> {
        let s = &self.scenario;
        let mut tracker = Tracker::new(s, &self.views, mode)?;
        let c = s.tracker.ospa_cutoff;
        let (mut ospas, mut gospas, mut tracks, mut assigned) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        let (mut truth_pts, mut est_pts) = (Vec::new(), Vec::new());
        for f in &streams.frames {
            let est = tracker.step(f.time, &f.vision, f.rfid.as_deref())?;
            let xs: Vec<Vector2<f64>> = f.truth.clone();
            let ys: Vec<Vector2<f64>> = est.iter().map(|e| Vector2::new(e.x, e.y)).collect();
            ospas.push(ospa(&xs, &ys, c, 2.0)?.total);
            gospas.push(gospa(&xs, &ys, c, 2.0)?.total);
            truth_pts.push(xs.iter().enumerate().map(|(i, x)| TrackPoint { id: i as u64, x: *x }).collect::<Vec<_>>());
            est_pts.push(est.iter().zip(&ys).map(|(e, y)| TrackPoint { id: e.id, x: *y }).collect::<Vec<_>>());
            tracks.push(est.iter().map(|e| (e.id, e.x, e.y)).collect());
            let labelled: Vec<(u64, Vector2<f64>)> = est.iter().zip(&ys).map(|(e, y)| (e.id, *y)).collect();
            assigned.push(assigned_labels(&xs, &labelled, c));
        }
        let stats = label_statistics(&truth_pts, &est_pts, c)?;
        let labels = stats.per_target.iter().map(|(i, l)| (s.people[*i as usize].name.clone(), l.clone())).collect();
        let n = ospas.len().max(1) as f64;
        Ok(ModeScore {
            mean_ospa: ospas.iter().sum::<f64>() / n,
            mean_gospa: gospas.iter().sum::<f64>() / n,
            ospa: ospas,
            switches: stats.switches,
            labels,
            tracks,
            assigned,
        })
    }
}
