//! Tracking tagged people: LM fixes with their covariance as GM-PHD measurements (Paper IV),
//! with the tag identity attached to each track.

use std::collections::BTreeMap;

use gmphd::{Clutter, ConstantVelocity, GmPhd, GmPhdParams, Label, MeasurementBirth, ProcessNoise, Sensor};
use imss_core::nalgebra::{Matrix4, SMatrix, Vector2, Vector4};
use imss_core::{Checked, LinearMeasurement, PositionMeasurement, RssReading, TagId, Validate, check};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::locate::{Fix, Localiser};
use crate::naming::{NamingParams, RFID_SENSOR, TagVotes, floor_birth, floor_model};

/// Tracker parameters for a room (checked by [`TrackerParams::check`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrackerParams {
    /// Process noise: white acceleration (m/s²) of the constant-velocity model.
    pub sigma_a: f64,
    /// Probability that a tag yields a fix in a scan.
    pub p_d: f64,
    /// Expected spurious fixes per scan (multipath).
    pub clutter_rate: f64,
    /// The room's floor, lower corner `(x, y)`.
    pub room_lo: [f64; 2],
    /// The room's floor, upper corner.
    pub room_hi: [f64; 2],
    /// Birth weight of an unexplained fix.
    pub birth_weight: f64,
    /// Prior standard deviation of a newborn's speed (m/s).
    pub velocity_std: f64,
    /// Factor on the fix covariance (multipath, model error).
    pub inflation: f64,
    /// With [`Labelling::ByTag`], a tag's track is reported while its heaviest component weighs
    /// at least this much, so that a scan or two without a fix (missed reads) coasts on the
    /// prediction instead of dropping the person.
    pub coast_weight: f64,
    /// With [`Labelling::Anonymous`], the share of a label's past tag votes kept from one scan
    /// to the next (in `[0, 1]`): `1` counts every vote since the label was born, smaller
    /// values let a label that passed to another person (labels swap where people pass within
    /// the fix accuracy) take that person's tag after a few scans. The default `0.7` forgets
    /// half of the votes in two scans. The other naming rules are
    /// [`NamingParams::fading`]'s (see [`crate::naming`]).
    #[serde(default = "default_vote_memory")]
    pub vote_memory: f64,
}

fn default_vote_memory() -> f64 {
    0.7
}

/// Checked tracker parameters (from [`TrackerParams::check`]); reads as [`TrackerParams`].
pub type TrackerConfig = Checked<TrackerParams>;

impl TrackerParams {
    /// Checks the parameters.
    ///
    /// # Errors
    /// The first bad field, by name: a non-positive noise, speed spread or inflation; a
    /// probability or weight outside `[0, 1]`; a negative clutter rate; a floor with no extent.
    pub fn check(self) -> Result<TrackerConfig> {
        Checked::new(self)
    }

    /// Defaults for people walking in a room of the given floor.
    pub fn room(lo: [f64; 2], hi: [f64; 2]) -> Self {
        Self {
            sigma_a: 0.5,
            p_d: 0.9,
            clutter_rate: 0.1,
            room_lo: lo,
            room_hi: hi,
            birth_weight: 0.1,
            velocity_std: 0.7,
            inflation: 1.5,
            coast_weight: 0.005,
            vote_memory: default_vote_memory(),
        }
    }
}

impl Validate for TrackerParams {
    type Error = Error;
    fn validate(&self) -> Result<()> {
        check::positive("sigma_a", self.sigma_a)?;
        check::probability("p_d", self.p_d)?;
        check::non_negative("clutter_rate", self.clutter_rate)?;
        check::all_finite("room_lo", self.room_lo.iter())?;
        check::all_finite("room_hi", self.room_hi.iter())?;
        for k in 0..2 {
            check::positive("room_hi", self.room_hi[k] - self.room_lo[k])?;
        }
        check::probability("birth_weight", self.birth_weight)?;
        check::positive("velocity_std", self.velocity_std)?;
        check::positive("inflation", self.inflation)?;
        check::probability("coast_weight", self.coast_weight)?;
        check::probability("vote_memory", self.vote_memory)?;
        Ok(())
    }
}

/// A track with the tag it follows.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TaggedEstimate {
    /// The tracker's label.
    pub label: Label,
    /// The tag most often associated with this label, if any.
    pub tag: Option<TagId>,
    /// State `$[x, \dot x, y, \dot y]$`.
    pub state: Vector4<f64>,
    /// Its covariance.
    pub cov: Matrix4<f64>,
}

/// One scan's output.
#[derive(Debug, Clone, PartialEq)]
pub struct Scan {
    /// The fixes of every tag heard by enough readers.
    pub fixes: Vec<Fix<2>>,
    /// The tracks.
    pub estimates: Vec<TaggedEstimate>,
}

/// How tracks get their identity.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Labelling {
    /// One GM-PHD filter per tag, fed by that tag's fixes: the tag is the label, so identities
    /// cannot swap (beyond the thesis: RFID tells who each fix is).
    ByTag,
    /// One GM-PHD filter for all fixes, as Paper IV: the filter's labels, each named by the
    /// tags of the fixes nearest to it of late ([`crate::naming`], with
    /// [`TrackerParams::vote_memory`]).
    Anonymous,
}

type Filter = GmPhd<4, ConstantVelocity<4>>;

/// A GM-PHD tracker fed by LM fixes, with measurement-driven birth and tag labels.
pub struct RfidTracker {
    localiser: Localiser<2>,
    settings: TrackerConfig,
    labelling: Labelling,
    anonymous: Filter,
    per_tag: BTreeMap<TagId, Filter>,
    sensor: Sensor<4, 2, LinearMeasurement<4, 2>>,
    birth: MeasurementBirth<4, 2>,
    votes: TagVotes,
}

impl RfidTracker {
    /// A tracker using `localiser` for the fixes, labelling tracks by tag.
    ///
    /// # Errors
    /// A filter that cannot be built from the parameters.
    pub fn new(localiser: Localiser<2>, s: TrackerConfig) -> Result<Self> {
        Self::with_labelling(localiser, s, Labelling::ByTag)
    }

    fn filter(s: &TrackerParams) -> Result<Filter> {
        let motion = ConstantVelocity::<4>::new(ProcessNoise::DiscreteAcceleration(s.sigma_a))?;
        let cfg = GmPhdParams::default().measurement_driven_birth(true).gate(Some(13.8)).check()?;
        Ok(GmPhd::new(cfg, motion, Vec::new())?)
    }

    /// A tracker with the given labelling.
    ///
    /// # Errors
    /// As [`RfidTracker::new`].
    pub fn with_labelling(localiser: Localiser<2>, s: TrackerConfig, labelling: Labelling) -> Result<Self> {
        let votes = TagVotes::new(NamingParams { memory: s.vote_memory, ..NamingParams::fading() }.check()?);
        let anonymous = Self::filter(&s)?;
        let clutter = Clutter::uniform(s.clutter_rate, Vector2::from(s.room_lo), Vector2::from(s.room_hi))?;
        let sensor = Sensor::new(RFID_SENSOR, floor_model()?, s.p_d, clutter)?;
        let birth = floor_birth(s.birth_weight, 0.5, s.velocity_std * s.velocity_std)?;
        Ok(Self { localiser, settings: s, labelling, anonymous, per_tag: BTreeMap::new(), sensor, birth, votes })
    }

    /// One filter's scan: predict, update with the fixes and their covariances, propose births
    /// from unexplained fixes, reduce, extract.
    fn run_filter(
        filter: &mut Filter,
        sensor: &Sensor<4, 2, LinearMeasurement<4, 2>>,
        birth: &MeasurementBirth<4, 2>,
        time: f64,
        zs: &[Vector2<f64>],
        rs: &[SMatrix<f64, 2, 2>],
    ) -> Result<Vec<gmphd::Estimate<4>>> {
        filter.predict_to(time)?;
        let report = filter.update_with_noise(sensor, zs, rs)?;
        filter.add_births(birth.propose(&report, zs))?;
        filter.reduce();
        Ok(filter.extract())
    }

    /// One scan: locate every tag, update the filter with the fixes, label tracks by tag.
    ///
    /// # Errors
    /// A non-monotonic time; invalid readings.
    pub fn step(&mut self, time: f64, readings: &[RssReading]) -> Result<Scan> {
        let mut by_tag: BTreeMap<TagId, Vec<RssReading>> = BTreeMap::new();
        for r in readings {
            by_tag.entry(r.tag()).or_default().push(*r);
        }
        let mut fixes = Vec::new();
        for rs in by_tag.values() {
            match self.localiser.locate(rs) {
                Ok(f) if f.covariance.iter().all(|v| v.is_finite()) => fixes.push(f),
                Ok(_) | Err(crate::Error::TooFewReadings { .. }) => {}
                Err(e) => return Err(e),
            }
        }
        let inflation = self.settings.inflation;
        let mut estimates = Vec::new();
        match self.labelling {
            Labelling::ByTag => {
                for f in &fixes {
                    if !self.per_tag.contains_key(&f.tag) {
                        self.per_tag.insert(f.tag, Self::filter(&self.settings)?);
                    }
                }
                for (tag, filter) in &mut self.per_tag {
                    let own: Vec<&Fix<2>> = fixes.iter().filter(|f| f.tag == *tag).collect();
                    let zs: Vec<Vector2<f64>> = own.iter().map(|f| f.position).collect();
                    let rs: Vec<SMatrix<f64, 2, 2>> = own.iter().map(|f| f.covariance * inflation).collect();
                    Self::run_filter(filter, &self.sensor, &self.birth, time, &zs, &rs)?;
                    // One person per tag: the heaviest component, coasting through missed fixes.
                    let heaviest = filter.components().iter().max_by(|a, b| a.weight.total_cmp(&b.weight));
                    if let Some(c) = heaviest.filter(|c| c.weight >= self.settings.coast_weight) {
                        estimates.push(TaggedEstimate {
                            label: Label(tag.0),
                            tag: Some(*tag),
                            state: c.mean,
                            cov: c.cov,
                        });
                    }
                }
            }
            Labelling::Anonymous => {
                let zs: Vec<Vector2<f64>> = fixes.iter().map(|f| f.position).collect();
                let rs: Vec<SMatrix<f64, 2, 2>> = fixes.iter().map(|f| f.covariance * inflation).collect();
                let est = Self::run_filter(&mut self.anonymous, &self.sensor, &self.birth, time, &zs, &rs)?;
                // The tags of the fixes nearest each estimate name it (crate::naming).
                let tagged: Vec<PositionMeasurement<2>> = fixes
                    .iter()
                    .zip(&rs)
                    .filter_map(|(f, r)| {
                        Some(PositionMeasurement::from_parts(time, RFID_SENSOR, f.position, *r).ok()?.with_tag(f.tag))
                    })
                    .collect();
                self.votes.vote(&est, &tagged);
                let labels: Vec<u64> = est.iter().map(|e| e.label.0).collect();
                let tags = self.votes.name(time, &labels);
                estimates.extend(est.iter().zip(tags).map(|(e, tag)| TaggedEstimate {
                    label: e.label,
                    tag,
                    state: e.mean,
                    cov: e.cov,
                }));
            }
        }
        Ok(Scan { fixes, estimates })
    }
}
