//! Filter consistency (Bar-Shalom, Li & Kirubarajan 2001, §5.4): the normalised estimation
//! error squared (NEES) and innovation squared (NIS), and the χ² bands their averages over Monte
//! Carlo runs fall in when the filter's covariances are right.

use imss_core::nalgebra::{SMatrix, SVector};
use imss_core::{check, validate_covariance};
use serde::{Deserialize, Serialize};
use statrs::distribution::{ChiSquared, ContinuousCDF};

use crate::error::Result;

/// The normalised squared error `$\epsilon = e^\top P^{-1} e$` of an error `e` (estimate minus
/// truth, or an innovation) under its covariance `P` (the filter's `P` for NEES, the innovation
/// covariance `S` for NIS). A consistent filter's `ε` is χ² with `n` degrees of freedom.
///
/// # Errors
/// A non-finite error; a covariance that is not symmetric positive definite.
pub fn nees<const N: usize>(error: &SVector<f64, N>, cov: &SMatrix<f64, N, N>) -> Result<f64> {
    check::all_finite("error", error.iter())?;
    let cov = validate_covariance("cov", *cov)?;
    let chol = cov.cholesky().ok_or(imss_core::Error::NotPositiveDefinite { field: "cov" })?;
    Ok(error.dot(&chol.solve(error)))
}

/// The `p` quantile of the χ² distribution with `dof` degrees of freedom: statrs' CDF (the
/// regularised incomplete gamma function) inverted by bisection to full precision. (statrs'
/// own `inverse_cdf` gives NaN for one degree of freedom at `p = 0.001`.) Equal to SciPy's
/// `chi2.ppf` to 1e-9 relative, checked by the tests.
///
/// # Errors
/// `p` outside `(0, 1)`, `dof = 0`.
pub fn chi2_quantile(p: f64, dof: usize) -> Result<f64> {
    check::positive("dof", dof as f64)?;
    if !(p > 0.0 && p < 1.0) {
        return Err(imss_core::Error::OutOfRange { field: "p", value: p, min: 0.0, max: 1.0 }.into());
    }
    let chi2 = ChiSquared::new(dof as f64).map_err(|_| imss_core::Error::NonPositive { field: "dof", value: 0.0 })?;
    let mut hi = (dof as f64).max(1.0);
    while chi2.cdf(hi) < p {
        hi *= 2.0;
    }
    let mut lo = 0.0;
    // Bisection to the last bit (the bracket halves every step; 1100 steps reach any double).
    for _ in 0..1100 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if chi2.cdf(mid) < p { lo = mid } else { hi = mid }
    }
    Ok(0.5 * (lo + hi))
}

/// The two-sided band `[lo, hi]` that the average of `runs` independent χ²(`dof`) values falls
/// in with probability `level`: `$[\chi^2_{(1-\ell)/2}(r n),\ \chi^2_{(1+\ell)/2}(r n)] / r$`
/// (Bar-Shalom et al. 2001, eq. 5.4.2-8).
///
/// # Example
/// ```
/// use gmphd::nalgebra::{Matrix2, Vector2};
/// // The mean NEES of 50 Monte Carlo runs of a 2-D state lies in this band 95 % of the time.
/// let (lo, hi) = gmphd::chi2_band(2, 50, 0.95)?;
/// assert!(lo < 2.0 && 2.0 < hi);
/// // One error of one standard deviation on each axis: NEES 2.
/// assert!((gmphd::nees(&Vector2::new(1.0, 1.0), &Matrix2::identity())? - 2.0).abs() < 1e-12);
/// # Ok::<(), gmphd::Error>(())
/// ```
///
/// # Errors
/// `level` outside `(0, 1)`, no runs, `dof = 0`.
pub fn chi2_band(dof: usize, runs: usize, level: f64) -> Result<(f64, f64)> {
    check::positive("runs", runs as f64)?;
    if !(level > 0.0 && level < 1.0) {
        return Err(imss_core::Error::OutOfRange { field: "level", value: level, min: 0.0, max: 1.0 }.into());
    }
    let k = dof * runs;
    let r = runs as f64;
    Ok((chi2_quantile(0.5 * (1.0 - level), k)? / r, chi2_quantile(0.5 * (1.0 + level), k)? / r))
}

/// A normalised squared error over Monte Carlo runs and time: per step the average over the
/// runs and its χ² band, and over everything the average and its band.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Consistency {
    /// Degrees of freedom of each value (the state or measurement size).
    pub dof: usize,
    /// The band's probability.
    pub level: f64,
    /// Per step, the average over the runs that have a value there (NaN where none does).
    pub per_step: Vec<f64>,
    /// Per step, its band (for the number of runs with a value there).
    pub bands: Vec<(f64, f64)>,
    /// The share of steps with a value whose average lies inside its band (about `level` for
    /// a consistent filter).
    pub inside: f64,
    /// The average of every value.
    pub mean: f64,
    /// The band of that average if the values are independent: true of NIS (a consistent
    /// filter's innovations are white), not of NEES over time (its errors are correlated from
    /// step to step, so judge NEES by [`Consistency::inside`]).
    pub band: (f64, f64),
}

impl Consistency {
    /// Whether the overall average lies inside [`Consistency::band`].
    pub fn mean_inside(&self) -> bool {
        self.band.0 <= self.mean && self.mean <= self.band.1
    }

    /// The consistency of `values[k]`, the normalised squared errors of step `k` (one per run
    /// or per matched track; a step may have none).
    ///
    /// # Errors
    /// No values at all, a non-finite or negative value, `dof = 0`, `level` outside `(0, 1)`.
    pub fn of(values: &[Vec<f64>], dof: usize, level: f64) -> Result<Self> {
        let count: usize = values.iter().map(Vec::len).sum();
        if count == 0 {
            return Err(imss_core::Error::Empty { field: "values" }.into());
        }
        for v in values.iter().flatten() {
            check::non_negative("values", check::finite("values", *v)?)?;
        }
        let mut per_step = Vec::with_capacity(values.len());
        let mut bands = Vec::with_capacity(values.len());
        let (mut inside, mut steps) = (0usize, 0usize);
        for step in values {
            if step.is_empty() {
                per_step.push(f64::NAN);
                bands.push((f64::NAN, f64::NAN));
                continue;
            }
            let mean = step.iter().sum::<f64>() / step.len() as f64;
            let band = chi2_band(dof, step.len(), level)?;
            steps += 1;
            inside += usize::from(band.0 <= mean && mean <= band.1);
            per_step.push(mean);
            bands.push(band);
        }
        let mean = values.iter().flatten().sum::<f64>() / count as f64;
        Ok(Self {
            dof,
            level,
            per_step,
            bands,
            inside: inside as f64 / steps as f64,
            mean,
            band: chi2_band(dof, count, level)?,
        })
    }
}
