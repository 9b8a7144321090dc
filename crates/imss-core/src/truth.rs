//! Multi-target ground truth: per time step, the states of the targets present.

use std::collections::BTreeSet;

use nalgebra::SVector;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result, check};

/// Identifies a true target (a person) across time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct TargetId(pub u64);

/// One target's true state at one time step.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TruthTarget<const D: usize> {
    /// The target's identity.
    pub id: TargetId,
    /// Its state (position, or position and velocity).
    pub state: SVector<f64, D>,
}

/// The targets present at one time step.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TruthStep<const D: usize> {
    /// Time (seconds).
    pub time: f64,
    /// The targets present, each identity at most once.
    pub targets: Vec<TruthTarget<D>>,
}

/// A validated ground-truth sequence: strictly increasing times, finite states, and no
/// identity twice within one step.
///
/// # Example
/// ```
/// use imss_core::{GroundTruth, TargetId, TruthStep, TruthTarget};
/// use imss_core::nalgebra::Vector2;
/// let step = |t: f64| TruthStep {
///     time: t,
///     targets: vec![TruthTarget { id: TargetId(7), state: Vector2::new(t, 0.0) }],
/// };
/// let truth = GroundTruth::new(vec![step(0.0), step(1.0)])?;
/// assert_eq!(truth.target_ids().len(), 1);
/// assert!(GroundTruth::new(vec![step(1.0), step(0.0)]).is_err());
/// # Ok::<(), imss_core::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "Vec<TruthStep<D>>", into = "Vec<TruthStep<D>>")]
pub struct GroundTruth<const D: usize> {
    steps: Vec<TruthStep<D>>,
}

impl<const D: usize> GroundTruth<D> {
    /// Validates and wraps a sequence of steps.
    ///
    /// # Errors
    /// [`Error::NonFinite`], [`Error::NonMonotonicTime`], or [`Error::Invalid`] for a duplicate
    /// identity within a step.
    pub fn new(steps: Vec<TruthStep<D>>) -> Result<Self> {
        for (k, s) in steps.iter().enumerate() {
            check::finite("truth.time", s.time)?;
            if k > 0 && s.time <= steps[k - 1].time {
                return Err(Error::NonMonotonicTime {
                    field: "truth.time",
                    index: k,
                    earlier: steps[k - 1].time,
                    later: s.time,
                });
            }
            let mut seen = BTreeSet::new();
            for t in &s.targets {
                check::all_finite("truth.state", t.state.iter())?;
                if !seen.insert(t.id) {
                    return Err(Error::Invalid {
                        field: "truth.targets",
                        reason: format!("target {} appears twice at step {k}", t.id.0),
                    });
                }
            }
        }
        Ok(Self { steps })
    }

    /// The steps in time order.
    pub fn steps(&self) -> &[TruthStep<D>] {
        &self.steps
    }

    /// Number of steps.
    pub fn len(&self) -> usize {
        self.steps.len()
    }

    /// Whether there are no steps.
    pub fn is_empty(&self) -> bool {
        self.steps.is_empty()
    }

    /// Every identity that appears at least once, in order.
    pub fn target_ids(&self) -> BTreeSet<TargetId> {
        self.steps.iter().flat_map(|s| s.targets.iter().map(|t| t.id)).collect()
    }
}

impl<const D: usize> TryFrom<Vec<TruthStep<D>>> for GroundTruth<D> {
    type Error = Error;
    fn try_from(steps: Vec<TruthStep<D>>) -> Result<Self> {
        Self::new(steps)
    }
}

impl<const D: usize> From<GroundTruth<D>> for Vec<TruthStep<D>> {
    fn from(g: GroundTruth<D>) -> Self {
        g.steps
    }
}
