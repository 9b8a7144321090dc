//! Gaussian components with labels, and the estimates extracted from them.

use imss_core::nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};

/// A track label: the identity a component (and the target it follows) carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct Label(pub u64);

/// One weighted, labelled Gaussian of the intensity `$v(x) = \sum_i w_i \mathcal N(x; m_i, P_i)$`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Component<const S: usize> {
    /// Weight `$w_i$` (the expected number of targets it represents).
    pub weight: f64,
    /// Mean `$m_i$`.
    pub mean: SVector<f64, S>,
    /// Covariance `$P_i$`, symmetric positive definite.
    pub cov: SMatrix<f64, S, S>,
    /// The label it carries.
    pub label: Label,
    /// The label of a second target it stands for once its weight rounds to two or more.
    pub twin: Option<Label>,
    /// A birth term of this scan not yet detected by any sensor.
    #[serde(default)]
    pub(crate) undetected_birth: bool,
    /// Its cross-covariances `$C_j = \operatorname{Cov}(x, \beta_j)$` with the static bias of
    /// each source that has updated it (see [`crate::Bias`]).
    #[serde(default, skip_serializing_if = "crate::consider::CrossCovariances::is_empty")]
    pub(crate) consider: crate::consider::CrossCovariances<S>,
}

impl<const S: usize> Component<S> {
    /// The cross-covariance `$C_j$` (`$S \times n_b$`) with source `source`'s bias, `None`
    /// while that source has not updated this component (uncorrelated).
    pub fn cross_covariance(&self, source: u32) -> Option<imss_core::nalgebra::DMatrixView<'_, f64>> {
        self.consider.get(source)
    }
}

/// A target estimate extracted from the intensity.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Estimate<const S: usize> {
    /// The track label.
    pub label: Label,
    /// The state estimate.
    pub mean: SVector<f64, S>,
    /// Its covariance.
    pub cov: SMatrix<f64, S, S>,
    /// The weight of the component it came from.
    pub weight: f64,
    /// Whether the track is confirmed (its label extracted at least
    /// [`crate::GmPhdParams::confirm`] times); a tentative estimate may be clutter.
    pub confirmed: bool,
    /// Whether this is a confirmed track that was not extracted this scan, reported at its
    /// prediction until [`crate::GmPhdParams::deletion`] ends it.
    #[serde(default)]
    pub coasting: bool,
    /// The track's number as users see it: 1, 2, 3, … in the order tracks are first reported
    /// confirmed (labels themselves are sparse); `None` while tentative.
    #[serde(default)]
    pub track: Option<u64>,
}
