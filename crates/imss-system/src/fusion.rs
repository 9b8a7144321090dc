//! One GM-PHD filter over the floor plane, fed by every sensor: per frame it predicts, updates
//! with the RFID fixes when a scan arrives (each fix with its solver's covariance), then with
//! each stereo pair in turn (each a sensor with its own detection probability — zero where that
//! pair cannot see — and clutter), proposes births from unexplained measurements, and reduces
//! (the iterated-corrector multi-sensor PHD).
//!
//! State `$[x, \dot x, y, \dot y]$`, constant-velocity motion with white acceleration
//! `$\sigma_a$`; every measurement is a floor position `$z = (x, y)$`.
//!
//! Each track also carries its torso height (the posture the events are told from): a
//! random walk `$h_k = h_{k-1} + w$`, `$\operatorname{var} w = q_h \Delta t$` ([`HEIGHT_DIFFUSION`]),
//! from the prior `$\mathcal N(h_s, \sigma_0^2)$` (`$h_s$` the scenario's `feature_height`,
//! `$\sigma_0$` = [`HEIGHT_PRIOR_SD`]), updated by the Kalman filter with the height of each
//! stereo detection nearest to the track on the floor (within [`HEIGHT_RADIUS`]); its variance never
//! grows past the prior's, so a track RFID alone follows says through its covariance that no
//! sensor measures its height.
//!
//! A pair's detection probability at an estimate is its `$p_D$` times the share of a
//! 0.6 m square about the estimate that the pair sees: a person has extent and the estimate
//! has uncertainty, and a sharp visibility edge would drop a track the moment its person steps
//! behind a screen, before the next RFID scan can hold it. A point of the square counts as
//! seen when both cameras see it past the furniture and, with the scenario's
//! `tracker.expect_occlusion` (the default), past the bodies of the last frame's other tracks
//! (vertical cylinders of [`BODY_RADIUS`] and [`BODY_HEIGHT`]). A pair then does not expect
//! to see a person whom someone else stands in front of, and its misses of them do not wear
//! the track away while another pair sees them: the iterated corrector multiplies a track's
//! weight by `$1 - p_D$` for every pair that misses it, so one pair that expects a hidden
//! person and misses them frame after frame drops the track that the others hold. This
//! departs from the papers' detection model, which knows only each pair's field of view.
//!
//! The same ordering makes a track that the last pair to update missed fall below the
//! extraction threshold for that frame although the others saw it; a confirmed track is
//! therefore reported through `tracker.coast_seconds` (0.2 s) of such frames on its prediction
//! (the filter's coasting, [`gmphd::Deletion::Misses`]), not dropped and reborn.

use std::collections::BTreeMap;
use std::sync::{Arc, RwLock};

use gmphd::{
    Clutter, ConstantVelocity, Estimate, FilterState, GmPhd, GmPhdParams, MeasurementBirth, ProcessNoise, Sensor,
};
use imss_core::nalgebra::{DMatrix, Point3, SMatrix, SVector, Vector2};
use imss_core::{Gaussian, Identity, LinearMeasurement, PositionMeasurement, SensorId};
use rfid_lm::naming::{TagVotes, floor_birth, floor_model};
use serde::{Deserialize, Serialize};

use crate::error::Result;
use crate::scenario::Scenario;
use crate::vision::{BIAS_DIM, View};
use crate::world::body_hides;

type Filter = GmPhd<4, ConstantVelocity<4>>;

/// Half-width of the square about an estimate over which a pair's visibility is averaged (m).
const MARGIN: f64 = 0.3;

/// The 3 × 3 sample offsets of that square, in units of [`MARGIN`].
const MARGIN_GRID: [(f64, f64); 9] =
    [(-1.0, -1.0), (0.0, -1.0), (1.0, -1.0), (-1.0, 0.0), (0.0, 0.0), (1.0, 0.0), (-1.0, 1.0), (0.0, 1.0), (1.0, 1.0)];
type FloorSensor = Sensor<4, 2, LinearMeasurement<4, 2>>;

/// Which sensors feed the filter.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, serde::Serialize, serde::Deserialize)]
pub enum Mode {
    /// Stereo pairs only.
    Vision,
    /// RFID fixes only.
    Rfid,
    /// Both.
    Fused,
}

impl Mode {
    /// Every mode.
    pub const ALL: [Mode; 3] = [Mode::Vision, Mode::Rfid, Mode::Fused];

    /// A short name.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Vision => "vision",
            Self::Rfid => "rfid",
            Self::Fused => "fused",
        }
    }
}

/// How long a lost track's label is kept to be given back to a track reborn near it (s).
pub const LABEL_MEMORY: f64 = 5.0;

pub use rfid_lm::naming::RFID_SENSOR;

/// A reported track: the tracker's label, or the tag the RFID fixes near it name.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Track {
    /// The identity: the tag once RFID names the person, else the GM-PHD label.
    pub id: Identity,
    /// The GM-PHD label.
    pub label: u64,
    /// Floor position (m).
    pub x: f64,
    /// Floor position (m).
    pub y: f64,
    /// The covariance of `(x, y)` (m²), row by row: the filter's own account of its error.
    pub cov: [[f64; 2]; 2],
    /// Torso height above the floor (m).
    #[serde(default = "unknown_height")]
    pub height: f64,
    /// Its variance (m²): the prior's, [`HEIGHT_PRIOR_SD`]², where no camera measured it.
    #[serde(default = "unknown_height_var")]
    pub height_var: f64,
    /// Whether a camera measured the height within the last [`HEIGHT_FRESH`] seconds.
    #[serde(default)]
    pub height_seen: bool,
}

fn unknown_height() -> f64 {
    1.0
}

fn unknown_height_var() -> f64 {
    HEIGHT_PRIOR_SD * HEIGHT_PRIOR_SD
}

/// The prior standard deviation of a track's torso height (m).
pub const HEIGHT_PRIOR_SD: f64 = 0.5;

/// The torso height's random-walk diffusion `$q_h$` (m²/s): a fall's drop of a metre in a
/// second stays inside the filter's gain.
pub const HEIGHT_DIFFUSION: f64 = 0.25;

/// How long a height measurement keeps a track's height "seen" (s).
pub const HEIGHT_FRESH: f64 = 0.25;

/// The height innovation beyond which a detection is an outlier (`$\chi^2_1$`, 0.997: 3σ).
const HEIGHT_OUTLIER: f64 = 9.0;

/// Outliers in a row after which the height is taken as it comes (a true change).
const HEIGHT_PERSIST: u32 = 3;

/// How near a detection must be to a track on the floor to update its height (m): a
/// person's half-width, wider than the tracks' own error ellipses, which a lagging or
/// biased track can miss its detections by.
pub const HEIGHT_RADIUS: f64 = 0.5;

/// A track's torso height: mean, variance, the time of the estimate and of the last
/// measurement.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Height {
    mean: f64,
    var: f64,
    time: f64,
    measured: Option<f64>,
    /// Detections rejected in a row as outliers.
    #[serde(default)]
    rejected: u32,
}

impl Height {
    /// A new track's height at `time`: the standing feature height with the prior's variance,
    /// never measured.
    fn prior(standing: f64, time: f64) -> Self {
        Self { mean: standing, var: unknown_height_var(), time, measured: None, rejected: 0 }
    }
}

/// What a [`Tracker`] carries from one frame to the next, apart from its settings and the pairs'
/// views (a checkpoint: [`Tracker::state`], [`Tracker::restore`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrackerState {
    filter: FilterState<4>,
    held: Vec<(f64, Gaussian<4>)>,
    naming: TagVotes,
    #[serde(default)]
    heights: BTreeMap<u64, Height>,
    #[serde(default)]
    last: LastFrame,
}

impl TrackerState {
    /// The GM-PHD filter's part: its components, lost tracks and label counter. (An
    /// [`Identity::Label`] is a GM-PHD label.)
    pub fn filter(&self) -> &FilterState<4> {
        &self.filter
    }
}

/// The fusion tracker.
pub struct Tracker {
    filter: Filter,
    scenario: Scenario,
    /// Per pair, its sensor model; `None` while the pair is moving on the rail.
    vision: Vec<Option<Pair>>,
    rfid: FloorSensor,
    birth: MeasurementBirth<4, 2>,
    mode: Mode,
    /// Births proposed by the last RFID scan, held for the next one.
    held: Vec<(f64, Gaussian<4>)>,
    /// The tag votes and names of the GM-PHD labels.
    naming: TagVotes,
    /// The normalised innovations squared of the last frame (see [`Tracker::innovations`]).
    nis: Vec<f64>,
    /// The tracks' torso heights, by GM-PHD label.
    heights: BTreeMap<u64, Height>,
    /// What the pairs' detection models know of the last frame.
    last: Shared,
}

/// What the pairs' detection models know of the last frame: where to look for a person whose
/// torso is off the standing height, and the bodies that may hide one.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct LastFrame {
    /// Floor positions and torso heights `(x, y, h)` of the tracks and detections whose
    /// measured torso height is more than [`POSTURE_OFF`] from the standing one.
    off: Vec<[f64; 3]>,
    /// The floor positions of the confirmed tracks (empty without `expect_occlusion`).
    bodies: Vec<Vector2<f64>>,
}

/// The last frame, shared with the pairs' detection models.
type Shared = Arc<RwLock<LastFrame>>;

/// The radius of the body (a vertical cylinder about a track's floor position) that the pairs'
/// detection models expect to hide a person behind it (m): half a shoulder width.
pub const BODY_RADIUS: f64 = 0.2;

/// The height of that body (m).
pub const BODY_HEIGHT: f64 = 1.7;

/// A track's body hides only others: one within this of an estimate is its own (m; two bodies
/// of [`BODY_RADIUS`] are no closer).
const OWN_BODY: f64 = 2.0 * BODY_RADIUS;

/// How far from the standing feature height a track's measured torso must be for the pairs'
/// detection models to look for it at its own height (m).
const POSTURE_OFF: f64 = 0.2;

/// A pair as the tracker sees it: its sensor model and, where its error budget has a
/// systematic part, its view and static bias, which the filter considers.
struct Pair {
    sensor: FloorSensor,
    bias: Option<(View, gmphd::Bias)>,
}

impl Pair {
    fn new(scenario: &Scenario, i: usize, view: &View, last: &Shared) -> Result<Self> {
        let sensor = vision_sensor(scenario, i, view, last.clone())?;
        let bias = match view.bias_prior() {
            Some(b) if scenario.tracker.consider_bias => Some((view.clone(), gmphd::Bias::new(i as u32, b)?)),
            _ => None,
        };
        Ok(Self { sensor, bias })
    }
}

/// Components at least this heavy are tracks whose innovations are scored.
const NIS_WEIGHT: f64 = 0.5;

/// The gate of an innovation scored (χ² with two degrees of freedom, 0.999).
const NIS_GATE: f64 = 13.8;

impl Tracker {
    /// A tracker for `scenario` with the given pair views.
    ///
    /// # Errors
    /// Invalid tracker settings.
    pub fn new(scenario: &Scenario, views: &[View], mode: Mode) -> Result<Self> {
        let t = &scenario.tracker;
        let motion = ConstantVelocity::<4>::new(ProcessNoise::DiscreteAcceleration(t.sigma_a))?;
        let cfg = GmPhdParams::default()
            .survival(t.survival)
            .measurement_driven_birth(true)
            .gate(Some(13.8))
            .label_memory((LABEL_MEMORY * scenario.frame_rate) as usize)
            .confirm(3)
            .deletion(gmphd::Deletion::Misses { max: (t.coast_seconds * scenario.frame_rate).round() as usize })
            .check()?;
        let filter = GmPhd::new(cfg, motion, Vec::new())?;
        let (lo, hi) = scenario.floor();
        let last: Shared = Arc::default();
        let vision =
            views.iter().enumerate().map(|(i, v)| Pair::new(scenario, i, v, &last).map(Some)).collect::<Result<_>>()?;
        let clutter = Clutter::uniform(t.rfid_clutter, lo, hi)?;
        let rfid = Sensor::new(RFID_SENSOR, floor_model()?, t.rfid_detection_probability, clutter)?;
        let birth = floor_birth(t.birth_weight, 0.1, 0.5)?;
        Ok(Self {
            filter,
            scenario: scenario.clone(),
            vision,
            rfid,
            birth,
            mode,
            held: Vec::new(),
            naming: TagVotes::new(t.naming.check()?),
            nis: Vec::new(),
            heights: BTreeMap::new(),
            last,
        })
    }

    /// The tracker's state between frames (see [`TrackerState`]).
    pub fn state(&self) -> TrackerState {
        TrackerState {
            filter: self.filter.state(),
            held: self.held.clone(),
            naming: self.naming.clone(),
            heights: self.heights.clone(),
            last: self.last.read().map(|l| l.clone()).unwrap_or_default(),
        }
    }

    /// Puts the tracker in a saved state: it continues as the tracker it was saved from would
    /// (given the same settings and views).
    ///
    /// # Errors
    /// A state no tracker could have been in (non-finite values, labels beyond the counter).
    pub fn restore(&mut self, state: TrackerState) -> Result<()> {
        if !state.held.iter().all(|(w, _)| w.is_finite() && *w >= 0.0)
            || !state.naming.is_valid()
            || !state.heights.values().all(|h| h.mean.is_finite() && h.var.is_finite() && h.var > 0.0)
            || !state
                .last
                .off
                .iter()
                .flatten()
                .chain(state.last.bodies.iter().flat_map(|b| b.iter()))
                .all(|v| v.is_finite())
        {
            return Err(crate::Error::invalid(
                "tracker state",
                "non-finite held births, heights or last-frame positions",
            ));
        }
        self.filter.restore(state.filter)?;
        self.held = state.held;
        self.naming = state.naming;
        self.heights = state.heights;
        if let Ok(mut last) = self.last.write() {
            *last = state.last;
        }
        Ok(())
    }

    /// Tells the tracker where pair `i` now looks (`None` while it moves on the rail): its
    /// detection model follows the view.
    ///
    /// # Errors
    /// An index beyond the pairs the tracker was built with.
    pub fn set_view(&mut self, i: usize, view: Option<&View>) -> Result<()> {
        let sensor = view.map(|v| Pair::new(&self.scenario, i, v, &self.last)).transpose()?;
        let slot = self.vision.get_mut(i).ok_or_else(|| crate::Error::invalid("pair", format!("no pair {i}")))?;
        *slot = sensor;
        Ok(())
    }

    /// The reported tracks, each under its tag once the fixes have named it
    /// ([`rfid_lm::naming`] with the scenario's `tracker.naming`, by default
    /// [`rfid_lm::naming::NamingParams::sticky`]: three fixes, a majority of the label's votes,
    /// a tag held 1.5 s after its track was last reported, names that stick).
    fn identify(&mut self, time: f64, est: &[Estimate<4>]) -> Vec<Track> {
        let labels: Vec<u64> = est.iter().map(|e| e.label.0).collect();
        let tags = self.naming.name(time, &labels);
        let standing = self.scenario.cameras.feature_height;
        est.iter()
            .zip(tags)
            .map(|(e, tag)| {
                let h = self.heights.get(&e.label.0).copied().unwrap_or(Height::prior(standing, time));
                Track {
                    id: tag.map_or(Identity::Label(e.label.0), Identity::Tag),
                    label: e.label.0,
                    x: e.mean[0],
                    y: e.mean[2],
                    cov: [[e.cov[(0, 0)], e.cov[(0, 2)]], [e.cov[(2, 0)], e.cov[(2, 2)]]],
                    height: h.mean,
                    height_var: h.var,
                    height_seen: h.measured.is_some_and(|m| time - m <= HEIGHT_FRESH),
                }
            })
            .collect()
    }

    /// Predicts each confirmed track's torso height to `time` and updates it with the
    /// heights of the detections gated to it on the floor (each detection to its nearest
    /// track); forgets the heights of labels gone for longer than [`LABEL_MEMORY`].
    fn heights(&mut self, time: f64, est: &[Estimate<4>], vision: &[Option<&[PositionMeasurement<2>]>]) {
        let prior = unknown_height_var();
        let standing = self.scenario.cameras.feature_height;
        for e in est {
            let h = self.heights.entry(e.label.0).or_insert(Height::prior(standing, time));
            h.var = (h.var + HEIGHT_DIFFUSION * (time - h.time).max(0.0)).min(prior);
            h.time = time;
        }
        if self.mode != Mode::Rfid {
            for m in vision.iter().flatten().flat_map(|ms| ms.iter()) {
                let Some([z, r]) = m.height() else { continue };
                let nearest = est
                    .iter()
                    .map(|e| (e.label.0, (m.z() - Vector2::new(e.mean[0], e.mean[2])).norm()))
                    .filter(|(_, d)| *d <= HEIGHT_RADIUS)
                    .min_by(|a, b| a.1.total_cmp(&b.1));
                if let Some((label, _)) = nearest
                    && let Some(h) = self.heights.get_mut(&label)
                {
                    // A height far from the track's (a false detection gated to it, another
                    // person's torso) is rejected, unless such heights keep coming.
                    let nu = z - h.mean;
                    if nu * nu > HEIGHT_OUTLIER * (h.var + r) && h.rejected < HEIGHT_PERSIST {
                        h.rejected += 1;
                        continue;
                    }
                    h.rejected = 0;
                    let gain = h.var / (h.var + r);
                    h.mean += gain * nu;
                    h.var *= 1.0 - gain;
                    h.measured = Some(time);
                }
            }
        }
        self.heights.retain(|_, h| time - h.time <= LABEL_MEMORY);
    }

    /// The normalised innovations squared `$\nu^\top S^{-1} \nu$` of the last
    /// [`Tracker::step`], `$S = H P H^\top + R$` with the consider terms of a pair's static
    /// bias (see [`crate::View::with_budget`]): per sensor update, for each component heavy
    /// enough to be a track (weight ≥ 0.5), the innovation of the measurement nearest to it in
    /// that metric, when it passes the χ² gate of 0.999 (13.8, two degrees of freedom). A
    /// consistent tracker's values are χ²-distributed with two degrees of freedom (slightly
    /// thinned at the top by the gate).
    pub fn innovations(&self) -> &[f64] {
        &self.nis
    }

    /// Updates with one sensor's measurements; returns the births they propose.
    fn update(&mut self, sensor: usize, ms: &[PositionMeasurement<2>]) -> Result<Vec<(f64, Gaussian<4>)>> {
        let zs: Vec<Vector2<f64>> = ms.iter().map(|m| *m.z()).collect();
        let rs: Vec<SMatrix<f64, 2, 2>> = ms.iter().map(|m| *m.r()).collect();
        let heavy: Vec<bool> = self.filter.components().iter().map(|c| c.weight >= NIS_WEIGHT).collect();
        let report = if sensor == usize::MAX {
            self.filter.update_with_noise(&self.rfid, &zs, &rs)?
        } else {
            let Some(Some(pair)) = self.vision.get(sensor) else { return Ok(Vec::new()) };
            match &pair.bias {
                None => self.filter.update_with_noise(&pair.sensor, &zs, &rs)?,
                Some((view, bias)) => {
                    // A detection the pair cannot map (it could not have triangulated it)
                    // carries no bias term.
                    let height = self.scenario.cameras.feature_height;
                    let maps = zs
                        .iter()
                        .map(|z| Ok(view.bias_map(z, height)?.unwrap_or_else(|| DMatrix::zeros(2, BIAS_DIM))))
                        .collect::<Result<Vec<_>>>()?;
                    self.filter.update_considering(&pair.sensor, &zs, &rs, bias, &maps)?
                }
            }
        };
        for (heavy, nearest) in heavy.iter().zip(&report.nearest) {
            if let (true, Some((_, nis))) = (heavy, nearest)
                && *nis < NIS_GATE
            {
                self.nis.push(*nis);
            }
        }
        Ok(self.birth.propose(&report, &zs))
    }

    /// One frame at `time`: the pairs' detections (one list per pair, `None` for a pair that
    /// delivered no frame: moving, or dropped by the quality gate) and, when a scan arrived,
    /// the RFID fixes; returns the confirmed tracks, each under its tag once the fixes
    /// nearest to it have named the same tag three times (RFID identifies people; a track
    /// reborn after an occlusion is recognised by its tag).
    ///
    /// # Errors
    /// A time before the last frame; invalid covariances.
    pub fn step(
        &mut self,
        time: f64,
        vision: &[Option<&[PositionMeasurement<2>]>],
        rfid: Option<&[PositionMeasurement<2>]>,
    ) -> Result<Vec<Track>> {
        // A birth term lives only until the next update: the births of an RFID scan are held
        // for the next scan and that scan updates first, so that a person only RFID sees (out of
        // every camera's view) can be born; the cameras' births meet the next frame's pairs.
        self.nis.clear();
        let scan = self.mode != Mode::Vision && rfid.is_some();
        if scan {
            let held = std::mem::take(&mut self.held);
            self.filter.add_births(held)?;
        }
        self.filter.predict_to(time)?;
        if let (true, Some(fixes)) = (scan, rfid) {
            self.held = self.update(usize::MAX, fixes)?;
        }
        if self.mode != Mode::Rfid {
            for (i, ms) in vision.iter().enumerate() {
                let Some(ms) = ms else { continue };
                let births = self.update(i, ms)?;
                self.filter.add_births(births)?;
            }
        }
        self.filter.reduce();
        let est: Vec<Estimate<4>> = self.filter.extract().into_iter().filter(|e| e.confirmed).collect();
        if let (true, Some(fixes)) = (scan, rfid) {
            self.naming.vote(&est, fixes);
        }
        self.heights(time, &est, vision);
        let tracks = self.identify(time, &est);
        let standing = self.scenario.cameras.feature_height;
        // The tracks and the detections off the standing height: a person who has fallen out
        // of a pair's view must not be expected by that pair, nor their reborn track.
        let mut off: Vec<[f64; 3]> = tracks
            .iter()
            .filter(|t| {
                t.height_seen && t.height_var.sqrt() <= POSTURE_OFF && (t.height - standing).abs() > POSTURE_OFF
            })
            .map(|t| [t.x, t.y, t.height])
            .collect();
        if self.mode != Mode::Rfid {
            off.extend(vision.iter().flatten().flat_map(|ms| ms.iter()).filter_map(|m| {
                let [h, var] = m.height()?;
                (var.sqrt() <= POSTURE_OFF && (h - standing).abs() > POSTURE_OFF).then(|| [m.z().x, m.z().y, h])
            }));
        }
        let bodies = if self.scenario.tracker.expect_occlusion && self.mode != Mode::Rfid {
            tracks.iter().map(|t| Vector2::new(t.x, t.y)).collect()
        } else {
            Vec::new()
        };
        if let Ok(mut last) = self.last.write() {
            *last = LastFrame { off, bodies };
        }
        Ok(tracks)
    }
}

/// Pair `i` as a sensor: its detection probability at an estimate is `$p_D$` times the share
/// of the square about it the pair sees, at the standing feature height, or at the torso height
/// of the last frame's track or detection within [`MARGIN`] whose measured torso is off it
/// (someone sitting, lying, fallen), past the bodies of the last frame's other tracks.
fn vision_sensor(scenario: &Scenario, i: usize, view: &View, last: Shared) -> Result<FloorSensor> {
    let (lo, hi) = scenario.floor();
    let clutter = Clutter::uniform(scenario.cameras.clutter_per_frame, lo, hi)?;
    let view = Arc::new(view.clone());
    let p_d = scenario.cameras.detection_probability;
    let standing = scenario.cameras.feature_height;
    let eyes = [view.candidate.poses.0.position, view.candidate.poses.1.position];
    let frustums = view.frustums();
    Ok(Sensor::new(SensorId(i as u32), floor_model()?, p_d, clutter)?.with_detection(move |x: &SVector<f64, 4>| {
        let Ok(last) = last.read() else { return 0.0 };
        let height = last
            .off
            .iter()
            .map(|q| ((q[0] - x[0]).powi(2) + (q[1] - x[2]).powi(2), q[2]))
            .filter(|(d2, _)| *d2 <= MARGIN * MARGIN)
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .map_or(standing, |(_, h)| h);
        // The other tracks' bodies (a track's own is within `OWN_BODY` of it; squared
        // distances, as this runs for every component of every pair's update).
        let others = last.bodies.iter().filter(|b| (b.x - x[0]).powi(2) + (b.y - x[2]).powi(2) > OWN_BODY * OWN_BODY);
        let seen = MARGIN_GRID
            .iter()
            .filter(|(dx, dy)| {
                let p = Point3::new(x[0] + dx * MARGIN, x[2] + dy * MARGIN, height);
                view.sees_through(&frustums, &p)
                    && !others.clone().any(|q| eyes.iter().any(|eye| body_hides(eye, &p, q, BODY_RADIUS, BODY_HEIGHT)))
            })
            .count();
        p_d * seen as f64 / MARGIN_GRID.len() as f64
    }))
}
