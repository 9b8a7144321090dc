//! Motion and measurement models shared by trackers and sensor simulators.
//!
//! Notation (as adskalman and Vo & Ma): `S` = state size, `M` = measurement size,
//! `F` transition, `Q` process noise, `H` measurement Jacobian, `R` measurement noise.
#![allow(non_snake_case)]

use nalgebra::{SMatrix, SVector};

use crate::error::Result;
use crate::gaussian::{Gaussian, validate_covariance};

/// Linear-Gaussian motion `$x_k = F(\Delta t)\,x_{k-1} + w_k,\ w_k \sim \mathcal{N}(0, Q(\Delta t))$`.
pub trait MotionModel<const S: usize> {
    /// The state transition `$F(\Delta t)$`.
    fn transition(&self, dt: f64) -> SMatrix<f64, S, S>;

    /// The process noise `$Q(\Delta t)$`, symmetric positive semi-definite.
    fn process_noise(&self, dt: f64) -> SMatrix<f64, S, S>;

    /// The Kalman prediction `$\mathcal{N}(F\mu, F\Sigma F^\top + Q)$`, exactly symmetrised.
    /// Override only for a cheaper closed form.
    fn predict(&self, g: &Gaussian<S>, dt: f64) -> Gaussian<S> {
        let F = self.transition(dt);
        let P = F * g.cov() * F.transpose() + self.process_noise(dt);
        Gaussian::new_unchecked(F * g.mean(), (P + P.transpose()) * 0.5)
    }
}

/// A measurement model `$z = h(x) + v,\ v \sim \mathcal{N}(0, R(x))$`.
///
/// Only `predict_measurement`, `jacobian` and `noise` are required; a linear model returns a
/// constant `H` from `jacobian`.
pub trait MeasurementModel<const S: usize, const M: usize> {
    /// The noise-free measurement `$h(x)$`.
    fn predict_measurement(&self, x: &SVector<f64, S>) -> SVector<f64, M>;

    /// The Jacobian `$H = \partial h / \partial x$` at `x`.
    fn jacobian(&self, x: &SVector<f64, S>) -> SMatrix<f64, M, S>;

    /// The measurement noise covariance `$R(x)$`.
    fn noise(&self, x: &SVector<f64, S>) -> SMatrix<f64, M, M>;

    /// The predicted measurement density `$\mathcal{N}(h(\mu), H\Sigma H^\top + R)$` to first
    /// order (exact for a linear model).
    fn innovation(&self, g: &Gaussian<S>) -> Gaussian<M> {
        let H = self.jacobian(g.mean());
        let S_ = H * g.cov() * H.transpose() + self.noise(g.mean());
        Gaussian::new_unchecked(self.predict_measurement(g.mean()), (S_ + S_.transpose()) * 0.5)
    }
}

/// The linear model `$z = H x + v$` with constant `H` and `R`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearMeasurement<const S: usize, const M: usize> {
    H: SMatrix<f64, M, S>,
    R: SMatrix<f64, M, M>,
}

impl<const S: usize, const M: usize> LinearMeasurement<S, M> {
    /// A linear model from `H` and `R`.
    ///
    /// # Errors
    /// A non-finite `H`, or an `R` that is not symmetric positive definite.
    pub fn new(H: SMatrix<f64, M, S>, R: SMatrix<f64, M, M>) -> Result<Self> {
        crate::error::check::all_finite("H", H.iter())?;
        Ok(Self { H, R: validate_covariance("R", R)? })
    }
    /// The measurement matrix `H`.
    pub fn h(&self) -> &SMatrix<f64, M, S> {
        &self.H
    }
    /// The noise covariance `R`.
    pub fn r(&self) -> &SMatrix<f64, M, M> {
        &self.R
    }
}

impl<const S: usize, const M: usize> MeasurementModel<S, M> for LinearMeasurement<S, M> {
    fn predict_measurement(&self, x: &SVector<f64, S>) -> SVector<f64, M> {
        self.H * x
    }
    fn jacobian(&self, _x: &SVector<f64, S>) -> SMatrix<f64, M, S> {
        self.H
    }
    fn noise(&self, _x: &SVector<f64, S>) -> SMatrix<f64, M, M> {
        self.R
    }
}
