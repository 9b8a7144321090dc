//! A Levenberg–Marquardt solver for nonlinear least squares, generic over the number of
//! unknowns (a fixed `Const<N>` for small problems, `Dyn` for large ones such as network
//! training).
//!
//! Minimises `$C(x) = \tfrac12 \lVert r(x) \rVert^2$` by the damped Gauss–Newton step
//! ```math
//! \big(J^\top J + \lambda\,D\big)\,\delta = -J^\top r,
//! \qquad D_{ii} = \max_{k \le \text{now}} (J_k^\top J_k)_{ii},
//! ```
//! with MINPACK's scaling ([`Damping::RunningMax`], Moré 1978): `$D$` holds the largest squared
//! norm each column of `$J$` has had so far, so that a column that vanishes at the current point
//! (a tag on the plane of readers that all hang at one height, where `$\partial r/\partial z = 0$`)
//! stays damped. Marquardt's own `$D = \mathrm{diag}(J^\top J)$` at the current point
//! ([`Damping::Marquardt`]) leaves such a coordinate undamped: its steps blow up, `$\lambda$`
//! climbs to reject them, and the other coordinates freeze short of the minimum. The step is
//! accepted when the cost falls, and `$\lambda$` is updated by the gain ratio `ρ` of actual to
//! predicted reduction, `$\lambda \leftarrow \lambda
//! \max(\tfrac13, 1 - (2\rho - 1)^3)$`, or `$\lambda \leftarrow \nu\lambda,\ \nu \leftarrow 2\nu$` on
//! failure (Madsen, Nielsen & Tingleff 2004; Nocedal & Wright §10.3).
//!
//! With bounds `$[l, u]$` ([`LevenbergMarquardt::minimize_in`]) each trial point is projected
//! onto the box, and a coordinate at a bound whose gradient points out of it is held there for
//! the step (an active-set projected LM); convergence is judged on the projected gradient.
//! [`LevenbergMarquardt::minimize_observed`] shows each accepted iterate to an observer, which
//! may stop the run (early stopping on a validation set) without resetting the damping.
//!
//! | concept | items |
//! | --- | --- |
//! | the problem | [`LeastSquaresProblem`], [`Bounds`], [`numeric_jacobian`] |
//! | the solver | [`LevenbergMarquardt`], [`Damping`], [`SCALE_FLOOR`] |
//! | a run | [`Minimization`], [`Termination`], [`Iterate`], [`Control`] |
//! | the normal equations | [`normal`]: [`normal::gram`], [`normal::gradient`], [`normal::solve_spd`], [`normal::symmetric_eigenvalues`], [`normal::Backend`] (nalgebra below [`normal::FAER_FROM`], [`normal::FAER_SOLVE_FROM`] and [`normal::FAER_EIGEN_FROM`] unknowns, faer from there) |
//!
//! # Example
//! Rosenbrock's function as least squares, `$r = (10(y - x^2),\ 1 - x)$`:
//! ```
//! use imss_lm::{LeastSquaresProblem, LevenbergMarquardt};
//! use imss_lm::nalgebra::{DVector, Dyn, OMatrix};
//!
//! struct Rosenbrock;
//! impl LeastSquaresProblem<Dyn> for Rosenbrock {
//!     fn residual_count(&self) -> usize {
//!         2
//!     }
//!     fn residuals(&self, x: &DVector<f64>, r: &mut DVector<f64>) {
//!         r[0] = 10.0 * (x[1] - x[0] * x[0]);
//!         r[1] = 1.0 - x[0];
//!     }
//!     fn jacobian(&self, x: &DVector<f64>, j: &mut OMatrix<f64, Dyn, Dyn>) {
//!         j[(0, 0)] = -20.0 * x[0];
//!         j[(0, 1)] = 10.0;
//!         j[(1, 0)] = -1.0;
//!         j[(1, 1)] = 0.0;
//!     }
//! }
//!
//! let run = LevenbergMarquardt::default().minimize(&Rosenbrock, DVector::from_vec(vec![-1.2, 1.0]));
//! assert!(run.termination.converged());
//! assert!((run.x[0] - 1.0).abs() < 1e-6 && (run.x[1] - 1.0).abs() < 1e-6);
//! ```
//!
//! # Where we depart from MINPACK
//! The scale has a floor ([`SCALE_FLOOR`]) of the largest coordinate's, where MINPACK sets an
//! exactly zero column's scale to one; the damping update is Nielsen's smooth rule rather than
//! MINPACK's trust-region radius; bounds are ours (MINPACK has none). On recorded RFID
//! readings the solver ends at a cost no higher than SciPy's `least_squares(method="lm")` run
//! to a tolerance of 1e-15 on every tag (`cargo xtask validate`, claims
//! `rfid.localisation3d.scipy_cost_*`).
//!
//! # References
//! - J. J. Moré, "The Levenberg–Marquardt algorithm: implementation and theory", Numerical
//!   Analysis, LNM 630, Springer, 1978.
//! - K. Madsen, H. B. Nielsen, O. Tingleff, *Methods for Non-Linear Least Squares Problems*,
//!   2nd ed., DTU, 2004.
//! - J. Nocedal, S. Wright, *Numerical Optimization*, 2nd ed., §10.3.
#![deny(missing_docs)]
#![forbid(unsafe_code)]

pub mod normal;

pub use crate::solver::{
    Bounds, Control, Damping, Iterate, LeastSquaresProblem, LevenbergMarquardt, Minimization, SCALE_FLOOR, Termination,
    numeric_jacobian,
};
pub use imss_core::{self, nalgebra};

mod solver;
