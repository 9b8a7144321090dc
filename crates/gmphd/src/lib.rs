//! A labelled Gaussian-mixture PHD multi-target tracker.
//!
//! The probability hypothesis density (PHD) filter propagates the first moment (intensity) of
//! the multi-target posterior. With linear-Gaussian models it is a weighted sum of Gaussians
//! (Vo & Ma 2006, Prop. 2):
//! ```math
//! v_{k|k}(x) = (1 - p_D)\,v_{k|k-1}(x)
//!   + \sum_{z \in Z_k} \sum_j \frac{p_D\,w_j\,q_j(z)}{\kappa(z) + p_D \sum_l w_l q_l(z)}\,
//!     \mathcal N(x; m_{j}(z), P_{j}),
//! ```
//! followed by pruning, merging and capping of the components and extraction of the states.
//! Every component carries a [`Label`] (Paper VII, after Clark, Panta & Vo): birth terms get
//! fresh labels, updated and predicted components keep their parent's, a merge keeps the
//! heaviest member's, duplicates at extraction are split, and a label lost for a few scans is
//! given back when a new estimate appears where the lost track was predicted.
//!
//! | concept | items |
//! | --- | --- |
//! | filter | [`GmPhd`], [`GmPhdParams`] (track management: [`Deletion`], [`GmPhdParams::people`]), [`GmPhdConfig`], [`UpdateReport`]; checkpoints: [`FilterState`], [`GmPhd::state`], [`GmPhd::restore`] |
//! | static sensor biases (Schmidt's consider filter) | [`Bias`], [`GmPhd::update_considering`], [`Component::cross_covariance`] |
//! | birth | static terms in [`GmPhd::new`]; measurement-driven: [`MeasurementBirth`], [`GmPhd::add_births`] |
//! | components and output | [`Component`], [`Estimate`], [`Label`] |
//! | models | [`ConstantVelocity`], [`ProcessNoise`], [`LinearMotion`], [`Sensor`], [`DetectionProbability`], [`Clutter`] |
//! | metrics | [`ospa`], [`gospa`], [`MAX_CUTOFF_POWER`], [`ospa2`], [`label_statistics`], [`assign`] |
//! | filter consistency | [`nees`] (also NIS), [`chi2_quantile`], [`chi2_band`], [`Consistency`] over runs and time (Bar-Shalom) |
//! | tracking scores (CLEAR MOT, IDF1, HOTA) | [`MotSequence`] (of [`TrackPoint`]s or [`TrackBox`]es, [`BoundingBox`], [`Measure`]); [`clear_mot`] → [`ClearMot`] under a [`Convention`]; [`identity`] → [`Identity`] (IDF1); [`hota`] → [`Hota`] at [`hota_alphas`]; all three: [`MotScores`] |
//! | test signal | [`CircularScenario`], [`CircularTarget`] (Paper VII), passing or crossing ([`circular::Geometry`]); its reference tracker and sweep: [`circular::track`], [`circular::Sweep`], [`circular::Cell`], [`circular::RunScore`] |
//! | files | [`ScenarioFile`] (the Vo–Ma JSON layout); MOTChallenge text: [`MotRow`], [`read_mot`], [`write_mot`], [`write_mot_truth`], [`by_frame`], [`truth_boxes`] |
//! | a detector's boxes | [`track_boxes`] with an [`ImageModel`] (pixels) and an [`Anchor`] → [`ImageTrack`]s |
//!
//! Notation: `S` is the state size, `M` the measurement size; `F`, `Q`, `H`, `R` as in the
//! Kalman literature. The state order of [`ConstantVelocity`] is `$[x, \dot x, y, \dot y, z, \dot z]$`.
//!
//! # Where we depart from Vo & Ma
//! - Birth terms are added for the current scan and not predicted (Stone Soup's and Vo's
//!   toolbox's convention); undetected birth terms are dropped unless
//!   [`GmPhdParams::keep_undetected_births`].
//! - Covariances are updated in Joseph form and symmetrised, so they stay positive definite.
//! - Target spawning is not modelled (births cover new targets, static or from measurements).
//! - Gating (optional) uses a sorted first-coordinate pre-gate before the Mahalanobis test.
//! - A nonlinear [`imss_core::MeasurementModel`] is linearised at each component (extended
//!   update); a state-dependent `$p_D$` is evaluated at each component's mean.
//!
//! # References
//! - B.-N. Vo, W.-K. Ma, "The Gaussian Mixture Probability Hypothesis Density Filter", IEEE
//!   Trans. Signal Processing 54(11), 2006.
//! - D. Clark, K. Panta, B.-N. Vo, "The GM-PHD filter multiple target tracker", FUSION 2006.
//! - D. Schuhmacher, B.-T. Vo, B.-N. Vo, "A consistent metric for performance evaluation of
//!   multi-object filters", IEEE TSP 56(8), 2008 (OSPA).
//! - A. S. Rahmathullah, Á. F. García-Fernández, L. Svensson, "Generalized optimal
//!   sub-pattern assignment metric", FUSION 2017 (GOSPA).
//! - M. Beard, B.-T. Vo, B.-N. Vo, "OSPA⁽²⁾: using the OSPA metric to evaluate multi-target
//!   tracking performance", ICCAIS 2017.
//! - Y. Bar-Shalom, X. R. Li, T. Kirubarajan, *Estimation with Applications to Tracking and
//!   Navigation*, Wiley 2001, §5.4 (NEES, NIS and their χ² bands).
//! - J. Chen, thesis (BTH 2011), Paper VII: GM-PHD with a stereo camera and the circular test.
#![deny(missing_docs)]
#![forbid(unsafe_code)]

pub use crate::{
    birth::{MeasurementBirth, StateOf},
    circular::{CircularRun, CircularScenario, CircularTarget},
    component::{Component, Estimate, Label},
    consider::Bias,
    error::{Error, Result},
    filter::{FilterState, GmPhd, UpdateReport},
    image::{Anchor, ImageModel, ImageTrack, track_boxes},
    metrics::MotScores,
    metrics::assignment::assign,
    metrics::clear::{ClearMot, Convention, clear_mot},
    metrics::consistency::{Consistency, chi2_band, chi2_quantile, nees},
    metrics::hota::{Hota, hota, hota_alphas},
    metrics::identity::{Identity, identity},
    metrics::ospa::{Gospa, MAX_CUTOFF_POWER, Ospa, gospa, ospa},
    metrics::sequence::{BoundingBox, Measure, MotSequence, TrackBox},
    metrics::tracks::{LabelStats, TrackPoint, label_statistics, ospa2},
    motchallenge::{MotRow, by_frame, read_mot, truth_boxes, write_mot, write_mot_truth},
    motion::{ConstantVelocity, LinearMotion, ProcessNoise},
    params::{Deletion, GmPhdConfig, GmPhdParams},
    scenario::{ScenarioFile, TrackOutput},
    sensor::{Clutter, DetectionProbability, ScalarFn, Sensor},
};
pub use imss_core::{self, nalgebra};

mod birth;
pub mod circular;
mod component;
mod consider;
mod error;
mod filter;
mod image;
mod metrics;
mod motchallenge;
mod motion;
mod params;
pub mod scenario;
mod sensor;

/// The README's example, compiled and run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
