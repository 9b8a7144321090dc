//! The Fuzzily Defined Variable (J. Chen, Paper VIII): a quality index (QI) that merges
//! qualitative factors (panel ratings, linguistic terms) and quantitative factors (image
//! metrics) through a neural network trained on a panel, reported with its uncertainty.
//!
//! Perceived image quality has no traceable calibration: it can only be measured through
//! people. The FDV treats it as a measurand defined by a panel: the factors of an item go into
//! a multilayer perceptron
//! ```math
//! \mathrm{QI}(x) = W_L\,\phi(\cdots \phi(W_1 x + b_1) \cdots) + b_L ,
//! ```
//! trained by Levenberg–Marquardt (or Adam) to the panel's mean scores, by default with
//! Bayesian regularisation: the weight decay `$\alpha$` and the noise precision `$\beta$` at
//! the evidence's fixed point `$\alpha = \gamma / 2E_W$`, `$\beta = (N - \gamma)/2E_D$`
//! ([`evidence`]). The network's size, the linear model among the candidates, is chosen inside
//! the training data ([`ModelSearch`]); the QI is the mean of networks trained on all the
//! training data from several initialisations, and a bootstrap ensemble over sources gives it a
//! standard uncertainty and a 68.3 % interval calibrated on its out-of-bag errors, checked
//! against held-out panel scores ([`Ensemble`]).
//!
//! | concept | items |
//! | --- | --- |
//! | images | [`GrayImage`] (from `imss-core`; files through [`gray::open`], [`gray::save`]), [`procedural::render`], [`Pattern`], [`Distortion`], [`distort`] |
//! | quantitative factors | [`data::quantitative`], [`data::Reference`]; [`metrics`]: [`mse`], [`psnr`], [`uqi`], [`uqi_components`], [`ssim`], [`ssim_with`], [`SsimOptions`], [`sharpness`], [`gradient_energy`], [`noise_sigma`], [`contrast`], [`brightness`] |
//! | qualitative factors | [`Membership`], [`LinguisticVariable`], [`Scale`], [`PanelSummary`] |
//! | network | [`Architecture`], [`Activation`], [`TrainingParams`], [`TrainingConfig`], [`Method`], [`Regularisation`], [`EarlyStopping`], [`Network`], [`Scaler`] |
//! | Bayesian regularisation | [`evidence`]: [`Evidence`] (MacKay's evidence framework, `trainbr`) |
//! | baseline | [`Ridge`], [`LinearModel`] |
//! | validation | [`kfold`], [`group_kfold`], [`cross_validate`], [`CvScores`], [`rmse`], [`pearson`], [`spearman`] |
//! | model selection | [`ModelSearch`], [`Criterion`], [`Selection`], [`Candidate`] |
//! | quality index | [`Ensemble`], [`QualityModel`], [`Prediction`], [`permutation_importance`] |
//! | data | [`Dataset`], [`PanelSpec`] (a generated panel study: [`PanelSpec::large_clean`], [`PanelSpec::small_noisy`]), [`data::generate`], [`Dataset::from_csv`] |
//!
//! # Example
//! ```
//! use fdv_nn::{Distortion, GrayImage, ssim, uqi};
//! use rand::SeedableRng;
//! let x = GrayImage::from_fn(32, 32, |i, j| ((i * 7 + j * 3) % 17) as f64 * 12.0)?;
//! let mut rng = rand_chacha::ChaCha12Rng::seed_from_u64(1);
//! let y = Distortion::Blur(1.0).apply(&x, &mut rng)?;
//! assert_eq!(uqi(&x, &x)?, 1.0);
//! assert!(ssim(&x, &y)? < 1.0);
//! # Ok::<(), fdv_nn::Error>(())
//! ```
//!
//! # Where we depart from the thesis
//! Paper VIII's network size, inputs and data are unknown; ours is reconstructed (one hidden
//! layer of tanh units, LM training, inputs standardised rather than scaled to [−1, 1]) and
//! its data sets are generated: procedural images, graded distortions, factors computed from
//! the images and a simulated panel whose formula is documented in [`data`]. Paper VIII fixes
//! the network; we choose its size (or the linear model) by the evidence, since on a small
//! noisy panel a network loses to a linear model. The uncertainty is a bootstrap-ensemble
//! estimate rather than a full GUM budget.
//!
//! # References
//! - J. Chen et al., "Fuzzily defined variable and a neural network for quality measurement"
//!   (Paper VIII), IEEE Trans. Instrum. Meas., 2009.
//! - Z. Wang, A. C. Bovik, "A universal image quality index", IEEE Signal Process. Lett. 9(3), 2002.
//! - Z. Wang et al., "Image quality assessment: from error visibility to structural
//!   similarity", IEEE Trans. Image Process. 13(4), 2004.
//! - J. Immerkær, "Fast noise variance estimation", CVIU 64(2), 1996.
//! - D. J. C. MacKay, "A practical Bayesian framework for backpropagation networks", Neural
//!   Computation 4(3), 1992.
//! - F. D. Foresee, M. T. Hagan, "Gauss–Newton approximation to Bayesian learning", ICNN 1997.
//! - B. Kim, C. Xu, R. F. Barber, "Predictive inference is free with the jackknife+-after-bootstrap",
//!   NeurIPS 2020.
#![deny(missing_docs)]
#![forbid(unsafe_code)]

pub use crate::{
    cv::{CvScores, cross_validate, group_kfold, kfold},
    data::{Dataset, PanelSpec},
    distort::Distortion,
    error::{Error, Result},
    evidence::Evidence,
    fuzzy::{LinguisticVariable, Membership, PanelSummary, Scale, Term},
    gray::GrayImage,
    linear::{LinearModel, Ridge},
    metrics::{
        SsimOptions, UqiComponents, Window, brightness, contrast, gradient_energy, mse, noise_sigma, psnr, sharpness,
        ssim, ssim_with, uqi, uqi_components, uqi_with,
    },
    mlp::{Activation, Architecture},
    procedural::Pattern,
    qi::{Ensemble, HeldOut, Prediction, QualityModel, permutation_importance},
    select::{Candidate, Criterion, ModelSearch, Selection},
    stats::{pearson, ranks, rmse, spearman},
    train::{EarlyStopping, Method, Network, Regularisation, Scaler, TrainingConfig, TrainingParams},
};
pub use imss_core::{self, nalgebra};

mod cv;
pub mod data;
pub mod distort;
mod error;
pub mod evidence;
mod filter;
mod fuzzy;
pub mod gray;
mod linear;
pub mod metrics;
mod mlp;
pub mod procedural;
mod qi;
mod select;
mod stats;
mod train;

/// The README's example, compiled and run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
