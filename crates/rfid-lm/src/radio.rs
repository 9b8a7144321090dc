//! The radio model: log-distance path loss with log-normal shadowing, reader layouts, and
//! simulated readings.
//!
//! ```math
//! \mathrm{RSS}_i = P_0 - 10\,n \log_{10}\frac{\lVert x - a_i \rVert}{d_0} + \varepsilon_i,\qquad
//! \varepsilon_i \sim \mathcal N(0, \sigma^2)
//! ```
//! (Rappaport; `$P_0$` the power at the reference distance `$d_0$`, `n` the exponent, 2 in free
//! space). A reader hears a tag only above its sensitivity, and misses a read with a given
//! probability.

use imss_core::nalgebra::Point3;
use imss_core::{Checked, ReaderId, RssReading, TagId, Validate, check};
use rand::Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// Log-distance path loss with log-normal shadowing.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "PathLossRepr", into = "PathLossRepr")]
pub struct PathLoss {
    p0: f64,
    d0: f64,
    n: f64,
    sigma: f64,
}

impl PathLoss {
    /// A model with `$P_0$` (dBm) at `$d_0$` (m), exponent `n` and shadowing `σ` (dB).
    ///
    /// # Errors
    /// Non-finite values; a non-positive `$d_0$` or exponent; a negative `σ`.
    pub fn new(p0_dbm: f64, d0: f64, n: f64, sigma_db: f64) -> Result<Self> {
        check::finite("p0_dbm", p0_dbm)?;
        check::positive("d0", d0)?;
        check::positive("exponent", n)?;
        check::non_negative("sigma_db", sigma_db)?;
        Ok(Self { p0: p0_dbm, d0, n, sigma: sigma_db })
    }
    /// `$P_0$` (dBm).
    pub fn p0(&self) -> f64 {
        self.p0
    }
    /// `$d_0$` (m).
    pub fn d0(&self) -> f64 {
        self.d0
    }
    /// The exponent `n`.
    pub fn exponent(&self) -> f64 {
        self.n
    }
    /// Shadowing `σ` (dB).
    pub fn sigma(&self) -> f64 {
        self.sigma
    }
    /// The smallest distance the model is evaluated at, `$10^{-3} d_0$`: a tag exactly at a
    /// reader reads as if it were this close.
    pub fn min_distance(&self) -> f64 {
        1e-3 * self.d0
    }
    /// The mean power at distance `d`, `$P_0 - 10 n \log_{10}(d / d_0)$`.
    pub fn mean_rss(&self, d: f64) -> f64 {
        // By the natural logarithm: the localiser's residuals call this for every reader at
        // every step, and `log10` costs a `ln` and a correction more.
        self.p0 - 10.0 * std::f64::consts::LOG10_E * self.n * (d.max(self.min_distance()) / self.d0).ln()
    }
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct PathLossRepr {
    p0_dbm: f64,
    d0: f64,
    exponent: f64,
    sigma_db: f64,
}
impl TryFrom<PathLossRepr> for PathLoss {
    type Error = Error;
    fn try_from(r: PathLossRepr) -> Result<Self> {
        Self::new(r.p0_dbm, r.d0, r.exponent, r.sigma_db)
    }
}
impl From<PathLoss> for PathLossRepr {
    fn from(p: PathLoss) -> Self {
        Self { p0_dbm: p.p0, d0: p.d0, exponent: p.n, sigma_db: p.sigma }
    }
}

/// One reader: identity, position, and its own path-loss model.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Reader {
    /// Identity.
    pub id: ReaderId,
    /// Position (m).
    pub position: Point3<f64>,
    /// Its path-loss model (the same for all readers in a global model).
    pub model: PathLoss,
}

/// A validated reader layout: distinct identities and positions.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "Vec<Reader>", into = "Vec<Reader>")]
pub struct Layout {
    readers: Vec<Reader>,
}

impl Layout {
    /// A layout from readers.
    ///
    /// # Errors
    /// No readers; a non-finite position; two readers at the same place
    /// ([`Error::CoincidentReaders`]) or with the same identity.
    pub fn new(readers: Vec<Reader>) -> Result<Self> {
        check::non_empty("readers", &readers)?;
        for (i, a) in readers.iter().enumerate() {
            check::all_finite("reader.position", a.position.coords.iter())?;
            for b in &readers[..i] {
                if (a.position - b.position).norm() < 1e-9 {
                    return Err(Error::CoincidentReaders { a: b.id, b: a.id });
                }
                if a.id == b.id {
                    return Err(imss_core::Error::Invalid {
                        field: "readers",
                        reason: format!("reader id {} appears twice", a.id.0),
                    }
                    .into());
                }
            }
        }
        Ok(Self { readers })
    }

    /// Readers at `positions` sharing one model, numbered from 0.
    ///
    /// # Errors
    /// As [`Layout::new`].
    pub fn with_model(positions: &[Point3<f64>], model: PathLoss) -> Result<Self> {
        Self::new(
            positions.iter().enumerate().map(|(i, p)| Reader { id: ReaderId(i as u32), position: *p, model }).collect(),
        )
    }

    /// The readers.
    pub fn readers(&self) -> &[Reader] {
        &self.readers
    }

    /// The reader with identity `id`.
    ///
    /// # Errors
    /// [`Error::UnknownReader`].
    pub fn reader(&self, id: ReaderId) -> Result<&Reader> {
        self.readers.iter().find(|r| r.id == id).ok_or(Error::UnknownReader(id))
    }

    /// The same layout with new per-reader models (from a calibration), in reader order.
    ///
    /// # Errors
    /// A different number of models than readers.
    pub fn with_models(&self, models: &[PathLoss]) -> Result<Self> {
        if models.len() != self.readers.len() {
            return Err(imss_core::Error::DimensionMismatch {
                field: "models",
                expected: self.readers.len(),
                found: models.len(),
            }
            .into());
        }
        Ok(Self { readers: self.readers.iter().zip(models).map(|(r, m)| Reader { model: *m, ..*r }).collect() })
    }
}

impl TryFrom<Vec<Reader>> for Layout {
    type Error = Error;
    fn try_from(v: Vec<Reader>) -> Result<Self> {
        Self::new(v)
    }
}
impl From<Layout> for Vec<Reader> {
    fn from(l: Layout) -> Self {
        l.readers
    }
}

/// How readings are simulated beyond the path loss (checked by [`ReadParams::check`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReadParams {
    /// Readings weaker than this (dBm) are not reported.
    pub sensitivity_dbm: f64,
    /// Probability that a reader misses a read it could have made.
    pub miss_probability: f64,
}

/// Checked reading parameters (from [`ReadParams::check`]); reads as [`ReadParams`].
pub type ReadConfig = Checked<ReadParams>;

impl Default for ReadParams {
    fn default() -> Self {
        Self { sensitivity_dbm: -80.0, miss_probability: 0.02 }
    }
}

impl ReadParams {
    /// Checks the parameters.
    ///
    /// # Errors
    /// A non-finite sensitivity; a miss probability outside `[0, 1]`.
    pub fn check(self) -> Result<ReadConfig> {
        Checked::new(self)
    }
}

impl Validate for ReadParams {
    type Error = Error;
    fn validate(&self) -> Result<()> {
        check::finite("sensitivity_dbm", self.sensitivity_dbm)?;
        check::probability("miss_probability", self.miss_probability)?;
        Ok(())
    }
}

/// Simulated readings of one tag at `position` by every reader of `layout`, at `time`.
///
/// # Errors
/// A non-finite position or time.
pub fn simulate_readings<R: Rng + ?Sized>(
    layout: &Layout,
    tag: TagId,
    position: &Point3<f64>,
    time: f64,
    settings: &ReadConfig,
    rng: &mut R,
) -> Result<Vec<RssReading>> {
    check::all_finite("tag.position", position.coords.iter())?;
    let mut out = Vec::with_capacity(layout.readers.len());
    for r in &layout.readers {
        let mean = r.model.mean_rss((position - r.position).norm());
        let noise = Normal::new(0.0, r.model.sigma).map(|n| n.sample(rng)).unwrap_or(0.0);
        let rss = mean + noise;
        if rss < settings.sensitivity_dbm || rng.random::<f64>() < settings.miss_probability {
            continue;
        }
        out.push(RssReading::new(time, r.id, tag, rss)?);
    }
    Ok(out)
}
