//! Time-stamped measurements that sensors hand to trackers.

use nalgebra::{Matrix3, Vector3};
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

/// A 3-D position measurement with its covariance (a triangulated stereo detection, an RFID
/// position fix), in the world frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "PositionRepr", into = "PositionRepr")]
pub struct PositionMeasurement {
    time: f64,
    sensor: SensorId,
    position: Gaussian<3>,
}

impl PositionMeasurement {
    /// A measurement at `time` (seconds) from `sensor`.
    ///
    /// # Errors
    /// [`Error::NonFinite`] for a non-finite time; a bad position is caught by [`Gaussian::new`].
    pub fn new(time: f64, sensor: SensorId, position: Gaussian<3>) -> Result<Self> {
        check::finite("time", time)?;
        Ok(Self { time, sensor, position })
    }

    /// Convenience: a measurement from a mean and a covariance.
    ///
    /// # Errors
    /// As [`Gaussian::new`] and [`PositionMeasurement::new`].
    pub fn from_parts(time: f64, sensor: SensorId, z: Vector3<f64>, r: Matrix3<f64>) -> Result<Self> {
        Self::new(time, sensor, Gaussian::new(z, r)?)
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
    pub fn position(&self) -> &Gaussian<3> {
        &self.position
    }
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct PositionRepr {
    time: f64,
    sensor: SensorId,
    position: Gaussian<3>,
}
impl TryFrom<PositionRepr> for PositionMeasurement {
    type Error = Error;
    fn try_from(r: PositionRepr) -> Result<Self> {
        Self::new(r.time, r.sensor, r.position)
    }
}
impl From<PositionMeasurement> for PositionRepr {
    fn from(m: PositionMeasurement) -> Self {
        Self { time: m.time, sensor: m.sensor, position: m.position }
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
