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
/// // A person tracker at 25 frames per second coasts through 10 missed frames.
/// assert_eq!(GmPhdParams::people(25.0)?.deletion, gmphd::Deletion::Misses { max: 10 });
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
    /// Extractions after which a label's estimates are confirmed (1 confirms at once).
    pub confirm: usize,
    /// The window of the confirmation rule: `Some(n)` confirms a label extracted
    /// [`GmPhdParams::confirm`] times within its last `n` scans (M-of-N, `n ≤ 64`); `None`
    /// counts its extractions since birth.
    pub confirm_within: Option<usize>,
    /// When a confirmed track that the filter stops extracting (a missed detection drops its
    /// weight below the extraction threshold) stops being reported. Until then it **coasts**:
    /// its prediction is reported, flagged [`crate::Estimate::coasting`]. The default,
    /// `Misses { max: 0 }`, reports no coasting track (Vo & Ma's filter);
    /// [`GmPhdParams::people`] coasts a person tracker through 0.4 s of misses.
    pub deletion: Deletion,
}

/// The rule that ends a coasting track (see [`GmPhdParams::deletion`]).
///
/// A track coasts from the first scan it is confirmed and not extracted; it is reported again
/// as an ordinary estimate once extracted (its own component detected again, or a new estimate
/// given its label back within [`GmPhdParams::label_memory`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "rule", rename_all = "snake_case", deny_unknown_fields)]
pub enum Deletion {
    /// Deleted after more than `max` consecutive scans without extraction (MATLAB's
    /// `trackerGNN` with `DeletionThreshold = [max+1 max+1]`, Stone Soup's
    /// `UpdateTimeStepsDeleter`).
    Misses {
        /// The most consecutive missed scans reported (0: no coasting).
        max: usize,
    },
    /// Deleted once fewer than `m` of the track's last `n` scans extracted it (`1 ≤ m ≤ n ≤
    /// 64`).
    MOfN {
        /// Extractions needed in the window.
        m: usize,
        /// The window, in scans.
        n: usize,
    },
    /// Deleted once the weight the filter carries under the track's label (its missed-detection
    /// component, `$(1 - p_D)\,p_S$` lighter at every miss) falls below `min`, `0 < min ≤ 1`
    /// (an existence test).
    Weight {
        /// The least weight of a coasting track.
        min: f64,
    },
}

impl Default for Deletion {
    fn default() -> Self {
        Self::Misses { max: 0 }
    }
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
            confirm_within: None,
            deletion: Deletion::default(),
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
    setter!(/// The confirmation window (M-of-N), or `None`.
        confirm_within: Option<usize>);
    setter!(/// The deletion rule of coasting tracks.
        deletion: Deletion);

    /// A person tracker's settings at `frame_rate` scans per second: a confirmed track coasts
    /// through misses for 0.4 s (10 scans at 25 frames per second, where a detector that misses
    /// a third of the people misses one five times running once in 250 frames), and a lost
    /// label is remembered twice as long. The rest as [`GmPhdParams::default`].
    ///
    /// # Errors
    /// A frame rate that is not positive and finite.
    pub fn people(frame_rate: f64) -> Result<Self> {
        check::positive("frame_rate", check::finite("frame_rate", frame_rate)?)?;
        let coast = (0.4 * frame_rate).ceil().max(1.0) as usize;
        Ok(Self::default().deletion(Deletion::Misses { max: coast }).label_memory(2 * coast))
    }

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
        if let Some(n) = c.confirm_within {
            check::in_range("confirm_within", n as f64, c.confirm as f64, 64.0)?;
        }
        match c.deletion {
            Deletion::Misses { .. } => {}
            Deletion::MOfN { m, n } => {
                check::positive("deletion.m", m as f64)?;
                check::in_range("deletion.n", n as f64, m as f64, 64.0)?;
            }
            Deletion::Weight { min } => {
                check::in_range("deletion.min", check::positive("deletion.min", min)?, 0.0, 1.0)?;
            }
        }
        Ok(())
    }
}
