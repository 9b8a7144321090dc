//! Calibration of the path-loss model from reference tags at known positions.
//!
//! `$\mathrm{RSS} = P_0 + n\,u + \varepsilon$` with `$u = -10 \log_{10}(d/d_0)$` is linear in
//! `$(P_0, n)$`, so ordinary least squares gives them, with the covariance
//! `$s^2 (A^\top A)^{-1}$`, `$s^2$` the residual variance on `m − 2` degrees of freedom.

use imss_core::nalgebra::{Matrix2, Point3, Vector2};
use imss_core::{ReaderId, RssReading};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::radio::{Layout, PathLoss};

/// A reading of a reference tag at a known position.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Reference {
    /// Where the reference tag is.
    pub position: Point3<f64>,
    /// What a reader measured.
    pub reading: RssReading,
}

/// Fitted `$P_0$` and `n` with their standard uncertainties.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Calibration {
    /// `$\hat P_0$` (dBm).
    pub p0: f64,
    /// `$\hat n$`.
    pub exponent: f64,
    /// Standard uncertainty of `$\hat P_0$`.
    pub u_p0: f64,
    /// Standard uncertainty of `$\hat n$`.
    pub u_exponent: f64,
    /// Correlation of the two estimates.
    pub correlation: f64,
    /// Residual standard deviation `s` (dB), an estimate of the shadowing `σ`.
    pub sigma: f64,
    /// Degrees of freedom, `m − 2`.
    pub dof: usize,
}

impl Calibration {
    /// The fitted model at reference distance `d0`.
    ///
    /// # Errors
    /// A fitted exponent that is not positive (the data do not follow a path loss).
    pub fn model(&self, d0: f64) -> Result<PathLoss> {
        PathLoss::new(self.p0, d0, self.exponent, self.sigma)
    }
}

fn fit(points: &[(f64, f64)]) -> Result<Calibration> {
    let m = points.len();
    if m < 3 {
        return Err(Error::TooFewReadings { readings: m, unknowns: 3 });
    }
    let mean_u = points.iter().map(|p| p.0).sum::<f64>() / m as f64;
    let spread = points.iter().map(|p| (p.0 - mean_u).powi(2)).sum::<f64>();
    if !(spread > 1e-12 * m as f64) {
        return Err(Error::NoSpread { reader: None });
    }
    let (mut ata, mut aty) = (Matrix2::zeros(), Vector2::zeros());
    for &(u, y) in points {
        let a = Vector2::new(1.0, u);
        ata += a * a.transpose();
        aty += a * y;
    }
    let inv = ata.try_inverse().ok_or(Error::NoSpread { reader: None })?;
    let beta = inv * aty;
    let rss: f64 = points.iter().map(|&(u, y)| (y - beta[0] - beta[1] * u).powi(2)).sum();
    let s2 = rss / (m - 2) as f64;
    let cov = inv * s2;
    Ok(Calibration {
        p0: beta[0],
        exponent: beta[1],
        u_p0: cov[(0, 0)].sqrt(),
        u_exponent: cov[(1, 1)].sqrt(),
        correlation: cov[(0, 1)] / (cov[(0, 0)] * cov[(1, 1)]).sqrt(),
        sigma: s2.sqrt(),
        dof: m - 2,
    })
}

/// One `$(P_0, n)$` for all readers, from reference readings.
///
/// # Errors
/// Fewer than three readings; readings that do not vary in distance ([`Error::NoSpread`]); an
/// unknown reader; `d0` not positive.
pub fn calibrate_global(layout: &Layout, refs: &[Reference], d0: f64) -> Result<Calibration> {
    imss_core::check::positive("d0", d0)?;
    let points = refs
        .iter()
        .map(|r| {
            let a = layout.reader(r.reading.reader())?.position;
            imss_core::check::all_finite("reference.position", r.position.coords.iter())?;
            Ok((-10.0 * ((r.position - a).norm().max(1e-3 * d0) / d0).log10(), r.reading.rss_dbm()))
        })
        .collect::<Result<Vec<_>>>()?;
    fit(&points)
}

/// One `$(P_0, n)$` per reader, in layout order.
///
/// # Errors
/// As [`calibrate_global`], for the first reader whose data fail (named in
/// [`Error::NoSpread`]).
pub fn calibrate_per_reader(layout: &Layout, refs: &[Reference], d0: f64) -> Result<Vec<(ReaderId, Calibration)>> {
    layout
        .readers()
        .iter()
        .map(|reader| {
            let own: Vec<Reference> = refs.iter().filter(|r| r.reading.reader() == reader.id).copied().collect();
            calibrate_global(layout, &own, d0).map(|c| (reader.id, c)).map_err(|e| match e {
                Error::NoSpread { .. } => Error::NoSpread { reader: Some(reader.id) },
                other => other,
            })
        })
        .collect()
}
