//! Training the network: inputs and target standardised, weights Glorot-initialised from a
//! seed, then either Levenberg–Marquardt on the residuals (the classic choice for small
//! networks; the solver of `imss-lm`) or Adam on mini-batches, regularised by a fixed weight
//! decay `$\alpha$` on the weights (with optional early stopping on a held-out share of the
//! training set) or, the default with Levenberg–Marquardt, by Bayesian regularisation
//! ([`Regularisation::Evidence`], see [`crate::evidence`]).
//!
//! With a fixed decay, Levenberg–Marquardt minimises
//! `$\tfrac12 \sum_i (f(x_i) - y_i)^2 + \tfrac{\alpha}{2} \lVert w \rVert^2$` by appending
//! `$\sqrt{\alpha}\, w$` to the residuals; Adam minimises the same objective divided by the
//! sample count.

use imss_core::nalgebra::{DMatrix, DVector, Dyn, OMatrix};
use imss_core::{Checked, Validate, check};
use imss_lm::{Control, LeastSquaresProblem, LevenbergMarquardt};
use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha12Rng;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::evidence::{self, Evidence};
use crate::mlp::{Activation, Architecture};

/// Column means and standard deviations (a constant column keeps scale 1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Scaler {
    /// Means.
    pub mean: Vec<f64>,
    /// Standard deviations.
    pub scale: Vec<f64>,
}

impl Scaler {
    /// Fits to the columns of `x`.
    pub fn fit(x: &DMatrix<f64>) -> Self {
        let n = x.nrows().max(1) as f64;
        let mean: Vec<f64> = x.column_iter().map(|c| c.sum() / n).collect();
        let scale = x
            .column_iter()
            .zip(&mean)
            .map(|(c, m)| {
                let s = (c.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / n).sqrt();
                if s > 0.0 { s } else { 1.0 }
            })
            .collect();
        Self { mean, scale }
    }

    /// Standardises the columns of `x`.
    pub fn apply(&self, x: &DMatrix<f64>) -> DMatrix<f64> {
        DMatrix::from_fn(x.nrows(), x.ncols(), |i, j| (x[(i, j)] - self.mean[j]) / self.scale[j])
    }
}

/// The optimiser.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Method {
    /// Levenberg–Marquardt, at most `max_iterations` accepted steps.
    LevenbergMarquardt {
        /// Iteration cap.
        max_iterations: usize,
    },
    /// Adam (Kingma & Ba 2015) with `β1 = 0.9`, `β2 = 0.999`.
    Adam {
        /// Step size.
        learning_rate: f64,
        /// Passes over the training set.
        epochs: usize,
        /// Mini-batch size.
        batch: usize,
    },
}

/// How the parameters are held small.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Regularisation {
    /// A fixed weight decay `$\alpha$` on the weights (not the biases), on standardised data.
    Fixed {
        /// `$\alpha$`.
        weight_decay: f64,
    },
    /// Bayesian regularisation (MacKay 1992; Foresee & Hagan 1997): the decay and the noise
    /// level re-estimated from the evidence during Levenberg–Marquardt training, every
    /// parameter under the prior (see [`crate::evidence`]). Levenberg–Marquardt only, without
    /// early stopping (the evidence replaces the held-out set).
    Evidence,
}

impl Regularisation {
    /// The fixed decay, or `None` under Bayesian regularisation.
    pub fn weight_decay(&self) -> Option<f64> {
        match self {
            Self::Fixed { weight_decay } => Some(*weight_decay),
            Self::Evidence => None,
        }
    }
}

/// Early stopping: train on all but `validation` of the training set, keep the parameters with
/// the lowest validation error, stop after `patience` checks without improvement.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EarlyStopping {
    /// Held-out share, in `(0, 0.5]`.
    pub validation: f64,
    /// Checks without improvement before stopping.
    pub patience: usize,
    /// LM iterations or Adam epochs between checks.
    pub every: usize,
}

/// How to train a network (checked by [`TrainingParams::check`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainingParams {
    /// Hidden layer sizes, e.g. `[8]`.
    pub hidden: Vec<usize>,
    /// Hidden activation.
    pub activation: Activation,
    /// The optimiser.
    pub method: Method,
    /// How the parameters are held small.
    pub regularisation: Regularisation,
    /// Early stopping, if any.
    pub early_stopping: Option<EarlyStopping>,
    /// Seed of the initialisation (and of the validation split and the batches).
    pub seed: u64,
}

/// Checked training parameters (from [`TrainingParams::check`]); reads as [`TrainingParams`].
pub type TrainingConfig = Checked<TrainingParams>;

impl Default for TrainingParams {
    /// One hidden layer of 8 tanh units trained by Levenberg–Marquardt for at most 200 steps
    /// with Bayesian regularisation (the decay set by the data, as MATLAB's `trainbr`), seed 0.
    fn default() -> Self {
        Self {
            hidden: vec![8],
            activation: Activation::Tanh,
            method: Method::LevenbergMarquardt { max_iterations: 200 },
            regularisation: Regularisation::Evidence,
            early_stopping: None,
            seed: 0,
        }
    }
}

/// A trained network with its scalers.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Network {
    /// The shape.
    pub architecture: Architecture,
    /// The parameters.
    pub theta: Vec<f64>,
    /// Input standardisation.
    pub inputs: Scaler,
    /// Target mean and scale.
    pub target: (f64, f64),
    /// What Bayesian regularisation settled on (`None` with a fixed decay).
    #[serde(default)]
    pub evidence: Option<Evidence>,
}

impl Network {
    /// Trains a network on the rows of `x` and targets `y`.
    ///
    /// # Errors
    /// Shapes that disagree; fewer than two samples; non-finite values.
    pub fn train(cfg: &TrainingConfig, x: &DMatrix<f64>, y: &DVector<f64>) -> Result<Self> {
        cfg.params().train(x, y)
    }

    /// Predictions for the rows of `x`.
    ///
    /// # Errors
    /// A column count other than the training inputs'; non-finite inputs.
    pub fn predict(&self, x: &DMatrix<f64>) -> Result<DVector<f64>> {
        if x.ncols() != self.architecture.sizes[0] {
            return Err(Error::Shape { field: "inputs", expected: self.architecture.sizes[0], found: x.ncols() });
        }
        check::all_finite("inputs", x.iter())?;
        let z = self.architecture.forward(&DVector::from_column_slice(&self.theta), &self.inputs.apply(x));
        Ok(z.map(|v| self.target.0 + self.target.1 * v))
    }
}

/// Checks a training set.
pub(crate) fn check_set(x: &DMatrix<f64>, y: &DVector<f64>) -> Result<()> {
    if x.nrows() != y.len() {
        return Err(Error::Shape { field: "targets", expected: x.nrows(), found: y.len() });
    }
    if x.nrows() < 2 || x.ncols() == 0 {
        return Err(imss_core::Error::Empty { field: "training set" }.into());
    }
    check::all_finite("features", x.iter())?;
    check::all_finite("targets", y.iter())?;
    Ok(())
}

/// The regularised least-squares problem of one training set: residuals `$f(x_i) - y_i$`
/// and `$\sqrt{\text{decay}}\,\theta_k$` for the parameters in `mask`.
pub(crate) struct Fit<'a> {
    pub(crate) arch: &'a Architecture,
    pub(crate) x: &'a DMatrix<f64>,
    pub(crate) y: &'a DVector<f64>,
    pub(crate) decay: f64,
    pub(crate) mask: Vec<bool>,
}

impl LeastSquaresProblem<Dyn> for Fit<'_> {
    fn residual_count(&self) -> usize {
        self.y.len() + self.mask.len()
    }

    fn residuals(&self, theta: &DVector<f64>, r: &mut DVector<f64>) {
        let f = self.arch.forward(theta, self.x);
        let n = self.y.len();
        for i in 0..n {
            r[i] = f[i] - self.y[i];
        }
        let s = self.decay.sqrt();
        for (k, &w) in self.mask.iter().enumerate() {
            r[n + k] = if w { s * theta[k] } else { 0.0 };
        }
    }

    fn jacobian(&self, theta: &DVector<f64>, j: &mut OMatrix<f64, Dyn, Dyn>) {
        let (_, jac) = self.arch.jacobian(theta, self.x);
        let n = self.y.len();
        j.fill(0.0);
        j.rows_mut(0, n).copy_from(&jac);
        let s = self.decay.sqrt();
        for (k, &w) in self.mask.iter().enumerate() {
            if w {
                j[(n + k, k)] = s;
            }
        }
    }
}

fn rms(a: &DVector<f64>, b: &DVector<f64>) -> f64 {
    ((a - b).norm_squared() / a.len().max(1) as f64).sqrt()
}

impl Validate for TrainingParams {
    type Error = Error;
    fn validate(&self) -> Result<()> {
        if self.hidden.contains(&0) {
            return Err(Error::Undefined { quantity: "network", reason: "a hidden layer of zero units".into() });
        }
        if let Regularisation::Fixed { weight_decay } = self.regularisation {
            check::non_negative("weight_decay", weight_decay)?;
        } else if !matches!(self.method, Method::LevenbergMarquardt { .. }) {
            return Err(Error::Undefined {
                quantity: "Bayesian regularisation",
                reason: "it needs Levenberg–Marquardt's Gauss–Newton curvature: use a fixed weight decay with Adam"
                    .into(),
            });
        } else if self.early_stopping.is_some() {
            return Err(Error::Undefined {
                quantity: "Bayesian regularisation",
                reason: "the evidence replaces early stopping's held-out set: set early_stopping to None".into(),
            });
        }
        match self.method {
            Method::LevenbergMarquardt { max_iterations } => check::positive("max_iterations", max_iterations as f64)?,
            Method::Adam { learning_rate, epochs, batch } => {
                check::positive("learning_rate", learning_rate)?;
                check::positive("epochs", epochs as f64)?;
                check::positive("batch", batch as f64)?
            }
        };
        if let Some(e) = self.early_stopping {
            check::in_range("validation", e.validation, 1e-9, 0.5)?;
            check::positive("every", e.every as f64)?;
        }
        Ok(())
    }
}

impl TrainingParams {
    /// Checks the parameters.
    ///
    /// # Errors
    /// A zero-width layer, a negative decay, invalid optimiser or early-stopping settings;
    /// Bayesian regularisation with Adam or with early stopping.
    pub fn check(self) -> Result<TrainingConfig> {
        Checked::new(self)
    }

    /// Checks the parameters and trains on the rows of `x` and targets `y`
    /// ([`Network::train`] for checked parameters).
    ///
    /// # Errors
    /// Invalid parameters; what [`Network::train`] rejects.
    pub fn fit(&self, x: &DMatrix<f64>, y: &DVector<f64>) -> Result<Network> {
        self.validate()?;
        self.train(x, y)
    }

    /// Trains with parameters already checked.
    pub(crate) fn train(&self, x: &DMatrix<f64>, y: &DVector<f64>) -> Result<Network> {
        check_set(x, y)?;
        let inputs = Scaler::fit(x);
        let ymean = y.mean();
        let ystd = (y.map(|v| (v - ymean) * (v - ymean)).sum() / y.len() as f64).sqrt();
        let ystd = if ystd > 0.0 { ystd } else { 1.0 };
        let xs = inputs.apply(x);
        let ys = y.map(|v| (v - ymean) / ystd);
        let mut sizes = vec![x.ncols()];
        sizes.extend(&self.hidden);
        sizes.push(1);
        let arch = Architecture { sizes, activation: self.activation };
        let mut rng = ChaCha12Rng::seed_from_u64(self.seed);
        let theta0 = arch.initialise(&mut rng);
        // The validation split.
        let mut order: Vec<usize> = (0..x.nrows()).collect();
        order.shuffle(&mut rng);
        let held =
            self.early_stopping.map_or(0, |e| ((x.nrows() as f64 * e.validation).round() as usize).min(x.nrows() - 2));
        let (val, train) = order.split_at(held);
        let pick = |idx: &[usize]| (xs.select_rows(idx), DVector::from_iterator(idx.len(), idx.iter().map(|&i| ys[i])));
        let (xt, yt) = pick(train);
        let (xv, yv) = pick(val);
        let decay = self.regularisation.weight_decay();
        let (theta, evidence) = match (self.method, decay) {
            (Method::LevenbergMarquardt { max_iterations }, None) => {
                let (theta, ev) = evidence::train(&arch, &xt, &yt, theta0, max_iterations)?;
                (theta, Some(ev))
            }
            (Method::LevenbergMarquardt { max_iterations }, Some(decay)) => {
                (self.lm(&arch, (&xt, &yt), (&xv, &yv), theta0, max_iterations, decay)?, None)
            }
            (Method::Adam { learning_rate, epochs, batch }, decay) => {
                let settings = (learning_rate, epochs, batch, decay.unwrap_or(0.0));
                (self.adam(&arch, (&xt, &yt), (&xv, &yv), theta0, settings, &mut rng), None)
            }
        };
        Ok(Network { architecture: arch, theta: theta.as_slice().to_vec(), inputs, target: (ymean, ystd), evidence })
    }

    fn lm(
        &self,
        arch: &Architecture,
        (xt, yt): (&DMatrix<f64>, &DVector<f64>),
        (xv, yv): (&DMatrix<f64>, &DVector<f64>),
        theta0: DVector<f64>,
        max_iterations: usize,
        decay: f64,
    ) -> Result<DVector<f64>> {
        let problem = Fit { arch, x: xt, y: yt, decay, mask: arch.weight_mask() };
        let Some(stop) = self.early_stopping.filter(|_| !yv.is_empty()) else {
            let lm = LevenbergMarquardt::default().with_max_iterations(max_iterations)?;
            return Ok(lm.minimize(&problem, theta0).x);
        };
        // One run, watched: every `stop.every` iterations the validation error is checked, the
        // best parameters kept, and the run stopped after `patience` checks without a gain
        // (the damping carries on between checks).
        let lm = LevenbergMarquardt::default().with_max_iterations(max_iterations)?;
        let mut best = theta0.clone();
        let mut best_err = rms(&arch.forward(&best, xv), yv);
        let mut stale = 0;
        let run = lm.minimize_observed(&problem, theta0, None, |it| {
            if !it.iteration.is_multiple_of(stop.every) {
                return Control::Continue;
            }
            let err = rms(&arch.forward(it.x, xv), yv);
            if err < best_err {
                (best, best_err, stale) = (it.x.clone(), err, 0);
            } else {
                stale += 1;
            }
            if stale > stop.patience { Control::Stop } else { Control::Continue }
        });
        // The last point, when the run ended between checks and improves on the best.
        if rms(&arch.forward(&run.x, xv), yv) < best_err {
            best = run.x;
        }
        Ok(best)
    }

    fn adam(
        &self,
        arch: &Architecture,
        (xt, yt): (&DMatrix<f64>, &DVector<f64>),
        (xv, yv): (&DMatrix<f64>, &DVector<f64>),
        mut theta: DVector<f64>,
        (lr, epochs, batch, decay): (f64, usize, usize, f64),
        rng: &mut ChaCha12Rng,
    ) -> DVector<f64> {
        let p = theta.len();
        let mask = arch.weight_mask();
        let (mut m, mut v) = (DVector::zeros(p), DVector::zeros(p));
        let (b1, b2, eps) = (0.9, 0.999, 1e-8);
        let mut t = 0i32;
        let n = xt.nrows();
        let mut best = theta.clone();
        let mut best_err = if yv.is_empty() { f64::INFINITY } else { rms(&arch.forward(&theta, xv), yv) };
        let mut stale = 0;
        let mut order: Vec<usize> = (0..n).collect();
        for epoch in 0..epochs {
            order.shuffle(rng);
            for chunk in order.chunks(batch.min(n)) {
                let xb = xt.select_rows(chunk);
                let residuals = |f: &DVector<f64>| {
                    DVector::from_iterator(chunk.len(), chunk.iter().enumerate().map(|(i, &k)| f[i] - yt[k]))
                };
                let mut g = arch.gradient(&theta, &xb, residuals).1 / chunk.len() as f64;
                for k in 0..p {
                    if mask[k] {
                        g[k] += decay * theta[k] / n as f64;
                    }
                }
                t += 1;
                m = &m * b1 + &g * (1.0 - b1);
                v = &v * b2 + g.component_mul(&g) * (1.0 - b2);
                let (c1, c2) = (1.0 - b1.powi(t), 1.0 - b2.powi(t));
                for k in 0..p {
                    theta[k] -= lr * (m[k] / c1) / ((v[k] / c2).sqrt() + eps);
                }
            }
            if let Some(stop) = self.early_stopping.filter(|_| !yv.is_empty()) {
                if (epoch + 1) % stop.every == 0 {
                    let err = rms(&arch.forward(&theta, xv), yv);
                    if err < best_err {
                        (best, best_err, stale) = (theta.clone(), err, 0);
                    } else {
                        stale += 1;
                        if stale > stop.patience {
                            break;
                        }
                    }
                }
            }
        }
        if self.early_stopping.is_some() && !yv.is_empty() { best } else { theta }
    }
}
