//! Bayesian regularisation (MacKay 1992; Foresee & Hagan 1997; MATLAB's `trainbr`): the
//! weight decay and the noise level re-estimated from the data during Levenberg–Marquardt
//! training, so that a small noisy set gets a strong prior without hand tuning.
//!
//! With `$E_D = \tfrac12 \sum_i (f(x_i) - y_i)^2$` and `$E_W = \tfrac12 \lVert\theta\rVert^2$`
//! (every parameter, biases included, as `trainbr` does), training minimises
//! `$M(\theta) = \beta E_D + \alpha E_W$`: a Gaussian prior of precision `$\alpha$` on the
//! parameters and Gaussian noise of precision `$\beta$` on the (standardised) targets. After
//! each short run of Levenberg–Marquardt at the decay `$\alpha/\beta$` the hyper-parameters
//! move to the evidence's fixed point,
//! ```math
//! \gamma = W - \alpha \operatorname{tr} A^{-1}, \qquad
//! \alpha \leftarrow \frac{\gamma}{2 E_W}, \qquad
//! \beta \leftarrow \frac{N - \gamma}{2 E_D}, \qquad
//! A = \beta J^\top J + \alpha I ,
//! ```
//! `$\gamma$` the effective number of parameters the data determine, `$W$` the parameter
//! count, `$N$` the sample count and `$J$` the Jacobian of the outputs (the Gauss–Newton
//! Hessian, as `trainbr` uses). The log evidence of the trained model (MacKay 1992, eq. 10.67
//! of Bishop 1995), which ranks networks of different sizes, is
//! ```math
//! \ln p(D) = -M(\theta) - \tfrac12 \ln\lvert A\rvert + \tfrac W2 \ln\alpha + \tfrac N2 \ln\beta
//!   - \tfrac N2 \ln 2\pi + \tfrac12 \ln\tfrac{2}{\gamma} + \tfrac12 \ln\tfrac{2}{N-\gamma} ,
//! ```
//! the last two terms the width of the evidence in `$\ln\alpha$` and `$\ln\beta$`. For a
//! linear model (no hidden layer) the first five terms are the exact log marginal likelihood.
//!
//! # Where we depart from MacKay
//! MacKay adds `$\ln H! + H \ln 2$` for the `$H!\,2^H$` orderings and sign flips of `$H$`
//! hidden units, each a copy of the posterior's mode. That holds when the copies are
//! distinct; the prior that the evidence sets on a small noisy set shrinks units towards each
//! other and towards zero, the copies overlap, and the term (16 for eight units) then counts
//! one mode many times over: on linear data with noise it made an eight-unit network win
//! over the linear model whose evidence was higher by 8 without it. We leave it out, which
//! ranks by the evidence of the one mode found.

use imss_core::nalgebra::{DMatrix, DVector};
use imss_lm::LevenbergMarquardt;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::mlp::Architecture;
use crate::train::Fit;

/// Levenberg–Marquardt steps between two re-estimates of `$\alpha, \beta$`.
const STEPS_PER_UPDATE: usize = 5;

/// The relative change of `$\alpha$` and `$\beta$` below which they have settled.
const SETTLED: f64 = 1e-3;

/// The range `$\alpha$` and `$\beta$` are kept in: at its top end `$\alpha$` holds every
/// parameter at zero (the data hold no signal the model can use: a null model), `$\beta$` an
/// exact fit.
const HYPER_RANGE: (f64, f64) = (1e-10, 1e10);

/// The hyper-parameters Bayesian regularisation settled on, and the model's evidence.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Evidence {
    /// The prior's precision `$\alpha$` on the parameters.
    pub alpha: f64,
    /// The noise precision `$\beta$` on the standardised targets (`$1/\sqrt\beta$` is the
    /// noise's deviation in units of the targets' standard deviation).
    pub beta: f64,
    /// The effective number of parameters `$\gamma$`.
    pub gamma: f64,
    /// The log evidence `$\ln p(D)$` of the trained model.
    pub log_evidence: f64,
    /// How many times `$\alpha, \beta$` were re-estimated.
    pub updates: usize,
}

/// `$\gamma$`, `$\ln\lvert A\rvert$`, `$E_D$` and `$E_W$` at `theta`.
struct Curvature {
    gamma: f64,
    log_det: f64,
    e_d: f64,
    e_w: f64,
}

///
/// `gram` is `$J^\top J$` at `theta` when the caller has it (Levenberg–Marquardt's last
/// `$J^\top J + \text{decay}\, I$` less the decay), else it is formed here.
fn curvature(
    arch: &Architecture,
    theta: &DVector<f64>,
    (x, y): (&DMatrix<f64>, &DVector<f64>),
    (alpha, beta): (f64, f64),
    gram: Option<DMatrix<f64>>,
) -> Option<Curvature> {
    let e_d = 0.5 * (arch.forward(theta, x) - y).norm_squared();
    let e_w = 0.5 * theta.norm_squared();
    let w = theta.len();
    let gram = gram.unwrap_or_else(|| {
        let (_, jac) = arch.jacobian(theta, x);
        imss_lm::normal::gram(&jac, imss_lm::normal::Backend::for_unknowns(w))
    });
    // Through the eigenvalues λ of JᵀJ (MacKay's form): A's are βλ + α, well defined however
    // small α is against β‖JᵀJ‖, where a Cholesky factor of A would lose it to rounding.
    let lambda: Vec<f64> = imss_lm::normal::symmetric_eigenvalues(&gram, imss_lm::normal::Backend::for_eigen(w))
        .into_iter()
        .map(|l| l.max(0.0) * beta)
        .collect();
    let log_det = lambda.iter().map(|l| (l + alpha).ln()).sum::<f64>();
    let gamma = lambda.iter().map(|l| l / (l + alpha)).sum::<f64>();
    (e_d.is_finite() && e_w.is_finite() && log_det.is_finite()).then_some(Curvature { gamma, log_det, e_d, e_w })
}

/// The data's `$J^\top J$` from the regularised problem's `$J^\top J + \text{decay}\, I$`.
fn data_gram(mut jtj: DMatrix<f64>, decay: f64) -> DMatrix<f64> {
    for i in 0..jtj.nrows() {
        jtj[(i, i)] -= decay;
    }
    jtj
}

/// The log evidence of the mode whose curvature is `c` under `$\alpha, \beta$` (see the
/// [module](self)), `n` samples and `w` parameters; with `hyperprior` the terms of the
/// evidence's width in the hyper-parameters are included.
fn log_evidence(c: &Curvature, n: usize, w: usize, alpha: f64, beta: f64, hyperprior: bool) -> f64 {
    let (n, wf) = (n as f64, w as f64);
    let base = -beta * c.e_d - alpha * c.e_w - 0.5 * c.log_det + 0.5 * wf * alpha.ln() + 0.5 * n * beta.ln()
        - 0.5 * n * (2.0 * std::f64::consts::PI).ln();
    if !hyperprior {
        return base;
    }
    base + 0.5 * (2.0 / c.gamma.max(1e-12)).ln() + 0.5 * (2.0 / (n - c.gamma).max(1e-12)).ln()
}

/// Trains `arch` from `theta0` on standardised `(x, y)` by Levenberg–Marquardt with
/// Bayesian regularisation, at most `max_iterations` steps in all.
///
/// # Errors
/// Outputs or a curvature that are not finite.
pub(crate) fn train(
    arch: &Architecture,
    x: &DMatrix<f64>,
    y: &DVector<f64>,
    theta0: DVector<f64>,
    max_iterations: usize,
) -> Result<(DVector<f64>, Evidence)> {
    let (n, w) = (y.len(), theta0.len());
    let mask = vec![true; w];
    // trainbr's start: β = 1 on standardised targets, a weak prior.
    let (mut alpha, mut beta) = (0.01, 1.0);
    let (mut theta, mut used, mut updates) = (theta0, 0, 0);
    let undefined = || Error::Undefined {
        quantity: "Bayesian regularisation",
        reason: "the network's outputs or curvature are not finite".into(),
    };
    loop {
        let steps = STEPS_PER_UPDATE.min(max_iterations - used).max(1);
        let lm = LevenbergMarquardt::default().with_max_iterations(steps)?;
        let run = lm.minimize(&Fit { arch, x, y, decay: alpha / beta, mask: mask.clone() }, theta.clone());
        used += run.iterations.max(1);
        theta = run.x;
        let c = curvature(arch, &theta, (x, y), (alpha, beta), Some(data_gram(run.jtj, alpha / beta)))
            .ok_or_else(undefined)?;
        if c.gamma >= n as f64 - 1e-9 {
            // As many effective parameters as samples: the noise is not determined.
            break;
        }
        let (lo, hi) = HYPER_RANGE;
        let a = (c.gamma / (2.0 * c.e_w)).clamp(lo, hi);
        let b = ((n as f64 - c.gamma) / (2.0 * c.e_d)).clamp(lo, hi);
        let settled = ((a - alpha) / alpha).abs() < SETTLED && ((b - beta) / beta).abs() < SETTLED;
        let edge = [a, b].iter().any(|v| *v == lo || *v == hi);
        (alpha, beta, updates) = (a, b, updates + 1);
        if (settled && run.termination.converged()) || edge || used >= max_iterations {
            // Settled, at the range's edge (a null model or an exact fit), or out of steps.
            break;
        }
    }
    // The mode under the final hyper-parameters.
    let lm = LevenbergMarquardt::default().with_max_iterations(STEPS_PER_UPDATE)?;
    let run = lm.minimize(&Fit { arch, x, y, decay: alpha / beta, mask }, theta);
    theta = run.x;
    let c =
        curvature(arch, &theta, (x, y), (alpha, beta), Some(data_gram(run.jtj, alpha / beta))).ok_or_else(undefined)?;
    let log_evidence = log_evidence(&c, n, w, alpha, beta, true);
    Ok((theta, Evidence { alpha, beta, gamma: c.gamma, log_evidence, updates }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mlp::Activation;

    /// The log marginal likelihood of a linear-Gaussian model straight from its definition:
    /// `$y \sim \mathcal N(0, \beta^{-1} I + \alpha^{-1} \Phi \Phi^\top)$`.
    fn direct(phi: &DMatrix<f64>, y: &DVector<f64>, alpha: f64, beta: f64) -> f64 {
        let n = y.len();
        let c = DMatrix::identity(n, n) / beta + phi * phi.transpose() / alpha;
        let chol = c.cholesky().expect("positive definite");
        let log_det = 2.0 * chol.l().diagonal().iter().map(|d| d.ln()).sum::<f64>();
        -0.5 * (y.dot(&chol.solve(y)) + log_det + n as f64 * (2.0 * std::f64::consts::PI).ln())
    }

    #[test]
    fn a_linear_models_evidence_is_its_marginal_likelihood() {
        let n = 30;
        let x = DMatrix::from_fn(n, 2, |i, j| ((i * (j + 2)) as f64 * 0.61).sin());
        let y = DVector::from_fn(n, |i, _| 0.8 * x[(i, 0)] - 0.3 * x[(i, 1)] + 0.2 * ((i * 37) as f64).cos());
        let arch = Architecture { sizes: vec![2, 1], activation: Activation::Tanh };
        let (theta, ev) = train(&arch, &x, &y, DVector::zeros(3), 200).expect("trains");
        // The model's features: the inputs and the bias's constant column.
        let phi = DMatrix::from_fn(n, 3, |i, j| if j < 2 { x[(i, j)] } else { 1.0 });
        let c = curvature(&arch, &theta, (&x, &y), (ev.alpha, ev.beta), None).expect("curvature");
        let ours = log_evidence(&c, n, 3, ev.alpha, ev.beta, false);
        let want = direct(&phi, &y, ev.alpha, ev.beta);
        assert!((ours - want).abs() < 1e-6, "{ours} vs {want}");
        // At the fixed point the evidence is stationary in α and β.
        for (da, db) in [(1.05, 1.0), (0.95, 1.0), (1.0, 1.05), (1.0, 0.95)] {
            assert!(direct(&phi, &y, ev.alpha * da, ev.beta * db) <= want + 1e-9, "not a maximum at {da}, {db}");
        }
    }

    #[test]
    fn the_noise_precision_recovers_the_noise() {
        // y = x₁ + noise of deviation 0.5: β ≈ 1/0.25 (targets not standardised here).
        let n = 400;
        let x = DMatrix::from_fn(n, 1, |i, _| (i as f64 * 0.377).sin() * 2.0);
        let noise = |i: usize| ((i * 7919 % 1000) as f64 / 1000.0 - 0.5) * 0.5 * 12f64.sqrt();
        let y = DVector::from_fn(n, |i, _| x[(i, 0)] + noise(i));
        let arch = Architecture { sizes: vec![1, 1], activation: Activation::Tanh };
        let (_, ev) = train(&arch, &x, &y, DVector::zeros(2), 200).expect("trains");
        assert!((1.0 / ev.beta.sqrt() - 0.5).abs() < 0.05, "noise deviation {}", 1.0 / ev.beta.sqrt());
        assert!((ev.gamma - 2.0).abs() < 0.05, "both parameters well determined: γ = {}", ev.gamma);
    }
}
