//! Integration tests of `imss-lm`: convergence, limits, non-finite starts, bounds and the
//! observer.

use approx::assert_relative_eq;
use imss_lm::nalgebra::{Const, DVector, Dyn, OMatrix, SVector};
use imss_lm::*;

/// Rosenbrock as least squares: r = (10 (y - x²), 1 - x).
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

#[test]
fn lm_solves_rosenbrock_with_dynamic_size() {
    let m = LevenbergMarquardt::default().minimize(&Rosenbrock, DVector::from_vec(vec![-1.2, 1.0]));
    assert!(m.termination.converged(), "{:?}", m.termination);
    assert_relative_eq!(m.x[0], 1.0, epsilon = 1e-6);
    assert_relative_eq!(m.x[1], 1.0, epsilon = 1e-6);
    let nj = numeric_jacobian(&Rosenbrock, &DVector::from_vec(vec![0.3, -0.7]), 1e-6);
    assert_relative_eq!(nj[(0, 0)], -6.0, epsilon = 1e-6);
    let capped = LevenbergMarquardt::default()
        .with_max_iterations(2)
        .expect("valid")
        .minimize(&Rosenbrock, DVector::from_vec(vec![-1.2, 1.0]));
    assert_eq!(capped.termination, Termination::IterationLimit);
}

#[test]
fn a_coarsened_solver_stops_sooner_and_its_start_polishes_to_the_same_minimum() {
    let fine = LevenbergMarquardt::default();
    let start = DVector::from_vec(vec![-1.2, 1.0]);
    let full = fine.minimize(&Rosenbrock, start.clone());
    let coarse = fine.coarsened(1e-3).minimize(&Rosenbrock, start.clone());
    assert!(coarse.evaluations < full.evaluations, "{} vs {}", coarse.evaluations, full.evaluations);
    assert!((coarse.x[0] - 1.0).abs() > 1e-9, "stopped short of the minimum");
    let polished = fine.minimize(&Rosenbrock, coarse.x.clone());
    assert_relative_eq!(polished.x, full.x, epsilon = 1e-6);
    // Tighter than the solver's own, or not a tolerance: the same solver.
    for tol in [1e-12, 0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert_eq!(fine.coarsened(tol).minimize(&Rosenbrock, start.clone()).evaluations, full.evaluations, "{tol}");
    }
}

#[test]
fn lm_reports_non_finite_starts() {
    struct Nan;
    impl LeastSquaresProblem<Const<1>> for Nan {
        fn residual_count(&self) -> usize {
            1
        }
        fn residuals(&self, _x: &SVector<f64, 1>, r: &mut DVector<f64>) {
            r[0] = f64::NAN;
        }
        fn jacobian(&self, _x: &SVector<f64, 1>, j: &mut OMatrix<f64, Dyn, Const<1>>) {
            j[(0, 0)] = 1.0;
        }
    }
    let m = LevenbergMarquardt::default().minimize(&Nan, SVector::<f64, 1>::new(0.0));
    assert_eq!(m.termination, Termination::NonFinite);
    assert!(LevenbergMarquardt::default().with_tolerances(-1.0, 0.0, 0.0).is_err());
    assert!(LevenbergMarquardt::default().with_max_iterations(0).is_err());
}

#[test]
fn the_observer_sees_every_iterate_and_can_stop_the_run() {
    let x0 = DVector::from_vec(vec![-1.2, 1.0]);
    let full = LevenbergMarquardt::default().minimize(&Rosenbrock, x0.clone());
    let mut seen = Vec::new();
    let watched = LevenbergMarquardt::default().minimize_observed(&Rosenbrock, x0.clone(), None, |it| {
        seen.push((it.iteration, it.cost));
        Control::Continue
    });
    // Watching changes nothing, and every accepted iterate is shown once, in order, each
    // cheaper than the last.
    assert_eq!(watched.x, full.x);
    assert_eq!(seen.len(), full.iterations);
    assert!(seen.windows(2).all(|w| w[1].0 == w[0].0 + 1 && w[1].1 < w[0].1));
    // Stopped after 3 iterations: the third iterate, and the stop reported.
    let stopped = LevenbergMarquardt::default().minimize_observed(&Rosenbrock, x0, None, |it| {
        if it.iteration == 3 { Control::Stop } else { Control::Continue }
    });
    assert_eq!(stopped.termination, Termination::Stopped);
    assert_eq!(stopped.iterations, 3);
    assert_relative_eq!(stopped.cost, seen[2].1);
    assert!(!stopped.termination.converged());
}

#[test]
fn bounds_hold_a_coordinate_at_its_bound() {
    // Rosenbrock's minimum (1, 1) lies outside x ≤ 0.5: the constrained one is on that bound.
    let (lo, hi) = (DVector::from_vec(vec![-5.0, -5.0]), DVector::from_vec(vec![0.5, 5.0]));
    let run =
        LevenbergMarquardt::default().minimize_in(&Rosenbrock, DVector::from_vec(vec![-1.2, 1.0]), Some((&lo, &hi)));
    assert!(run.termination.converged(), "{:?}", run.termination);
    assert_relative_eq!(run.x[0], 0.5, epsilon = 1e-9);
    assert_relative_eq!(run.x[1], 0.25, epsilon = 1e-6);
}
