//! Differential-depth validation (Paper II): the depth difference of two targets at a known
//! separation needs no absolute depth reference, and the quantisation errors of the two
//! estimates are independent, so
//! `$\sigma_{\Delta Z} = \sqrt{\sigma_{Z,1}^2 + \sigma_{Z,2}^2}$`.

use serde::{Deserialize, Serialize};

use crate::combine::DitheredDepth;

/// A measured depth difference with its predicted uncertainty.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DepthDifference {
    /// `$Z_2 - Z_1$`.
    pub difference: f64,
    /// `$\sqrt{\sigma_1^2 + \sigma_2^2}$`.
    pub sigma: f64,
}

impl DepthDifference {
    /// The difference of two estimates.
    pub fn between(first: &DitheredDepth, second: &DitheredDepth) -> Self {
        Self { difference: second.depth() - first.depth(), sigma: first.sigma_z.hypot(second.sigma_z) }
    }

    /// The normalised error against a known separation, `$(\Delta Z - s)/\sigma_{\Delta Z}$`.
    pub fn normalised_error(&self, separation: f64) -> f64 {
        (self.difference - separation) / self.sigma
    }
}
