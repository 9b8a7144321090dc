//! Filter parameters: unchecked builder, then validated configuration (linfa's pattern).

use imss_core::{Checked, Validate, check};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// GM-PHD parameters, with the defaults of Vo & Ma (2006) and Vo's RFS toolbox.
///
/// # Example
/// ```
/// use gmphd::GmPhdParams;
/// let cfg = GmPhdParams::default().survival(0.99).gate(Some(13.8)).check()?;
/// assert_eq!(cfg.merge, 4.0);
/// assert!(GmPhdParams::default().survival(1.5).check().is_err());
/// # Ok::<(), gmphd::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GmPhdParams {
    /// Survival probability `$p_S$`.
    pub survival: f64,
    /// Pruning threshold `T`: components lighter than this are dropped.
    pub prune: f64,
    /// Merging threshold `U` (squared Mahalanobis distance).
    pub merge: f64,
    /// The most components kept, `$J_{max}$`.
    pub cap: usize,
    /// Extraction threshold on the weight.
    pub extract: f64,
    /// Gate on the squared Mahalanobis distance of a measurement from a component's
    /// predicted measurement (`None`: no gating). χ²(0.999) is 13.8 in 2-D, 16.3 in 3-D.
    pub gate: Option<f64>,
    /// Upper bound on a merged component's weight: 1 by default, as Stone Soup, so that one
    /// component stands for at most one target (a merge of two tracks keeps the second label as
    /// the component's twin); `None` leaves it unbounded, as Vo & Ma.
    pub max_merged_weight: Option<f64>,
    /// Keep birth terms that no sensor detected in their scan (Vo & Ma keep them; Stone Soup
    /// drops them).
    pub keep_undetected_births: bool,
    /// Whether an empty static birth model is acceptable because births are proposed from
    /// measurements ([`crate::GmPhd::add_births`]).
    pub measurement_driven_birth: bool,
    /// Scans a lost track's label is remembered, to be given back to a new estimate that
    /// appears where it was predicted (0 disables it).
    pub label_memory: usize,
    /// Squared Mahalanobis gate (on the whole state) for giving a remembered label back;
    /// `None` takes χ² at 99.9 % for the state dimension.
    pub relabel_gate: Option<f64>,
    /// Extractions after which a label's estimates are confirmed (M-of-M confirmation; 1
    /// confirms at once).
    pub confirm: usize,
}

/// Checked GM-PHD parameters (from [`GmPhdParams::check`]); reads as [`GmPhdParams`].
pub type GmPhdConfig = Checked<GmPhdParams>;

impl Default for GmPhdParams {
    fn default() -> Self {
        Self {
            survival: 0.99,
            prune: 1e-5,
            merge: 4.0,
            cap: 100,
            extract: 0.5,
            gate: None,
            max_merged_weight: Some(1.0),
            keep_undetected_births: false,
            measurement_driven_birth: false,
            label_memory: 10,
            relabel_gate: None,
            confirm: 2,
        }
    }
}

macro_rules! setter {
    ($(#[$doc:meta])* $name:ident: $t:ty) => {
        $(#[$doc])*
        #[must_use]
        pub fn $name(mut self, value: $t) -> Self {
            self.$name = value;
            self
        }
    };
}

impl GmPhdParams {
    setter!(/// Survival probability `$p_S$`.
        survival: f64);
    setter!(/// Pruning threshold.
        prune: f64);
    setter!(/// Merging threshold (squared Mahalanobis).
        merge: f64);
    setter!(/// Maximum number of components.
        cap: usize);
    setter!(/// Extraction weight threshold.
        extract: f64);
    setter!(/// Squared Mahalanobis gate, or `None`.
        gate: Option<f64>);
    setter!(/// Bound on merged weights, or `None`.
        max_merged_weight: Option<f64>);
    setter!(/// Keep undetected birth terms.
        keep_undetected_births: bool);
    setter!(/// Allow an empty static birth model (births come from measurements).
        measurement_driven_birth: bool);
    setter!(/// Scans to remember a lost label (0: off).
        label_memory: usize);
    setter!(/// Gate for giving a remembered label back (`None`: χ² at 99.9 %).
        relabel_gate: Option<f64>);
    setter!(/// Extractions needed to confirm a track.
        confirm: usize);

    /// Validates the parameters.
    ///
    /// # Errors
    /// The first bad field, by name: probabilities outside `[0, 1]`, negative thresholds, a zero
    /// cap, a non-positive gate.
    pub fn check(self) -> Result<GmPhdConfig> {
        Checked::new(self)
    }
}

impl Validate for GmPhdParams {
    type Error = Error;
    fn validate(&self) -> Result<()> {
        let c = self;
        check::probability("survival", c.survival)?;
        check::in_range("prune", c.prune, 0.0, 1.0)?;
        check::non_negative("merge", c.merge)?;
        check::positive("cap", c.cap as f64)?;
        check::non_negative("extract", c.extract)?;
        if let Some(g) = c.gate {
            check::positive("gate", g)?;
        }
        if let Some(w) = c.max_merged_weight {
            check::positive("max_merged_weight", w)?;
        }
        if let Some(g) = c.relabel_gate {
            check::positive("relabel_gate", g)?;
        }
        check::positive("confirm", c.confirm as f64)?;
        Ok(())
    }
}
