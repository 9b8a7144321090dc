//! The solver: its settings, the damping scale, the iteration and why it stops.
#![allow(non_snake_case)]

use imss_core::check;
use imss_core::nalgebra::allocator::Allocator;
use imss_core::nalgebra::{DVector, DefaultAllocator, Dim, Dyn, OMatrix, OVector};

use imss_core::Result;

use crate::normal::{Backend, gradient, gram, solve_spd};

/// A least-squares problem: residuals `r(x)` and their Jacobian `$J = \partial r/\partial x$`.
pub trait LeastSquaresProblem<D: Dim>
where
    DefaultAllocator: Allocator<D> + Allocator<Dyn, D>,
{
    /// The number of residuals `m`.
    fn residual_count(&self) -> usize;
    /// Writes `r(x)` (length `m`) into `r`.
    fn residuals(&self, x: &OVector<f64, D>, r: &mut DVector<f64>);
    /// Writes `J(x)` (`m × n`) into `j`.
    fn jacobian(&self, x: &OVector<f64, D>, j: &mut OMatrix<f64, Dyn, D>);
}

/// A box `[lo, hi]` for [`LevenbergMarquardt::minimize_in`].
pub type Bounds<'a, D> = (&'a OVector<f64, D>, &'a OVector<f64, D>);

/// Why the solver stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[non_exhaustive]
pub enum Termination {
    /// The gradient `$\lVert J^\top r\rVert_\infty$` fell below `gtol`.
    Gradient,
    /// The step fell below `xtol` relative to `x`.
    Step,
    /// The relative cost reduction fell below `ftol`.
    Cost,
    /// `max_iterations` was reached first.
    IterationLimit,
    /// No step reduced the cost even with the largest damping: a (local) minimum to
    /// numerical precision, or a degenerate problem.
    Stalled,
    /// The residuals at the start were not finite.
    NonFinite,
    /// The observer of [`LevenbergMarquardt::minimize_observed`] asked to stop.
    Stopped,
}

impl Termination {
    /// Whether this is one of the convergence criteria.
    pub fn converged(&self) -> bool {
        matches!(self, Self::Gradient | Self::Step | Self::Cost)
    }
}

/// The outcome of a minimisation.
#[derive(Debug, Clone, PartialEq)]
pub struct Minimization<D: Dim>
where
    DefaultAllocator: Allocator<D> + Allocator<D, D>,
{
    /// The solution.
    pub x: OVector<f64, D>,
    /// `$C(x) = \tfrac12 \lVert r \rVert^2$` at the solution.
    pub cost: f64,
    /// Accepted iterations.
    pub iterations: usize,
    /// Residual evaluations.
    pub evaluations: usize,
    /// Why it stopped.
    pub termination: Termination,
    /// `$J^\top J$` at the solution (for the covariance `$\sigma^2 (J^\top J)^{-1}$`).
    pub jtj: OMatrix<f64, D, D>,
}

/// What [`LevenbergMarquardt::minimize_observed`] shows its observer after an accepted
/// iteration.
#[derive(Debug, Clone, Copy)]
pub struct Iterate<'a, D: Dim>
where
    DefaultAllocator: Allocator<D>,
{
    /// Accepted iterations so far (1 after the first).
    pub iteration: usize,
    /// The new point.
    pub x: &'a OVector<f64, D>,
    /// `$C(x)$` there.
    pub cost: f64,
    /// The damping `$\lambda$` for the next step.
    pub lambda: f64,
}

/// An observer's answer: go on, or stop with the current point.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Control {
    /// Take the next step.
    Continue,
    /// Stop here ([`Termination::Stopped`]).
    Stop,
}

/// Solver settings (MINPACK-like defaults).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LevenbergMarquardt {
    max_iterations: usize,
    ftol: f64,
    xtol: f64,
    gtol: f64,
    lambda0: f64,
    damping: Damping,
}

/// The diagonal scaling `$D$` of the damping term `$\lambda D$`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum Damping {
    /// The largest `$(J^\top J)_{ii}$` seen so far (MINPACK's `lmder`, Moré 1978), and at
    /// least [`SCALE_FLOOR`] of the largest coordinate's: a column of `$J$` that vanishes stays
    /// damped. The default.
    #[default]
    RunningMax,
    /// `$(J^\top J)_{ii}$` at the current point (Marquardt 1963).
    Marquardt,
}

impl Default for LevenbergMarquardt {
    fn default() -> Self {
        Self { max_iterations: 200, ftol: 1e-10, xtol: 1e-10, gtol: 1e-10, lambda0: 1e-3, damping: Damping::RunningMax }
    }
}

impl LevenbergMarquardt {
    /// The most iterations.
    ///
    /// # Errors
    /// Zero iterations.
    pub fn with_max_iterations(self, n: usize) -> Result<Self> {
        check::positive("max_iterations", n as f64)?;
        Ok(Self { max_iterations: n, ..self })
    }

    /// Tolerances on the relative cost reduction, the relative step and the gradient.
    ///
    /// # Errors
    /// A negative or non-finite tolerance.
    pub fn with_tolerances(self, ftol: f64, xtol: f64, gtol: f64) -> Result<Self> {
        check::non_negative("ftol", ftol)?;
        check::non_negative("xtol", xtol)?;
        check::non_negative("gtol", gtol)?;
        Ok(Self { ftol, xtol, gtol, ..self })
    }

    /// The initial damping `$\lambda_0$`.
    ///
    /// # Errors
    /// A non-positive or non-finite value.
    pub fn with_initial_damping(self, lambda0: f64) -> Result<Self> {
        check::positive("lambda0", lambda0)?;
        Ok(Self { lambda0, ..self })
    }

    /// The damping scale (default [`Damping::RunningMax`]).
    #[must_use]
    pub fn with_damping(self, damping: Damping) -> Self {
        Self { damping, ..self }
    }

    /// The same solver with each tolerance at least `tol` (a `tol` that is not finite and
    /// positive changes nothing): it stops no later than this one, e.g. to find which of many
    /// starts leads to the lowest minimum before that one is solved to the full tolerances.
    #[must_use]
    pub fn coarsened(self, tol: f64) -> Self {
        if !(tol.is_finite() && tol > 0.0) {
            return self;
        }
        Self { ftol: self.ftol.max(tol), xtol: self.xtol.max(tol), gtol: self.gtol.max(tol), ..self }
    }

    /// Minimises `problem` from `x0`.
    pub fn minimize<D: Dim, P: LeastSquaresProblem<D>>(&self, problem: &P, x0: OVector<f64, D>) -> Minimization<D>
    where
        DefaultAllocator: Allocator<D> + Allocator<Dyn> + Allocator<Dyn, D> + Allocator<D, D> + Allocator<D, Dyn>,
    {
        self.minimize_in(problem, x0, None)
    }

    /// Minimises `problem` from `x0` within the box `[lo, hi]` (each trial point is projected
    /// onto the box; a projected LM method).
    pub fn minimize_in<D: Dim, P: LeastSquaresProblem<D>>(
        &self,
        problem: &P,
        x0: OVector<f64, D>,
        bounds: Option<Bounds<'_, D>>,
    ) -> Minimization<D>
    where
        DefaultAllocator: Allocator<D> + Allocator<Dyn> + Allocator<Dyn, D> + Allocator<D, D> + Allocator<D, Dyn>,
    {
        self.minimize_observed(problem, x0, bounds, |_| Control::Continue)
    }

    /// [`LevenbergMarquardt::minimize_in`], calling `observe` after every accepted iteration
    /// with the new point; [`Control::Stop`] ends the run there ([`Termination::Stopped`])
    /// with that point. The damping carries on from one iteration to the next, so stopping
    /// to look (at a validation error, say) costs nothing, where restarting the solver every
    /// few iterations would reset `$\lambda$` and the scale `$D$` each time.
    pub fn minimize_observed<D: Dim, P: LeastSquaresProblem<D>>(
        &self,
        problem: &P,
        x0: OVector<f64, D>,
        bounds: Option<Bounds<'_, D>>,
        mut observe: impl FnMut(&Iterate<'_, D>) -> Control,
    ) -> Minimization<D>
    where
        DefaultAllocator: Allocator<D> + Allocator<Dyn> + Allocator<Dyn, D> + Allocator<D, D> + Allocator<D, Dyn>,
    {
        let project = |mut v: OVector<f64, D>| {
            if let Some((lo, hi)) = bounds {
                for i in 0..v.len() {
                    v[i] = v[i].clamp(lo[i], hi[i]);
                }
            }
            v
        };
        let x0 = project(x0);
        let m = problem.residual_count();
        let (n, _) = x0.shape_generic();
        let mut x = x0;
        let mut r = DVector::<f64>::zeros(m);
        let mut r_new = DVector::<f64>::zeros(m);
        let mut J = OMatrix::<f64, Dyn, D>::zeros_generic(Dyn(m), n);
        problem.residuals(&x, &mut r);
        let mut evaluations = 1;
        let mut cost = 0.5 * r.norm_squared();
        if !cost.is_finite() {
            let jtj = OMatrix::<f64, D, D>::zeros_generic(n, n);
            return Minimization { x, cost, iterations: 0, evaluations, termination: Termination::NonFinite, jtj };
        }
        problem.jacobian(&x, &mut J);
        let backend = Backend::for_unknowns(n.value());
        let solver = Backend::for_solve(n.value());
        let mut jtj = gram(&J, backend);
        let mut g = gradient(&J, &r, backend);
        // The damping scale D (see `Damping`).
        let mut scale = OVector::<f64, D>::zeros_generic(n, imss_core::nalgebra::Const::<1>);
        rescale(&mut scale, &jtj, self.damping);
        let mut lambda = self.lambda0;
        let mut nu = 2.0;
        let mut iterations = 0;
        // With bounds, a coordinate at a bound whose gradient points out of the box is held
        // there for the step (an active-set projected LM): the step solves the other
        // coordinates' system, and convergence is judged on the projected gradient.
        let held = |x: &OVector<f64, D>, g: &OVector<f64, D>| -> Vec<bool> {
            (0..g.len())
                .map(|i| bounds.is_some_and(|(lo, hi)| (x[i] <= lo[i] && g[i] > 0.0) || (x[i] >= hi[i] && g[i] < 0.0)))
                .collect()
        };
        let termination = loop {
            let held = held(&x, &g);
            let projected = (0..g.len()).filter(|&i| !held[i]).map(|i| g[i].abs()).fold(0.0, f64::max);
            if projected <= self.gtol {
                break Termination::Gradient;
            }
            if iterations >= self.max_iterations {
                break Termination::IterationLimit;
            }
            // Find a step that lowers the cost, raising the damping as needed (Nielsen's
            // update: λ falls smoothly with the gain ratio ρ, and rises geometrically on failure).
            let mut accepted = None;
            while lambda <= 1e16 {
                let mut A = jtj.clone();
                let mut rhs = -&g;
                for i in 0..A.nrows() {
                    A[(i, i)] += lambda * scale[i].max(1e-12);
                    if held[i] {
                        A.row_mut(i).fill(0.0);
                        A.column_mut(i).fill(0.0);
                        A[(i, i)] = 1.0;
                        rhs[i] = 0.0;
                    }
                }
                let Some(step) = solve_spd(A, &rhs, solver) else {
                    lambda *= nu;
                    nu *= 2.0;
                    continue;
                };
                let x_new = project(&x + &step);
                let delta = &x_new - &x;
                problem.residuals(&x_new, &mut r_new);
                evaluations += 1;
                let c_new = 0.5 * r_new.norm_squared();
                // Predicted reduction ½ δᵀ(λ D δ − g) of the quadratic model.
                let mut scaled = delta.clone();
                for i in 0..scaled.len() {
                    scaled[i] *= lambda * scale[i].max(1e-12);
                }
                let predicted = 0.5 * (delta.dot(&scaled) - delta.dot(&g));
                if c_new.is_finite() && c_new < cost {
                    let rho = if predicted > 0.0 { (cost - c_new) / predicted } else { 1.0 };
                    lambda *= (1.0f64 / 3.0).max(1.0 - (2.0 * rho - 1.0).powi(3));
                    lambda = lambda.max(1e-15);
                    nu = 2.0;
                    accepted = Some((x_new, delta, c_new));
                    break;
                }
                lambda *= nu;
                nu *= 2.0;
            }
            let Some((x_new, delta, c_new)) = accepted else { break Termination::Stalled };
            iterations += 1;
            let small_step = delta.norm() <= self.xtol * (x.norm() + self.xtol);
            let small_gain = cost - c_new <= self.ftol * cost;
            x = x_new;
            std::mem::swap(&mut r, &mut r_new);
            cost = c_new;
            problem.jacobian(&x, &mut J);
            jtj = gram(&J, backend);
            g = gradient(&J, &r, backend);
            rescale(&mut scale, &jtj, self.damping);
            if observe(&Iterate { iteration: iterations, x: &x, cost, lambda }) == Control::Stop {
                break Termination::Stopped;
            }
            if small_step {
                break Termination::Step;
            }
            if small_gain {
                break Termination::Cost;
            }
        };
        Minimization { x, cost, iterations, evaluations, termination, jtj }
    }
}

/// With [`Damping::RunningMax`], no coordinate's scale falls below this share of the largest:
/// a column of `$J$` that is (nearly) zero from the start, which a running maximum alone would
/// leave undamped until it grows, is damped from the first step (MINPACK sets the scale of an
/// exactly zero column to one for the same reason). Measured on tags started 1 cm from the
/// plane of a flat reader layout: a running maximum alone reaches a stationary point in 99.3 %
/// of the solves, with this floor in 99.6 % (Marquardt's rule: 73 %).
pub const SCALE_FLOOR: f64 = 1e-3;

/// The damping scale after a new `$J^\top J$` (see [`Damping`]); from zeros, the first one.
fn rescale<D: Dim>(scale: &mut OVector<f64, D>, jtj: &OMatrix<f64, D, D>, damping: Damping)
where
    DefaultAllocator: Allocator<D> + Allocator<D, D>,
{
    for i in 0..scale.len() {
        scale[i] = match damping {
            Damping::RunningMax => scale[i].max(jtj[(i, i)]),
            Damping::Marquardt => jtj[(i, i)],
        };
    }
    if damping == Damping::RunningMax {
        let top = scale.amax();
        scale.iter_mut().for_each(|v| *v = v.max(SCALE_FLOOR * top));
    }
}

/// Central-difference Jacobian of a problem's residuals, to check an analytic Jacobian.
pub fn numeric_jacobian<D: Dim, P: LeastSquaresProblem<D>>(
    problem: &P,
    x: &OVector<f64, D>,
    h: f64,
) -> OMatrix<f64, Dyn, D>
where
    DefaultAllocator: Allocator<D> + Allocator<Dyn> + Allocator<Dyn, D>,
{
    let m = problem.residual_count();
    let (n, _) = x.shape_generic();
    let mut J = OMatrix::<f64, Dyn, D>::zeros_generic(Dyn(m), n);
    let (mut rp, mut rm) = (DVector::<f64>::zeros(m), DVector::<f64>::zeros(m));
    for k in 0..x.len() {
        let (mut xp, mut xm) = (x.clone(), x.clone());
        xp[k] += h;
        xm[k] -= h;
        problem.residuals(&xp, &mut rp);
        problem.residuals(&xm, &mut rm);
        J.set_column(k, &((&rp - &rm) / (2.0 * h)));
    }
    J
}
