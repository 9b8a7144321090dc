//! Measurement-driven (adaptive) birth: measurements that existing tracks do not explain
//! propose birth terms for the next scan (after Ristic, Clark, Vo & Vo 2012, simplified).

use std::sync::Arc;

use imss_core::nalgebra::SVector;
use imss_core::{Gaussian, check};

use crate::error::Result;
use crate::filter::UpdateReport;

/// A rule that turns a measurement into the Gaussian of a target that may have produced it.
pub type StateOf<const S: usize, const M: usize> = Arc<dyn Fn(&SVector<f64, M>) -> Gaussian<S> + Send + Sync>;

/// Adaptive birth: every measurement explained less than `threshold` by existing tracks gives a
/// birth term of weight `$w_b (1 - \text{explained})$` at the state `state_of(z)` in the next scan.
///
/// # Example
/// ```
/// use gmphd::MeasurementBirth;
/// use gmphd::imss_core::Gaussian;
/// use gmphd::nalgebra::{Matrix4, Vector2, Vector4};
/// // Position from the measurement, velocity unknown (σ = 1 m/s).
/// let birth = MeasurementBirth::new(0.05, 0.5, |z: &Vector2<f64>| {
///     Gaussian::new(Vector4::new(z.x, 0.0, z.y, 0.0), Matrix4::from_diagonal(&Vector4::new(1.0, 1.0, 1.0, 1.0)))
///         .expect("a valid covariance")
/// })?;
/// # Ok::<(), gmphd::Error>(())
/// ```
#[derive(Clone)]
pub struct MeasurementBirth<const S: usize, const M: usize> {
    weight: f64,
    threshold: f64,
    state_of: StateOf<S, M>,
}

impl<const S: usize, const M: usize> MeasurementBirth<S, M> {
    /// A rule with birth weight `$w_b$` and explanation threshold in `[0, 1]`.
    ///
    /// # Errors
    /// A weight outside `[0, 1]` or a threshold outside `[0, 1]`.
    pub fn new(
        weight: f64,
        threshold: f64,
        state_of: impl Fn(&SVector<f64, M>) -> Gaussian<S> + Send + Sync + 'static,
    ) -> Result<Self> {
        check::probability("birth_weight", weight)?;
        check::probability("threshold", threshold)?;
        Ok(Self { weight, threshold, state_of: Arc::new(state_of) })
    }

    /// The birth terms proposed by one update's measurements.
    pub fn propose(&self, report: &UpdateReport, measurements: &[SVector<f64, M>]) -> Vec<(f64, Gaussian<S>)> {
        report
            .explained
            .iter()
            .zip(measurements)
            .filter(|(e, _)| **e < self.threshold)
            .map(|(e, z)| (self.weight * (1.0 - e), (self.state_of)(z)))
            .collect()
    }
}

impl<const S: usize, const M: usize> core::fmt::Debug for MeasurementBirth<S, M> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("MeasurementBirth")
            .field("weight", &self.weight)
            .field("threshold", &self.threshold)
            .finish_non_exhaustive()
    }
}
