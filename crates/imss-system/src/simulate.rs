//! Simulation: what every sensor reports, frame by frame — per pair, each visible person
//! detected with probability `$p_D$` (lowered while the pair's frame is degraded) at the
//! stereo pair's quantised (or dithered) position, plus Poisson clutter; per RFID scan, each
//! tag's signal strengths at the readers located by Levenberg–Marquardt, plus false fixes;
//! every few frames each pair's frame quality assessed.

use imss_core::nalgebra::{Matrix2, Point2, Point3, Vector2};
use imss_core::{PositionMeasurement, SensorId};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha12Rng;
use rand_distr::{Distribution, Poisson};
use rfid_lm::{Bodies, ReadConfig, ReadParams, simulate_readings};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::fusion::RFID_SENSOR;
use crate::quality::{Assessment, Episode, active, episodes};
use crate::system::System;
use crate::vision::{CameraPair, Dithering, Imaging};
use crate::world::{DetectorSpec, PoseError, hidden_from, hit_probability};

/// Whether another person hides person `i` (torso at `p`) from either camera of `pair`.
fn hides(pair: &CameraPair, truth: &[Vector2<f64>], i: usize, p: &Point3<f64>, world: &DetectorSpec) -> bool {
    // (An absent person's position is not finite: they hide nobody.)
    let others: Vec<Vector2<f64>> =
        truth.iter().enumerate().filter(|(k, q)| *k != i && q.x.is_finite()).map(|(_, q)| *q).collect();
    let poses = &pair.view.candidate.poses;
    [poses.0.position, poses.1.position]
        .iter()
        .any(|eye| hidden_from(eye, p, &others, world.body_radius, world.body_height))
}

/// One frame of the simulated sensors: what every sensor reported at one camera frame.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorFrame {
    /// Time (s).
    pub time: f64,
    /// True floor positions, by person index.
    pub truth: Vec<Vector2<f64>>,
    /// True torso heights (m), by person index.
    pub torso: Vec<f64>,
    /// Whether each person is in the room (not away through a door).
    pub present: Vec<bool>,
    /// Per pair, its detections (clutter included); `None` when the pair delivered no frame
    /// (moving on the rail).
    pub vision: Vec<Option<Vec<PositionMeasurement<2>>>>,
    /// Per pair, the quality index of its latest assessed frame (1–5).
    pub quality: Vec<f64>,
    /// Per pair, the panel's latent impairment of this frame's condition (0 when clean).
    pub impairment: Vec<f64>,
    /// The RFID fixes, when a scan completed in this frame (from [`RFID_SENSOR`], each of the
    /// tag it located; false fixes of none).
    pub rfid: Option<Vec<PositionMeasurement<2>>>,
    /// Per person, whether any pair could see them.
    pub seen: Vec<bool>,
}

/// The simulated sensor streams of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct Streams {
    /// The frames.
    pub frames: Vec<SensorFrame>,
    /// Depth errors (along each pair's axis) of the true detections (m).
    pub depth_errors: Vec<f64>,
    /// Whether the pairs dithered.
    pub dithering: Dithering,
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

impl System {
    /// Simulates every sensor over the run with the planned pairs, dithered or not;
    /// deterministic in the scenario's seed (the detection draws do not depend on the dithering).
    ///
    /// # Errors
    /// Invalid sensor settings.
    pub fn simulate(&self, dithering: Dithering) -> Result<Streams> {
        let pairs = self.views.iter().map(|v| CameraPair::new(v.clone(), dithering)).collect::<Result<Vec<_>>>()?;
        let slots: Vec<Option<&CameraPair>> = pairs.iter().map(Some).collect();
        let mut sim = Simulator::new(self, pairs.len())?;
        let frames = (0..self.scenario.frames()).map(|k| sim.frame(k, &slots)).collect::<Result<Vec<_>>>()?;
        Ok(Streams { frames, depth_errors: sim.depth_errors, dithering })
    }

    fn rfid_scan(
        &self,
        time: f64,
        truth: &[Vector2<f64>],
        settings: &ReadConfig,
        clutter: &Poisson<f64>,
        rng: &mut ChaCha12Rng,
    ) -> Result<Vec<PositionMeasurement<2>>> {
        let s = &self.scenario;
        let mut fixes = Vec::new();
        for (i, (person, q)) in s.people.iter().zip(truth).enumerate() {
            let Some(tag) = person.tag else { continue };
            let pose = self.pose(i, time);
            if !pose.present {
                continue;
            }
            // The tag rides on the body: it drops as the torso does.
            let z = (s.rfid.tag_height + pose.torso - s.cameras.feature_height).max(0.05);
            let at = Point3::new(q.x, q.y, z);
            let readings = match &self.channel {
                None => simulate_readings(&self.layout, tag, &at, time, settings, rng)?,
                Some(channel) => {
                    let others: Vec<Point2<f64>> =
                        truth.iter().enumerate().filter(|(k, _)| *k != i).map(|(_, p)| Point2::new(p.x, p.y)).collect();
                    let bodies = Bodies { heading: Some(self.heading(i, time)), others: &others };
                    channel.read(tag, &at, &bodies, time, settings, rng)?
                }
            };
            match self.localiser.locate(&readings) {
                // A fix pinned to the room's edge can have a degenerate covariance: drop it.
                Ok(f) if f.covariance.iter().all(|v| v.is_finite()) && f.covariance.cholesky().is_some() => {
                    let r = (f.covariance + f.covariance.transpose()) * (0.5 * s.tracker.rfid_inflation);
                    fixes.push(PositionMeasurement::from_parts(time, RFID_SENSOR, f.position, r)?.with_tag(tag));
                }
                Ok(_) | Err(rfid_lm::Error::TooFewReadings { .. }) => {}
                Err(e) => return Err(e.into()),
            }
        }
        let [w, d, _] = s.room.size;
        for _ in 0..clutter.sample(rng) as usize {
            let z = Vector2::new(rng.random_range(0.0..w), rng.random_range(0.0..d));
            fixes.push(PositionMeasurement::from_parts(time, RFID_SENSOR, z, Matrix2::identity() * 0.3)?);
        }
        Ok(fixes)
    }
}

impl System {
    /// Person `i`'s heading at `time` (rad from `+x`), from their path over the next 0.1 s
    /// (the last heading while they stand).
    fn heading(&self, i: usize, time: f64) -> f64 {
        let (a, b) = (self.position(i, time), self.position(i, time + 0.1));
        let d = b - a;
        if d.norm() > 1e-6 {
            d.y.atan2(d.x)
        } else {
            let back = a - self.position(i, (time - 0.1).max(0.0));
            back.y.atan2(back.x)
        }
    }
}

/// The simulated sensors, frame by frame: one generator for the detection draws and clutter,
/// one for the feature jitter, one for the frame-quality assessments.
pub(crate) struct Simulator<'a> {
    system: &'a System,
    rng: ChaCha12Rng,
    jitter: ChaCha12Rng,
    quality_rng: ChaCha12Rng,
    /// The false detections' heights (a stream of its own, so that the others do not change).
    clutter_heights: ChaCha12Rng,
    rfid_clutter: Poisson<f64>,
    settings: ReadConfig,
    scan_every: usize,
    episodes: Vec<Vec<Episode>>,
    /// Per pair and episode, the panel's latent impairment (computed once per episode).
    impairments: Vec<Vec<f64>>,
    assessed: Vec<Assessment>,
    /// Per pair slot and person, whether the pair's last detection draw missed them.
    missed: Vec<Vec<bool>>,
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
            clutter_heights: ChaCha12Rng::seed_from_u64(s.seed ^ 0x3c6e_f372_fe94_f82b),
            rfid_clutter: poisson(s.tracker.rfid_clutter)?,
            settings: ReadParams { sensitivity_dbm: s.rfid.sensitivity_dbm, miss_probability: s.rfid.miss_probability }
                .check()?,
            scan_every: s.scan_every(),
            impairments: episodes
                .iter()
                .enumerate()
                .map(|(j, es)| es.iter().map(|e| system.quality.impairment(j, Some(e.distortion))).collect())
                .collect::<Result<_>>()?,
            episodes,
            assessed: vec![Assessment { qi: 5.0, impairment: 0.0 }; pairs],
            missed: vec![vec![false; s.people.len()]; pairs],
            depth_errors: Vec::new(),
        })
    }

    /// The number of pair slots.
    pub(crate) fn pairs(&self) -> usize {
        self.assessed.len()
    }

    /// Frame `k` as seen by the pairs in `slots` (`None`: a pair that delivers no frame).
    pub(crate) fn frame(&mut self, k: usize, slots: &[Option<&CameraPair>]) -> Result<SensorFrame> {
        let sys = self.system;
        let s = &sys.scenario;
        let time = k as f64 / s.frame_rate;
        let poses: Vec<crate::script::Pose> = (0..sys.scripts.len()).map(|i| sys.pose(i, time)).collect();
        let truth: Vec<Vector2<f64>> = poses.iter().map(|p| p.position).collect();
        // Someone away hides nobody.
        let here: Vec<Vector2<f64>> =
            poses.iter().map(|p| if p.present { p.position } else { Vector2::new(f64::NAN, f64::NAN) }).collect();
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
            let world = &s.world.detector;
            let imaging = Imaging {
                jitter,
                pixel_noise: world.pixel_noise,
                torso_offset: world.torso_offset,
                error: sys.pose_errors.get(j).copied().unwrap_or_else(PoseError::none),
            };
            // The pair's view tests, their trigonometry done once for the frame's people.
            let frustums = slot.map(|pair| pair.view.frustums());
            for (i, (q, pose)) in truth.iter().zip(&poses).enumerate() {
                let p = Point3::new(q.x, q.y, pose.torso);
                let visible = pose.present
                    && slot.zip(frustums.as_ref()).is_some_and(|(pair, frustums)| {
                        pair.view.sees_through(frustums, &p) && !(world.occlusion && hides(pair, &here, i, &p, world))
                    });
                seen[i] |= visible;
                // Draw the detection whether or not it is visible, so the stream of draws
                // is the same for every plan and dither setting.
                let hit = self.rng.random_bool(hit_probability(p_d, world.miss_correlation, self.missed[j][i]));
                self.missed[j][i] = !hit;
                if let (true, true, Some(pair)) = (visible, hit, slot) {
                    if let Some(det) = pair.detect_in(time, SensorId(j as u32), &p, &imaging, &mut self.jitter)? {
                        self.depth_errors.push(det.depth_error);
                        ms.push(det.measurement);
                    }
                }
            }
            for _ in 0..clutter.sample(&mut self.rng) as usize {
                let z = Vector2::new(self.rng.random_range(0.0..w), self.rng.random_range(0.0..d));
                let height = self.clutter_heights.random_range(0.1..1.9);
                ms.push(
                    PositionMeasurement::from_parts(time, SensorId(j as u32), z, clutter_r)?
                        .with_height(height, 0.05f64.powi(2))?,
                );
            }
            vision.push(slot.map(|_| ms));
        }
        let rfid = if k.is_multiple_of(self.scan_every) {
            Some(sys.rfid_scan(time, &truth, &self.settings, &self.rfid_clutter, &mut self.rng)?)
        } else {
            None
        };
        let quality = self.assessed.iter().map(|a| a.qi).collect();
        let torso = poses.iter().map(|p| p.torso).collect();
        let present = poses.iter().map(|p| p.present).collect();
        Ok(SensorFrame { time, truth, torso, present, vision, rfid, seen, quality, impairment })
    }
}
