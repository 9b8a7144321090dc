//! Time-stamped measurements that sensors hand to trackers.

use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result, check};
use crate::gaussian::Gaussian;

/// Identifies a sensor (a stereo pair, an RFID reader array) within a system.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct SensorId(pub u32);

/// Identifies one RFID reader.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct ReaderId(pub u32);

/// Identifies one RFID tag (the identity it transmits).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct TagId(pub u64);

/// Who a reported track is: the tracker's own label until RFID names the person, then the tag
/// they carry.
///
/// Serialised as `{"label": 3}` or `{"tag": 1}`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Identity {
    /// A tracker's label (anonymous: nobody has named the person).
    Label(u64),
    /// The tag the person carries.
    Tag(TagId),
}

impl Identity {
    /// The tag, for a named track.
    pub fn tag(&self) -> Option<TagId> {
        match self {
            Self::Tag(t) => Some(*t),
            Self::Label(_) => None,
        }
    }
}

impl std::fmt::Display for Identity {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Label(l) => write!(f, "label {l}"),
            Self::Tag(t) => write!(f, "tag {}", t.0),
        }
    }
}

/// A position measurement in `D` dimensions with its covariance, its time, the sensor that
/// made it and, for an RFID fix, the tag it located: a triangulated stereo detection, an RFID
/// position fix, a detection on the floor plane (`D = 2`), in the world frame.
///
/// # Example
/// ```
/// use imss_core::nalgebra::{Matrix2, Vector2};
/// use imss_core::{PositionMeasurement, SensorId, TagId};
///
/// let fix = PositionMeasurement::from_parts(0.5, SensorId(7), Vector2::new(2.0, 1.0), Matrix2::identity() * 0.04)?
///     .with_tag(TagId(3));
/// assert_eq!(fix.tag(), Some(TagId(3)));
/// assert_eq!(fix.r()[(0, 0)], 0.04);
/// # Ok::<(), imss_core::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "PositionRepr<D>", into = "PositionRepr<D>")]
pub struct PositionMeasurement<const D: usize = 3> {
    time: f64,
    sensor: SensorId,
    position: Gaussian<D>,
    tag: Option<TagId>,
    height: Option<[f64; 2]>,
}

impl<const D: usize> PositionMeasurement<D> {
    /// A measurement at `time` (seconds) from `sensor`, of no tag.
    ///
    /// # Errors
    /// [`Error::NonFinite`] for a non-finite time; a bad position is caught by [`Gaussian::new`].
    pub fn new(time: f64, sensor: SensorId, position: Gaussian<D>) -> Result<Self> {
        check::finite("time", time)?;
        Ok(Self { time, sensor, position, tag: None, height: None })
    }

    /// Convenience: a measurement from a mean and a covariance.
    ///
    /// # Errors
    /// As [`Gaussian::new`] and [`PositionMeasurement::new`].
    pub fn from_parts(time: f64, sensor: SensorId, z: SVector<f64, D>, r: SMatrix<f64, D, D>) -> Result<Self> {
        Self::new(time, sensor, Gaussian::new(z, r)?)
    }

    /// The same measurement with covariance `r` (an inflated or deflated one).
    ///
    /// # Errors
    /// As [`Gaussian::new`].
    pub fn with_covariance(self, r: SMatrix<f64, D, D>) -> Result<Self> {
        Ok(Self { position: Gaussian::new(*self.position.mean(), r)?, ..self })
    }

    /// The same measurement, of `tag` (an RFID fix).
    pub fn with_tag(self, tag: TagId) -> Self {
        Self { tag: Some(tag), ..self }
    }

    /// The same measurement with the feature's height above the floor, `mean` (m) with
    /// variance `var` (m²): what a stereo pair also measures of a floor detection (the torso's
    /// height, from which posture and falls are told). A measurement without one (an RFID
    /// fix) says nothing of the height.
    ///
    /// # Errors
    /// [`Error::NonFinite`] for a non-finite mean or variance; [`Error::NonPositive`] for a
    /// variance that is not positive.
    pub fn with_height(self, mean: f64, var: f64) -> Result<Self> {
        check::finite("height", mean)?;
        check::positive("height variance", var)?;
        Ok(Self { height: Some([mean, var]), ..self })
    }

    /// The feature's measured height above the floor and its variance, `[mean (m), var (m²)]`,
    /// when the sensor measured it.
    pub fn height(&self) -> Option<[f64; 2]> {
        self.height
    }

    /// Time stamp (seconds).
    pub fn time(&self) -> f64 {
        self.time
    }
    /// The reporting sensor.
    pub fn sensor(&self) -> SensorId {
        self.sensor
    }
    /// The measured position and its covariance.
    pub fn position(&self) -> &Gaussian<D> {
        &self.position
    }
    /// The measured position `$z$`.
    pub fn z(&self) -> &SVector<f64, D> {
        self.position.mean()
    }
    /// Its covariance `$R$`.
    pub fn r(&self) -> &SMatrix<f64, D, D> {
        self.position.cov()
    }
    /// The tag an RFID fix located; `None` for a detection or a false fix.
    pub fn tag(&self) -> Option<TagId> {
        self.tag
    }
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields, bound = "")]
struct PositionRepr<const D: usize> {
    time: f64,
    sensor: SensorId,
    position: Gaussian<D>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    tag: Option<TagId>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    height: Option<[f64; 2]>,
}
impl<const D: usize> TryFrom<PositionRepr<D>> for PositionMeasurement<D> {
    type Error = Error;
    fn try_from(r: PositionRepr<D>) -> Result<Self> {
        let m = Self::new(r.time, r.sensor, r.position)?;
        let m = Self { tag: r.tag, ..m };
        match r.height {
            Some([mean, var]) => m.with_height(mean, var),
            None => Ok(m),
        }
    }
}
impl<const D: usize> From<PositionMeasurement<D>> for PositionRepr<D> {
    fn from(m: PositionMeasurement<D>) -> Self {
        Self { time: m.time, sensor: m.sensor, position: m.position, tag: m.tag, height: m.height }
    }
}

/// One received signal strength reading: reader, tag and power in dBm.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "RssRepr", into = "RssRepr")]
pub struct RssReading {
    time: f64,
    reader: ReaderId,
    tag: TagId,
    rss_dbm: f64,
}

impl RssReading {
    /// A reading of `rss_dbm` from `tag` at `reader`, at `time` seconds.
    ///
    /// # Errors
    /// [`Error::NonFinite`] for a non-finite time or power.
    pub fn new(time: f64, reader: ReaderId, tag: TagId, rss_dbm: f64) -> Result<Self> {
        check::finite("time", time)?;
        check::finite("rss_dbm", rss_dbm)?;
        Ok(Self { time, reader, tag, rss_dbm })
    }
    /// Time stamp (seconds).
    pub fn time(&self) -> f64 {
        self.time
    }
    /// The receiving reader.
    pub fn reader(&self) -> ReaderId {
        self.reader
    }
    /// The transmitting tag.
    pub fn tag(&self) -> TagId {
        self.tag
    }
    /// Received power in dBm.
    pub fn rss_dbm(&self) -> f64 {
        self.rss_dbm
    }
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RssRepr {
    time: f64,
    reader: ReaderId,
    tag: TagId,
    rss_dbm: f64,
}
impl TryFrom<RssRepr> for RssReading {
    type Error = Error;
    fn try_from(r: RssRepr) -> Result<Self> {
        Self::new(r.time, r.reader, r.tag, r.rss_dbm)
    }
}
impl From<RssReading> for RssRepr {
    fn from(m: RssReading) -> Self {
        Self { time: m.time, reader: m.reader, tag: m.tag, rss_dbm: m.rss_dbm }
    }
}
