//! The crossover of the normal equations' backends (`imss_lm::normal::FAER_FROM`): `$J^\top J$`
//! of an `m × n` Jacobian with ten residuals per unknown, by nalgebra and by faer; and of the
//! eigenvalues of such a `$J^\top J$` (`FAER_EIGEN_FROM`), which Bayesian regularisation needs.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use imss_lm::nalgebra::DMatrix;
use imss_lm::nalgebra::DVector;
use imss_lm::normal::{Backend, gram, solve_spd, symmetric_eigenvalues};

fn products(c: &mut Criterion) {
    let mut group = c.benchmark_group("gram");
    for n in [4, 8, 12, 16, 24, 32, 64, 128, 256] {
        let j = DMatrix::from_fn(10 * n, n, |i, k| ((i * 31 + k * 7) as f64 * 0.37).sin());
        for (name, backend) in [("nalgebra", Backend::Nalgebra), ("faer", Backend::Faer)] {
            group.bench_with_input(BenchmarkId::new(name, n), &j, |b, j| b.iter(|| gram(j, backend)));
        }
    }
    group.finish();
}

fn eigenvalues(c: &mut Criterion) {
    let mut group = c.benchmark_group("eigenvalues");
    for n in [4, 8, 16, 32, 64, 128, 256, 705] {
        let j = DMatrix::from_fn(10 * n, n, |i, k| ((i * 31 + k * 7) as f64 * 0.37).sin());
        let g = gram(&j, Backend::Faer);
        for (name, backend) in [("nalgebra", Backend::Nalgebra), ("faer", Backend::Faer)] {
            if n > 256 && backend == Backend::Nalgebra {
                // Seconds per call: the table's last row is faer's alone.
                continue;
            }
            group.bench_with_input(BenchmarkId::new(name, n), &g, |b, g| b.iter(|| symmetric_eigenvalues(g, backend)));
        }
    }
    group.finish();
}

fn solves(c: &mut Criterion) {
    let mut group = c.benchmark_group("cholesky");
    for n in [4, 8, 16, 32, 64, 128, 256, 705] {
        let j = DMatrix::from_fn(10 * n, n, |i, k| ((i * 31 + k * 7) as f64 * 0.37).sin());
        let a = gram(&j, Backend::Faer) + DMatrix::identity(n, n);
        let b = DVector::from_fn(n, |i, _| i as f64);
        for (name, backend) in [("nalgebra", Backend::Nalgebra), ("faer", Backend::Faer)] {
            group.bench_with_input(BenchmarkId::new(name, n), &a, |bench, a| {
                bench.iter(|| solve_spd(a.clone(), &b, backend))
            });
        }
    }
    group.finish();
}

criterion_group!(benches, products, eigenvalues, solves);
criterion_main!(benches);
