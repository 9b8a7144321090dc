//! Motion models: constant velocity in any number of axes, and fixed linear-Gaussian models.
#![allow(non_snake_case)]

use imss_core::nalgebra::SMatrix;
use imss_core::{MotionModel, check, validate_covariance};

use crate::error::Result;

/// How process noise enters a constant-velocity model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ProcessNoise {
    /// Piecewise-constant (discrete) white acceleration of standard deviation `σ_a`:
    /// `$Q_1 = \sigma_a^2 G G^\top$`, `$G = [\Delta t^2/2,\ \Delta t]^\top$` (Vo & Ma 2006).
    DiscreteAcceleration(f64),
    /// Continuous white acceleration of power spectral density `q`:
    /// `$Q_1 = q \begin{bmatrix} \Delta t^3/3 & \Delta t^2/2 \\ \Delta t^2/2 & \Delta t \end{bmatrix}$`.
    ContinuousAcceleration(f64),
}

/// Constant velocity in `S / 2` axes, state order `$[x, \dot x, y, \dot y, z, \dot z]$`, with
/// `$F_1 = \begin{bmatrix} 1 & \Delta t \\ 0 & 1 \end{bmatrix}$` per axis.
///
/// # Example
/// ```
/// use gmphd::{ConstantVelocity, ProcessNoise};
/// use gmphd::imss_core::MotionModel;
/// let cv = ConstantVelocity::<4>::new(ProcessNoise::DiscreteAcceleration(5.0))?;
/// let f = cv.transition(1.0);
/// assert_eq!(f[(0, 1)], 1.0);
/// assert_eq!(cv.process_noise(1.0)[(0, 0)], 6.25); // σ² Δt⁴ / 4
/// # Ok::<(), gmphd::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConstantVelocity<const S: usize> {
    noise: ProcessNoise,
}

impl<const S: usize> ConstantVelocity<S> {
    /// A constant-velocity model with the given process noise.
    ///
    /// # Errors
    /// [`imss_core::Error::DimensionMismatch`] for an odd state size; a negative or
    /// non-finite noise level.
    pub fn new(noise: ProcessNoise) -> Result<Self> {
        if S == 0 || !S.is_multiple_of(2) {
            return Err(imss_core::Error::DimensionMismatch { field: "state", expected: S + 1, found: S }.into());
        }
        match noise {
            ProcessNoise::DiscreteAcceleration(s) => check::non_negative("sigma_a", s)?,
            ProcessNoise::ContinuousAcceleration(q) => check::non_negative("q", q)?,
        };
        Ok(Self { noise })
    }
}

impl<const S: usize> MotionModel<S> for ConstantVelocity<S> {
    fn transition(&self, dt: f64) -> SMatrix<f64, S, S> {
        let mut F = SMatrix::<f64, S, S>::identity();
        for a in 0..S / 2 {
            F[(2 * a, 2 * a + 1)] = dt;
        }
        F
    }

    fn process_noise(&self, dt: f64) -> SMatrix<f64, S, S> {
        let q1 = match self.noise {
            ProcessNoise::DiscreteAcceleration(s) => {
                let s2 = s * s;
                [s2 * dt.powi(4) / 4.0, s2 * dt.powi(3) / 2.0, s2 * dt * dt]
            }
            ProcessNoise::ContinuousAcceleration(q) => [q * dt.powi(3) / 3.0, q * dt * dt / 2.0, q * dt],
        };
        let mut Q = SMatrix::<f64, S, S>::zeros();
        for a in 0..S / 2 {
            let (i, j) = (2 * a, 2 * a + 1);
            Q[(i, i)] = q1[0];
            Q[(i, j)] = q1[1];
            Q[(j, i)] = q1[1];
            Q[(j, j)] = q1[2];
        }
        Q
    }
}

/// A fixed linear-Gaussian model `$x_k = F x_{k-1} + w$`, `$w \sim \mathcal N(0, Q)$`, for scans at a
/// fixed interval (as in scenario files). `dt` is ignored, except that a zero interval is the
/// identity (a second sensor's update at the same time stamp).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearMotion<const S: usize> {
    F: SMatrix<f64, S, S>,
    Q: SMatrix<f64, S, S>,
}

impl<const S: usize> LinearMotion<S> {
    /// A model from `F` and `Q`.
    ///
    /// # Errors
    /// A non-finite `F`, or a `Q` that is not symmetric positive semi-definite.
    pub fn new(F: SMatrix<f64, S, S>, Q: SMatrix<f64, S, S>) -> Result<Self> {
        check::all_finite("F", F.iter())?;
        // Q may be singular (no noise on some axes): check Q + εI.
        let eps = 1e-12 * Q.amax().max(1.0);
        validate_covariance("Q", Q + SMatrix::<f64, S, S>::identity() * eps)?;
        Ok(Self { F, Q: (Q + Q.transpose()) * 0.5 })
    }
}

impl<const S: usize> MotionModel<S> for LinearMotion<S> {
    fn transition(&self, dt: f64) -> SMatrix<f64, S, S> {
        if dt == 0.0 { SMatrix::identity() } else { self.F }
    }
    fn process_noise(&self, dt: f64) -> SMatrix<f64, S, S> {
        if dt == 0.0 { SMatrix::zeros() } else { self.Q }
    }
}
