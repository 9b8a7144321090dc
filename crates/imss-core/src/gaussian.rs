//! Multivariate normal densities with validated mean and covariance.

use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result, check};

/// A `D`-dimensional Gaussian `$\mathcal{N}(\mu, \Sigma)$`.
///
/// [`Gaussian::new`] guarantees a finite mean and a finite, symmetric, positive-definite
/// covariance, so every method here is total.
///
/// # Example
/// ```
/// use imss_core::Gaussian;
/// use imss_core::nalgebra::{Matrix2, Vector2};
/// let g = Gaussian::new(Vector2::new(1.0, 2.0), Matrix2::new(4.0, 0.0, 0.0, 1.0))?;
/// assert!((g.mahalanobis_squared(&Vector2::new(3.0, 2.0)) - 1.0).abs() < 1e-12);
/// assert!(Gaussian::new(Vector2::zeros(), Matrix2::zeros()).is_err()); // singular
/// # Ok::<(), imss_core::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "GaussianRepr<D>", into = "GaussianRepr<D>")]
pub struct Gaussian<const D: usize> {
    mean: SVector<f64, D>,
    cov: SMatrix<f64, D, D>,
}

/// Relative asymmetry above which a covariance is rejected.
const SYMMETRY_TOLERANCE: f64 = 1e-9;

impl<const D: usize> Gaussian<D> {
    /// A Gaussian from its mean and covariance.
    ///
    /// # Errors
    /// [`Error::NonFinite`] for a non-finite entry, [`Error::NotSymmetric`] when
    /// `$\max|\Sigma_{ij} - \Sigma_{ji}| > 10^{-9} \max|\Sigma|$`, and
    /// [`Error::NotPositiveDefinite`] when the Cholesky factorisation fails.
    pub fn new(mean: SVector<f64, D>, cov: SMatrix<f64, D, D>) -> Result<Self> {
        check::all_finite("gaussian.mean", mean.iter())?;
        Ok(Self { mean, cov: validate_covariance("gaussian.cov", cov)? })
    }

    /// A Gaussian without validation, for hot loops whose arithmetic keeps `Σ` symmetric
    /// positive definite (a Kalman prediction, say). The caller guarantees the invariants.
    pub fn new_unchecked(mean: SVector<f64, D>, cov: SMatrix<f64, D, D>) -> Self {
        Self { mean, cov }
    }

    /// The mean `μ`.
    pub fn mean(&self) -> &SVector<f64, D> {
        &self.mean
    }

    /// The covariance `Σ`.
    pub fn cov(&self) -> &SMatrix<f64, D, D> {
        &self.cov
    }

    /// The squared Mahalanobis distance `$(x - \mu)^\top \Sigma^{-1} (x - \mu)$`.
    pub fn mahalanobis_squared(&self, x: &SVector<f64, D>) -> f64 {
        let r = x - self.mean;
        match self.cov.cholesky() {
            Some(ch) => r.dot(&ch.solve(&r)),
            None => f64::INFINITY,
        }
    }

    /// The log density `$-\tfrac12 [D \ln 2\pi + \ln|\Sigma| + (x-\mu)^\top\Sigma^{-1}(x-\mu)]$`.
    pub fn log_pdf(&self, x: &SVector<f64, D>) -> f64 {
        let Some(ch) = self.cov.cholesky() else {
            return f64::NEG_INFINITY;
        };
        let r = x - self.mean;
        let log_det = 2.0 * ch.l_dirty().diagonal().iter().map(|d| d.ln()).sum::<f64>();
        -0.5 * ((D as f64) * (2.0 * core::f64::consts::PI).ln() + log_det + r.dot(&ch.solve(&r)))
    }

    /// The density at `x`.
    pub fn pdf(&self, x: &SVector<f64, D>) -> f64 {
        self.log_pdf(x).exp()
    }

    /// The standard deviations `$\sqrt{\Sigma_{ii}}$`.
    pub fn std_devs(&self) -> SVector<f64, D> {
        self.cov.diagonal().map(f64::sqrt)
    }
}

/// Checks that `cov` is finite, symmetric and positive definite, and returns it exactly
/// symmetrised.
///
/// # Errors
/// As [`Gaussian::new`], naming `field`.
pub fn validate_covariance<const D: usize>(field: &'static str, cov: SMatrix<f64, D, D>) -> Result<SMatrix<f64, D, D>> {
    check::all_finite(field, cov.iter())?;
    let scale = cov.amax();
    let asymmetry = (cov - cov.transpose()).amax();
    if scale > 0.0 && asymmetry > SYMMETRY_TOLERANCE * scale {
        return Err(Error::NotSymmetric { field, asymmetry: asymmetry / scale });
    }
    let sym = (cov + cov.transpose()) * 0.5;
    if sym.cholesky().is_none() {
        return Err(Error::NotPositiveDefinite { field });
    }
    Ok(sym)
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields, bound = "")]
struct GaussianRepr<const D: usize> {
    mean: SVector<f64, D>,
    cov: SMatrix<f64, D, D>,
}

impl<const D: usize> TryFrom<GaussianRepr<D>> for Gaussian<D> {
    type Error = Error;
    fn try_from(r: GaussianRepr<D>) -> Result<Self> {
        Gaussian::new(r.mean, r.cov)
    }
}

impl<const D: usize> From<Gaussian<D>> for GaussianRepr<D> {
    fn from(g: Gaussian<D>) -> Self {
        Self { mean: g.mean, cov: g.cov }
    }
}
