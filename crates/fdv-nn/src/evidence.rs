//! Bayesian regularisation (MacKay 1992; Foresee & Hagan 1997; MATLAB's `trainbr`): the
//! weight decay and the noise level re-estimated from the data during Levenberg–Marquardt
//! training, so that a small noisy set gets a strong prior without hand tuning.
//!
//! With `$E_D = \tfrac12 \sum_i (f(x_i) - y_i)^2$` and `$E_W = \tfrac12 \lVert\theta\rVert^2$`
//! (every parameter, biases included, as `trainbr` does), training minimises
//! `$M(\theta) = \beta E_D + \alpha E_W$`: a Gaussian prior of precision `$\alpha$` on the
//! parameters and Gaussian noise of precision `$\beta$` on the (standardised) targets. Before
//! each step of one Levenberg–Marquardt run on `$M$` the hyper-parameters move to the
//! evidence's fixed point at the current parameters (Foresee & Hagan 1997; `trainbr` does the
//! same each epoch),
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
//! # Cost and stopping
//! Each step forms `$J^\top J$` and `$J^\top e$` block by block of samples (the lower half by
//! faer's triangular product, the blocks shared among threads for large sets: the whole
//! Jacobian is never held), `$\gamma$` from a Cholesky factor of `$A$` (`$\operatorname{tr}
//! A^{-1} = \lVert L^{-1}\rVert_F^2$`), and the step from a second one; the eigenvalues, for
//! the evidence, only once at the end. The damping carries on from step to step. Training stops
//! when `$\alpha$` and `$\beta$` change by less than 1 % (well inside the evidence's own
//! width in `$\ln\alpha$`, `$\sqrt{2/\gamma}$`) and a step lowers `$M$`, the negative log
//! posterior, by less than 0.01 nats. Measured (criterion, `cargo bench -p fdv-nn --bench
//! quality -- Bayesian`, this project's 2-core machine): 500 items × 10 factors with 8 units in
//! 20 ms (40 steps); 5000 × 20 with 32 units (705 weights) in 1.1 s (26 steps). Before, with
//! Levenberg–Marquardt restarted every 5 steps on the residuals and the decay's rows and the
//! eigenvalues at each re-estimate: 128 ms (165 steps) and 35 s (200, the limit).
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
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::mlp::Architecture;

/// The relative change of `$\alpha$` and `$\beta$` below which they have settled: 1 %, a
/// sixteenth of the evidence's own width in `$\ln\alpha$`, `$\sqrt{2/\gamma}$`, at
/// `$\gamma = 80$`.
const SETTLED: f64 = 1e-2;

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

/// The curvature of the mode at `theta` under `$\alpha, \beta$`; `gram` is `$J^\top J$` at
/// `theta` when the caller has it (training's last), else it is formed here.
fn curvature(
    arch: &Architecture,
    theta: &DVector<f64>,
    (x, y): (&DMatrix<f64>, &DVector<f64>),
    (alpha, beta): (f64, f64),
    gram: Option<DMatrix<f64>>,
) -> Option<Curvature> {
    let e_d = 0.5 * (arch.forward(theta, x) - y).norm_squared();
    let e_w = 0.5 * theta.norm_squared();
    let gram = gram.unwrap_or_else(|| normal_equations(arch, theta, (x, y)).1);
    // Through the eigenvalues λ of JᵀJ (MacKay's form): A's are βλ + α, well defined however
    // small α is against β‖JᵀJ‖, where a Cholesky factor of A would lose it to rounding.
    let lambda = scaled_eigenvalues(&gram, beta);
    let log_det = lambda.iter().map(|l| (l + alpha).ln()).sum::<f64>();
    let gamma = lambda.iter().map(|l| l / (l + alpha)).sum::<f64>();
    (e_d.is_finite() && e_w.is_finite() && log_det.is_finite()).then_some(Curvature { gamma, log_det, e_d, e_w })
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

/// The effective number of parameters `$\gamma = W - \alpha \operatorname{tr} A^{-1}$`,
/// `$A = \beta J^\top J + \alpha I$`, during training: by a Cholesky factor of `$A$` (a third
/// of the eigenvalues' work; the trained model's evidence takes the eigenvalues), or by the
/// eigenvalues where the factor fails (`$\alpha$` lost to rounding against `$\beta J^\top J$`).
fn effective_parameters(gram: &DMatrix<f64>, alpha: f64, beta: f64) -> f64 {
    let w = gram.nrows();
    let mut a = gram * beta;
    for i in 0..w {
        a[(i, i)] += alpha;
    }
    if let Some(t) = imss_lm::normal::trace_of_inverse(&a) {
        return (w as f64 - alpha * t).max(0.0);
    }
    scaled_eigenvalues(gram, beta).into_iter().map(|l| l / (l + alpha)).sum()
}

/// The eigenvalues `$\beta\lambda$` of `$\beta J^\top J$` (rounding's negative ones at zero).
fn scaled_eigenvalues(gram: &DMatrix<f64>, beta: f64) -> Vec<f64> {
    imss_lm::normal::symmetric_eigenvalues(gram, imss_lm::normal::Backend::for_eigen(gram.nrows()))
        .into_iter()
        .map(|l| l.max(0.0) * beta)
        .collect()
}

/// The residuals `$e = f(x) - y$`, `$J^\top J$` and `$J^\top e$` of the network at `theta`,
/// the Jacobian formed block by block of samples ([`imss_lm::normal::normal_equations_by_blocks`]).
fn normal_equations(
    arch: &Architecture,
    theta: &DVector<f64>,
    (x, y): (&DMatrix<f64>, &DVector<f64>),
) -> (DVector<f64>, DMatrix<f64>, DVector<f64>) {
    let (gram, jte, e) = imss_lm::normal::normal_equations_by_blocks(y.len(), theta.len(), |start, jb, eb| {
        let rows = jb.nrows();
        let f = arch.jacobian_into(theta, &x.rows(start, rows).into_owned(), jb);
        eb.copy_from(&(f - y.rows(start, rows)));
    });
    (e, gram, jte)
}

/// The reduction of `$M$` (in nats: `$M$` is the negative log posterior density up to a
/// constant) in one accepted step below which Levenberg–Marquardt has converged; with the
/// hyper-parameters settled, training stops.
const CONVERGED: f64 = 0.01;

/// Trains `arch` from `theta0` on standardised `(x, y)` by Levenberg–Marquardt with
/// Bayesian regularisation, at most `max_iterations` steps in all.
///
/// One run of Levenberg–Marquardt on `$M(\theta) = \beta E_D + \alpha E_W$` whose damping
/// carries on from step to step; before each step `$\alpha, \beta$` move to their fixed
/// point at the current `$\theta$` (Foresee & Hagan 1997; `trainbr` does the same each
/// epoch). Training stops when they have settled and a step no longer lowers `$M$`, at the
/// range's edge, or after `max_iterations` steps.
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
    let undefined = || Error::Undefined {
        quantity: "Bayesian regularisation",
        reason: "the network's outputs or curvature are not finite".into(),
    };
    // trainbr's start: β = 1 on standardised targets, a weak prior.
    let (mut alpha, mut beta) = (0.01, 1.0);
    let (mut theta, mut steps, mut updates) = (theta0, 0, 0);
    let (mut e, mut gram, mut jte) = normal_equations(arch, &theta, (x, y));
    // The damping scale: the running maximum of diag(JᵀJ), floored (MINPACK's rule, as
    // imss-lm's default).
    let mut scale = DVector::zeros(w);
    let rescale = |scale: &mut DVector<f64>, gram: &DMatrix<f64>| {
        for i in 0..w {
            scale[i] = f64::max(scale[i], gram[(i, i)]);
        }
        let top = scale.amax();
        scale.iter_mut().for_each(|v| *v = v.max(imss_lm::SCALE_FLOOR * top).max(1e-12));
    };
    rescale(&mut scale, &gram);
    let (mut lambda, mut nu) = (1e-3, 2.0);
    let mut converged = false;
    loop {
        let (e_d, e_w) = (0.5 * e.norm_squared(), 0.5 * theta.norm_squared());
        if !(e_d.is_finite() && e_w.is_finite()) {
            return Err(undefined());
        }
        // Every step is preceded by the re-estimate, except a first one from θ = 0, where the
        // prior's fixed point is undefined: it is taken under the start's α, β.
        if steps > 0 || e_w > 0.0 {
            let gamma = effective_parameters(&gram, alpha, beta);
            if !gamma.is_finite() {
                return Err(undefined());
            }
            if gamma >= n as f64 - 1e-9 {
                // As many effective parameters as samples: the noise is not determined.
                break;
            }
            let (lo, hi) = HYPER_RANGE;
            let a = (gamma / (2.0 * e_w)).clamp(lo, hi);
            let b = ((n as f64 - gamma) / (2.0 * e_d.max(f64::MIN_POSITIVE))).clamp(lo, hi);
            let settled = ((a - alpha) / alpha).abs() < SETTLED && ((b - beta) / beta).abs() < SETTLED;
            let edge = [a, b].iter().any(|v| *v == lo || *v == hi);
            (alpha, beta, updates) = (a, b, updates + 1);
            if ((settled || edge) && converged) || steps >= max_iterations {
                // Settled or at the range's edge (a null model or an exact fit) with the mode
                // found, or out of steps.
                break;
            }
        }
        // One step of Levenberg–Marquardt on M at these α, β (Nielsen's damping update).
        let m0 = beta * e_d + alpha * e_w;
        let grad = &jte * beta + &theta * alpha;
        let mut accepted = None;
        while lambda <= 1e16 {
            let mut a = &gram * beta;
            for i in 0..w {
                a[(i, i)] += alpha + lambda * beta * scale[i];
            }
            let Some(delta) = imss_lm::normal::solve_spd(a, &-&grad, imss_lm::normal::Backend::for_solve(w)) else {
                (lambda, nu) = (lambda * nu, nu * 2.0);
                continue;
            };
            let next = &theta + &delta;
            let f = arch.forward(&next, x);
            let m1 = 0.5 * beta * (&f - y).norm_squared() + 0.5 * alpha * next.norm_squared();
            if m1.is_finite() && m1 < m0 {
                let damped: f64 = (0..w).map(|i| lambda * beta * scale[i] * delta[i] * delta[i]).sum();
                let predicted = 0.5 * (damped - delta.dot(&grad));
                let rho = if predicted > 0.0 { (m0 - m1) / predicted } else { 1.0 };
                lambda = (lambda * (1.0f64 / 3.0).max(1.0 - (2.0 * rho - 1.0).powi(3))).max(1e-15);
                nu = 2.0;
                accepted = Some((next, m1));
                break;
            }
            (lambda, nu) = (lambda * nu, nu * 2.0);
        }
        let Some((next, m1)) = accepted else {
            // No step lowers M at these α, β: a minimum to numerical precision.
            if converged {
                break;
            }
            converged = true;
            continue;
        };
        steps += 1;
        converged = m0 - m1 <= CONVERGED;
        theta = next;
        (e, gram, jte) = normal_equations(arch, &theta, (x, y));
        rescale(&mut scale, &gram);
    }
    let c = curvature(arch, &theta, (x, y), (alpha, beta), Some(gram)).ok_or_else(undefined)?;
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
    fn training_stops_at_the_evidences_fixed_point_before_its_limit() {
        let (n, k) = (300, 4);
        let x = DMatrix::from_fn(n, k, |i, j| ((i * (j + 3) + 7 * j) as f64 * 0.613).sin());
        let y =
            DVector::from_fn(n, |i, _| (2.0 * x[(i, 0)]).tanh() + 0.3 * x[(i, 1)] + 0.2 * ((i * 7919) as f64).sin());
        let arch = Architecture { sizes: vec![k, 6, 1], activation: Activation::Tanh };
        let mut rng = <rand_chacha::ChaCha12Rng as rand::SeedableRng>::seed_from_u64(5);
        let (theta, ev) = train(&arch, &x, &y, arch.initialise(&mut rng), 200).expect("trains");
        assert!(ev.updates < 150, "settled in {} re-estimates", ev.updates);
        let e_d = 0.5 * (arch.forward(&theta, &x) - &y).norm_squared();
        let e_w = 0.5 * theta.norm_squared();
        let (a, b) = (ev.gamma / (2.0 * e_w), (n as f64 - ev.gamma) / (2.0 * e_d));
        assert!((a / ev.alpha - 1.0).abs() < 0.02, "α {} against its fixed point {a}", ev.alpha);
        assert!((b / ev.beta - 1.0).abs() < 0.02, "β {} against its fixed point {b}", ev.beta);
        // The noise of deviation 0.2·(1/√2) is found.
        assert!((1.0 / ev.beta.sqrt() - 0.2 / 2f64.sqrt()).abs() < 0.02, "noise {}", 1.0 / ev.beta.sqrt());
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
