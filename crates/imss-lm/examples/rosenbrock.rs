//! Rosenbrock's valley as least squares, `r = (10 (y − x²), 1 − x)`, solved by
//! Levenberg–Marquardt from the classic start (−1.2, 1), with an observer that prints every
//! accepted step; then the same with a box that holds the optimum out, where the solver
//! stops on the bound.
//!
//! `cargo run -p imss-lm --example rosenbrock`

use imss_lm::nalgebra::{DVector, Dyn, OMatrix};
use imss_lm::{Control, LeastSquaresProblem, LevenbergMarquardt};

struct Rosenbrock;

impl LeastSquaresProblem<Dyn> for Rosenbrock {
    fn residual_count(&self) -> usize {
        2
    }
    fn residuals(&self, x: &DVector<f64>, r: &mut DVector<f64>) {
        r[0] = 10.0 * (x[1] - x[0] * x[0]);
        r[1] = 1.0 - x[0];
    }
    fn jacobian(&self, x: &DVector<f64>, j: &mut OMatrix<f64, Dyn, Dyn>) {
        j[(0, 0)] = -20.0 * x[0];
        j[(0, 1)] = 10.0;
        j[(1, 0)] = -1.0;
        j[(1, 1)] = 0.0;
    }
}

fn main() {
    let solver = LevenbergMarquardt::default();
    let start = DVector::from_vec(vec![-1.2, 1.0]);
    let run = solver.minimize_observed(&Rosenbrock, start.clone(), None, |it| {
        println!(
            "step {:>2}: x = ({:+.5}, {:+.5}), C(x) = {:.3e}, λ = {:.2e}",
            it.iteration, it.x[0], it.x[1], it.cost, it.lambda
        );
        Control::Continue
    });
    println!("{:?} after {} iterations: x = ({:.8}, {:.8})", run.termination, run.iterations, run.x[0], run.x[1]);
    let (lo, hi) = (DVector::from_vec(vec![-2.0, -2.0]), DVector::from_vec(vec![0.5, 2.0]));
    let boxed = solver.minimize_observed(&Rosenbrock, start, Some((&lo, &hi)), |_| Control::Continue);
    println!(
        "in the box x ≤ 0.5: {:?}, x = ({:.6}, {:.6}), C(x) = {:.6}",
        boxed.termination, boxed.x[0], boxed.x[1], boxed.cost
    );
}
