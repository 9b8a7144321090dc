//! Sensors: a measurement model with its detection probability and clutter intensity.

use std::sync::Arc;

use imss_core::nalgebra::SVector;
use imss_core::{MeasurementModel, SensorId, check};

use crate::error::Result;

/// A shared scalar function of a vector, `$f: \mathbb R^N \to \mathbb R$`.
pub type ScalarFn<const N: usize> = Arc<dyn Fn(&SVector<f64, N>) -> f64 + Send + Sync>;

/// The probability `$p_D(x)$` that a target in state `x` is detected.
#[derive(Clone)]
pub enum DetectionProbability<const S: usize> {
    /// The same everywhere.
    Constant(f64),
    /// Depends on the state, e.g. zero outside a camera's field of view. The filter evaluates
    /// it at each component's mean (Vo & Ma 2006, §III-D); values are clamped to `[0, 1]`.
    StateDependent(ScalarFn<S>),
}

impl<const S: usize> DetectionProbability<S> {
    /// `$p_D(x)$`, clamped to `[0, 1]` (NaN counts as 0).
    pub fn at(&self, x: &SVector<f64, S>) -> f64 {
        let p = match self {
            Self::Constant(p) => *p,
            Self::StateDependent(f) => f(x),
        };
        if p.is_nan() { 0.0 } else { p.clamp(0.0, 1.0) }
    }
}

impl<const S: usize> core::fmt::Debug for DetectionProbability<S> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::Constant(p) => write!(f, "Constant({p})"),
            Self::StateDependent(_) => write!(f, "StateDependent(..)"),
        }
    }
}

/// The Poisson clutter intensity `$\kappa(z)$`.
#[derive(Clone)]
pub enum Clutter<const M: usize> {
    /// `λ` false measurements per scan, uniform over the box `[lo, hi]`:
    /// `$\kappa = \lambda / \mathrm{vol}$` inside, zero outside.
    Uniform {
        /// Mean number per scan, `λ`.
        rate: f64,
        /// Lower corner of the region.
        lo: SVector<f64, M>,
        /// Upper corner of the region.
        hi: SVector<f64, M>,
    },
    /// Any intensity (per unit measurement volume).
    Custom(ScalarFn<M>),
}

impl<const M: usize> Clutter<M> {
    /// Uniform clutter of `rate` per scan over `[lo, hi]`.
    ///
    /// # Errors
    /// A negative or non-finite rate; a region with `hi ≤ lo` on some axis.
    pub fn uniform(rate: f64, lo: SVector<f64, M>, hi: SVector<f64, M>) -> Result<Self> {
        check::non_negative("clutter_rate", rate)?;
        check::all_finite("clutter_region", lo.iter().chain(hi.iter()))?;
        for i in 0..M {
            check::positive("clutter_region.extent", hi[i] - lo[i])?;
        }
        Ok(Self::Uniform { rate, lo, hi })
    }

    /// `$\kappa(z)$`.
    pub fn intensity(&self, z: &SVector<f64, M>) -> f64 {
        match self {
            Self::Uniform { rate, lo, hi } => {
                let inside = (0..M).all(|i| z[i] >= lo[i] && z[i] <= hi[i]);
                if inside { rate / (0..M).map(|i| hi[i] - lo[i]).product::<f64>() } else { 0.0 }
            }
            Self::Custom(f) => f(z).max(0.0),
        }
    }
}

impl<const M: usize> core::fmt::Debug for Clutter<M> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::Uniform { rate, lo, hi } => write!(f, "Uniform {{ rate: {rate}, lo: {lo:?}, hi: {hi:?} }}"),
            Self::Custom(_) => write!(f, "Custom(..)"),
        }
    }
}

/// A sensor: what it measures (`H`), how often it sees a target (`p_D`) and how much clutter
/// it reports (`κ`). A nonlinear model is linearised at each component (extended Kalman
/// update); a linear one gives the exact Kalman update.
#[derive(Debug, Clone)]
pub struct Sensor<const S: usize, const M: usize, H> {
    /// Identity in multi-sensor systems.
    pub id: SensorId,
    /// The measurement model.
    pub model: H,
    /// Detection probability.
    pub detection: DetectionProbability<S>,
    /// Clutter intensity.
    pub clutter: Clutter<M>,
}

impl<const S: usize, const M: usize, H: MeasurementModel<S, M>> Sensor<S, M, H> {
    /// A sensor with a constant detection probability.
    ///
    /// # Errors
    /// `p_d` outside `[0, 1]`.
    pub fn new(id: SensorId, model: H, p_d: f64, clutter: Clutter<M>) -> Result<Self> {
        check::probability("p_d", p_d)?;
        Ok(Self { id, model, detection: DetectionProbability::Constant(p_d), clutter })
    }

    /// The same sensor with a state-dependent detection probability.
    #[must_use]
    pub fn with_detection(self, f: impl Fn(&SVector<f64, S>) -> f64 + Send + Sync + 'static) -> Self {
        Self { detection: DetectionProbability::StateDependent(Arc::new(f)), ..self }
    }
}
