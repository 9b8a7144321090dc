//! The normal equations of a step: the Gram matrix `$J^\top J$` and the gradient
//! `$J^\top r$`, by nalgebra for few unknowns and by faer's blocked SIMD product for many; the
//! step's Cholesky solve of `$(J^\top J + \lambda D)\,\delta = -J^\top r$`; and the
//! eigenvalues of `$J^\top J$` that Bayesian regularisation needs.
//!
//! nalgebra's `tr_mul` forms each entry of `$J^\top J$` as a dot product of two columns, the
//! right shape for the handful of unknowns of a tag's position; for the hundreds of weights of
//! a network over thousands of items faer's cache-blocked kernel is many times faster. The
//! crossover, [`FAER_FROM`] unknowns, is measured by the criterion benchmark
//! `cargo bench -p imss-lm --bench normal` (each row of `$J$` one residual, ten residuals per
//! unknown).

use faer::{Accum, MatMut, MatRef, Par};
use imss_core::nalgebra::allocator::Allocator;
use imss_core::nalgebra::{DMatrix, DVector, DefaultAllocator, Dim, Dyn, OMatrix, OVector};

/// From this many unknowns on, `$J^\top J$` is formed by faer (below, by nalgebra). Measured
/// on this project's CI machine (criterion, `$10n \times n$` Jacobians), nalgebra / faer:
///
/// | unknowns `$n$` | 4 | 8 | 16 | 32 | 64 | 128 | 256 |
/// | --- | --- | --- | --- | --- | --- | --- | --- |
/// | nalgebra | 0.16 µs | 1.0 µs | 7.7 µs | 58 µs | 0.45 ms | 4.1 ms | 38 ms |
/// | faer | 0.24 µs | 0.56 µs | 3.2 µs | 16 µs | 0.14 ms | 0.99 ms | 7.9 ms |
///
/// faer loses at 4 unknowns (a tag's position and its reference power: nalgebra's fixed-size
/// dot products) and wins from 8 on, 1.8× there and 4.8× at 256.
pub const FAER_FROM: usize = 8;

/// Which library forms the products.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Backend {
    /// nalgebra's column dot products.
    Nalgebra,
    /// faer's blocked matrix product, single-threaded.
    Faer,
}

impl Backend {
    /// The faster backend for `unknowns` (see [`FAER_FROM`]).
    pub fn for_unknowns(unknowns: usize) -> Self {
        if unknowns >= FAER_FROM { Self::Faer } else { Self::Nalgebra }
    }

    /// The faster backend for a Cholesky solve of `unknowns` unknowns (see
    /// [`FAER_SOLVE_FROM`]).
    pub fn for_solve(unknowns: usize) -> Self {
        if unknowns >= FAER_SOLVE_FROM { Self::Faer } else { Self::Nalgebra }
    }

    /// The faster backend for the eigenvalues of a symmetric `rows × rows` matrix (see
    /// [`FAER_EIGEN_FROM`]).
    pub fn for_eigen(rows: usize) -> Self {
        if rows >= FAER_EIGEN_FROM { Self::Faer } else { Self::Nalgebra }
    }
}

/// `$J^\top J$` by `backend`.
pub fn gram<D: Dim>(j: &OMatrix<f64, Dyn, D>, backend: Backend) -> OMatrix<f64, D, D>
where
    DefaultAllocator: Allocator<Dyn, D> + Allocator<D, D>,
{
    match backend {
        Backend::Nalgebra => j.tr_mul(j),
        Backend::Faer => {
            let (m, n) = j.shape_generic();
            let mut out = OMatrix::<f64, D, D>::zeros_generic(n, n);
            let jf = MatRef::from_column_major_slice(j.as_slice(), m.value(), n.value());
            let dst = MatMut::from_column_major_slice_mut(out.as_mut_slice(), n.value(), n.value());
            faer::linalg::matmul::matmul(dst, Accum::Replace, jf.transpose(), jf, 1.0, Par::Seq);
            out
        }
    }
}

/// The normal equations `$J^\top J$` and `$J^\top r$` of `m` residuals in `n` unknowns whose
/// Jacobian is formed block by block: `fill(start, j, r)` writes the rows `start..start +
/// j.nrows()` of `$J$` into `j` and of `$r$` into `r`. Each block of at most [`BLOCK_ROWS`]
/// rows is folded into the lower half of `$J^\top J$` by faer's triangular product (half the
/// multiply-adds of [`gram`]; by nalgebra below [`FAER_FROM`] unknowns) while it is in cache,
/// so the whole `$J$` of a large set is never held. Tasks of [`TASK_ROWS`] rows are shared
/// among the threads of rayon's pool when the product is large enough (at least
/// [`PARALLEL_FROM`] multiply-adds) and summed in order, so the result does not depend on the
/// number of threads. Returns `$J^\top J$` (mirrored), `$J^\top r$` and `$r$`.
pub fn normal_equations_by_blocks(
    m: usize,
    n: usize,
    fill: impl Fn(usize, &mut DMatrix<f64>, &mut DVector<f64>) + Sync,
) -> (DMatrix<f64>, DVector<f64>, DVector<f64>) {
    use faer::linalg::matmul::triangular::{BlockStructure, matmul};
    // One task's rows: its share of JᵀJ and Jᵀr, and its residuals.
    let task = |rows: std::ops::Range<usize>| {
        let (mut jtj, mut jtr) = (DMatrix::zeros(n, n), DVector::zeros(n));
        let mut r = DVector::zeros(rows.len());
        let mut at = rows.start;
        let (mut jb, mut rb) = (DMatrix::zeros(0, n), DVector::zeros(0));
        while at < rows.end {
            let len = BLOCK_ROWS.min(rows.end - at);
            if jb.nrows() != len {
                (jb, rb) = (DMatrix::zeros(len, n), DVector::zeros(len));
            }
            fill(at, &mut jb, &mut rb);
            r.rows_mut(at - rows.start, len).copy_from(&rb);
            at += len;
            if n < FAER_FROM {
                // nalgebra's dot products for a handful of unknowns (see `FAER_FROM`).
                jtj += jb.tr_mul(&jb);
                jtr += jb.tr_mul(&rb);
                continue;
            }
            let jf = MatRef::from_column_major_slice(jb.as_slice(), len, n);
            let rf = MatRef::from_column_major_slice(rb.as_slice(), len, 1);
            let rect = BlockStructure::Rectangular;
            let dst = MatMut::from_column_major_slice_mut(jtj.as_mut_slice(), n, n);
            matmul(dst, BlockStructure::TriangularLower, Accum::Add, jf.transpose(), rect, jf, rect, 1.0, Par::Seq);
            let dst = MatMut::from_column_major_slice_mut(jtr.as_mut_slice(), n, 1);
            faer::linalg::matmul::matmul(dst, Accum::Add, jf.transpose(), rf, 1.0, Par::Seq);
        }
        (jtj, jtr, r)
    };
    // Tasks of a fixed number of rows, summed in order: the result does not depend on the
    // number of threads.
    let ranges: Vec<_> =
        (0..m.div_ceil(TASK_ROWS).max(1)).map(|t| t * TASK_ROWS..((t + 1) * TASK_ROWS).min(m)).collect();
    let parts: Vec<_> = if (m * n * n) as f64 / 2.0 >= PARALLEL_FROM {
        use rayon::prelude::*;
        ranges.into_par_iter().map(task).collect()
    } else {
        ranges.into_iter().map(task).collect()
    };
    let (mut jtj, mut jtr, mut r) = (DMatrix::zeros(n, n), DVector::zeros(n), DVector::zeros(m));
    let mut at = 0;
    for (a, b, part) in parts {
        jtj += a;
        jtr += b;
        r.rows_mut(at, part.len()).copy_from(&part);
        at += part.len();
    }
    for c in 0..n {
        for row in 0..c {
            jtj[(row, c)] = jtj[(c, row)];
        }
    }
    (jtj, jtr, r)
}

/// The rows of one block of [`normal_equations_by_blocks`]: 256 rows of 705 unknowns are
/// 1.4 MB, within a core's share of the cache.
pub const BLOCK_ROWS: usize = 256;

/// The rows of one task of [`normal_equations_by_blocks`] (four blocks).
pub const TASK_ROWS: usize = 4 * BLOCK_ROWS;

/// The multiply-adds from which [`normal_equations_by_blocks`] shares its tasks among
/// threads (a 500 × 100 Jacobian is 2.5 million, formed in about 0.2 ms on one thread: less
/// than waking a pool is worth).
pub const PARALLEL_FROM: f64 = 1e7;

/// `$J^\top r$` by `backend`.
pub fn gradient<D: Dim>(j: &OMatrix<f64, Dyn, D>, r: &DVector<f64>, backend: Backend) -> OVector<f64, D>
where
    DefaultAllocator: Allocator<Dyn, D> + Allocator<D>,
{
    match backend {
        Backend::Nalgebra => j.tr_mul(r),
        Backend::Faer => {
            let (m, n) = j.shape_generic();
            let mut out = OVector::<f64, D>::zeros_generic(n, imss_core::nalgebra::Const::<1>);
            let jf = MatRef::from_column_major_slice(j.as_slice(), m.value(), n.value());
            let rf = MatRef::from_column_major_slice(r.as_slice(), r.len(), 1);
            let dst = MatMut::from_column_major_slice_mut(out.as_mut_slice(), n.value(), 1);
            faer::linalg::matmul::matmul(dst, Accum::Replace, jf.transpose(), rf, 1.0, Par::Seq);
            out
        }
    }
}

/// The solution of `$A x = b$` for a symmetric positive definite `a` (its lower triangle read)
/// by a Cholesky factor, by `backend`; `None` when `a` is not positive definite.
pub fn solve_spd<D: Dim>(a: OMatrix<f64, D, D>, b: &OVector<f64, D>, backend: Backend) -> Option<OVector<f64, D>>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    match backend {
        Backend::Nalgebra => a.cholesky().map(|c| c.solve(b)),
        Backend::Faer => {
            use faer::linalg::solvers::SolveCore;
            let n = a.nrows();
            let af = MatRef::from_column_major_slice(a.as_slice(), n, n);
            let llt = af.llt(faer::Side::Lower).ok()?;
            let mut x = b.clone();
            llt.solve_in_place_with_conj(faer::Conj::No, MatMut::from_column_major_slice_mut(x.as_mut_slice(), n, 1));
            x.iter().all(|v| v.is_finite()).then_some(x)
        }
    }
}

/// From this many unknowns on, [`solve_spd`] is faster by faer. Measured (criterion, the
/// benchmark `normal`, `$J^\top J + I$` of a `$10n \times n$` Jacobian), nalgebra / faer:
///
/// | unknowns `$n$` | 4 | 16 | 32 | 64 | 128 | 256 | 705 |
/// | --- | --- | --- | --- | --- | --- | --- | --- |
/// | nalgebra | 0.16 µs | 1.1 µs | 6.5 µs | 30 µs | 98 µs | 0.71 ms | 17 ms |
/// | faer | 0.36 µs | 1.5 µs | 6.7 µs | 28 µs | 60 µs | 0.29 ms | 3.9 ms |
pub const FAER_SOLVE_FROM: usize = 64;

/// The eigenvalues of the symmetric matrix `a` (its lower triangle read), in nondecreasing
/// order, by `backend`: nalgebra's implicit QR below [`FAER_EIGEN_FROM`] rows, faer's
/// blocked tridiagonalisation and divide and conquer from there (measured by the criterion
/// benchmark `normal`).
///
/// # Panics
/// Never on a square matrix; `a` must be square. A faer decomposition that does not converge
/// (it converges for every finite symmetric matrix) falls back to nalgebra's.
pub fn symmetric_eigenvalues(a: &DMatrix<f64>, backend: Backend) -> Vec<f64> {
    let by_nalgebra = || {
        let mut v: Vec<f64> = a.clone().symmetric_eigenvalues().iter().copied().collect();
        v.sort_by(f64::total_cmp);
        v
    };
    match backend {
        Backend::Nalgebra => by_nalgebra(),
        Backend::Faer => {
            let n = a.nrows();
            let af = MatRef::from_column_major_slice(a.as_slice(), n, a.ncols());
            af.self_adjoint_eigenvalues(faer::Side::Lower).unwrap_or_else(|_| by_nalgebra())
        }
    }
}

/// `$\operatorname{tr} A^{-1}$` of a symmetric positive definite `a` (its lower triangle read)
/// by faer's Cholesky factor `$A = L L^\top$`: `$\operatorname{tr} A^{-1} = \lVert L^{-1}
/// \rVert_F^2$`, a third of the work of the eigenvalues; `None` when `a` is not positive
/// definite (numerically). Accurate while `$A$`'s condition number is well below `$1/\epsilon$`;
/// [`symmetric_eigenvalues`] is the exact alternative.
pub fn trace_of_inverse(a: &DMatrix<f64>) -> Option<f64> {
    let n = a.nrows();
    let af = MatRef::from_column_major_slice(a.as_slice(), n, a.ncols());
    let llt = af.llt(faer::Side::Lower).ok()?;
    let mut inv = faer::Mat::<f64>::zeros(n, n);
    faer::linalg::triangular_inverse::invert_lower_triangular(inv.as_mut(), llt.L(), Par::Seq);
    let mut sum = 0.0;
    for c in 0..n {
        for r in c..n {
            sum += inv[(r, c)] * inv[(r, c)];
        }
    }
    sum.is_finite().then_some(sum)
}

/// From this many rows on, [`symmetric_eigenvalues`] is faster by faer. Measured (criterion,
/// the benchmark `normal`, `$J^\top J$` of a `$10n \times n$` Jacobian), nalgebra / faer:
///
/// | rows `$n$` | 4 | 16 | 32 | 64 | 128 | 256 | 705 |
/// | --- | --- | --- | --- | --- | --- | --- | --- |
/// | nalgebra | 0.75 µs | 11 µs | 52 µs | 232 µs | 1.06 ms | 6.1 ms | — |
/// | faer | 1.3 µs | 15 µs | 58 µs | 223 µs | 0.88 ms | 3.9 ms | 45 ms |
pub const FAER_EIGEN_FROM: usize = 64;

#[cfg(test)]
mod tests {
    use super::*;
    use imss_core::nalgebra::{Const, DMatrix};

    #[test]
    fn both_backends_agree() {
        for (m, n) in [(3, 2), (40, 16), (300, 37)] {
            let j = DMatrix::from_fn(m, n, |i, k| ((i * 31 + k * 7) as f64 * 0.37).sin());
            let r = DVector::from_fn(m, |i, _| (i as f64 * 0.11).cos());
            let (a, b) = (gram(&j, Backend::Nalgebra), gram(&j, Backend::Faer));
            assert!((&a - &b).abs().max() < 1e-12 * a.abs().max(), "{m} × {n}");
            let (g, h) = (gradient(&j, &r, Backend::Nalgebra), gradient(&j, &r, Backend::Faer));
            assert!((&g - &h).abs().max() < 1e-12 * g.abs().max().max(1.0), "{m} × {n}");
        }
        // Cholesky solves agree.
        for n in [3, 40, 90] {
            let j = DMatrix::from_fn(3 * n, n, |i, k| ((i * 17 + k * 3) as f64 * 0.41).sin());
            let a = gram(&j, Backend::Faer) + DMatrix::identity(n, n);
            let b = DVector::from_fn(n, |i, _| i as f64 - 2.0);
            let x = solve_spd(a.clone(), &b, Backend::Nalgebra).expect("positive definite");
            let y = solve_spd(a.clone(), &b, Backend::Faer).expect("positive definite");
            assert!((&x - &y).norm() < 1e-10 * x.norm(), "{n}");
            assert!((&a * &y - &b).norm() < 1e-9 * b.norm());
            let indefinite = DMatrix::from_diagonal(&DVector::from_fn(n, |i, _| if i == 1 { -1.0 } else { 1.0 }));
            assert!(solve_spd(indefinite.clone(), &b, Backend::Faer).is_none());
            assert!(solve_spd(indefinite, &b, Backend::Nalgebra).is_none());
        }
        // The eigenvalues of JᵀJ agree.
        for n in [3, 20, 70] {
            let j = DMatrix::from_fn(3 * n, n, |i, k| ((i * 13 + k * 5) as f64 * 0.29).cos());
            let g = gram(&j, Backend::Faer);
            let (a, b) = (symmetric_eigenvalues(&g, Backend::Nalgebra), symmetric_eigenvalues(&g, Backend::Faer));
            let scale = a.iter().fold(1.0f64, |m, v| m.max(v.abs()));
            assert!(a.iter().zip(&b).all(|(x, y)| (x - y).abs() < 1e-10 * scale), "{n}: {a:?} vs {b:?}");
        }
        // The symmetric Gram and the trace of an inverse.
        for (m, n) in [(5, 3), (300, 5), (400, 60), (3000, 120)] {
            let j = DMatrix::from_fn(m, n, |i, k| ((i * 7 + k * 11) as f64 * 0.23).sin());
            let r = DVector::from_fn(m, |i, _| (i as f64 * 0.3).cos());
            let (b, g, r2) = normal_equations_by_blocks(m, n, |start, jb, rb| {
                jb.copy_from(&j.rows(start, jb.nrows()));
                rb.copy_from(&r.rows(start, rb.len()));
            });
            let a = gram(&j, Backend::Nalgebra);
            assert!((&a - &b).abs().max() < 1e-11 * a.abs().max(), "{m} × {n}");
            assert!((gradient(&j, &r, Backend::Nalgebra) - &g).amax() < 1e-11 * a.abs().max(), "{m} × {n}");
            assert_eq!(r, r2);
            // The same sums, bit for bit, on one thread.
            let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().expect("a pool");
            let one = pool.install(|| {
                normal_equations_by_blocks(m, n, |start, jb, rb| {
                    jb.copy_from(&j.rows(start, jb.nrows()));
                    rb.copy_from(&r.rows(start, rb.len()));
                })
            });
            assert_eq!((one.0, one.1), (b, g), "{m} × {n}: the thread count changed the sums");
            let a = a + DMatrix::identity(n, n) * 0.5;
            let want: f64 = symmetric_eigenvalues(&a, Backend::Nalgebra).iter().map(|l| 1.0 / l).sum();
            let got = trace_of_inverse(&a).expect("positive definite");
            assert!((got - want).abs() < 1e-9 * want, "{n}: {got} vs {want}");
        }
        let indefinite = DMatrix::from_diagonal(&DVector::from_vec(vec![1.0, -1.0, 2.0]));
        assert!(trace_of_inverse(&indefinite).is_none());
        // Fixed-size unknowns too.
        let j = OMatrix::<f64, Dyn, Const<3>>::from_fn(20, |i, k| (i + 2 * k) as f64);
        assert_eq!(gram(&j, Backend::Faer), gram(&j, Backend::Nalgebra));
    }
}
