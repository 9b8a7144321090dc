//! The Cramér–Rao lower bound for RSS localisation (Patwari et al. 2003).
//!
//! With `$g_i = \frac{10 n}{\ln 10} \frac{(x - a_i)}{\lVert x - a_i\rVert^2}$` (the unknown
//! components of the gradient of the path loss), the Fisher information is
//! ```math
//! F(x) = \sum_i \frac{g_i g_i^\top}{\sigma_i^2},\qquad \mathrm{CRLB} = F^{-1},\qquad
//! \mathrm{RMSE} \ge \sqrt{\operatorname{tr} F^{-1}}.
//! ```

use imss_core::nalgebra::{Point3, SMatrix, SVector};

use crate::radio::Layout;

/// The CRLB covariance of an unbiased estimate of the first `N` coordinates of a tag at
/// `position` (the others known, e.g. the tag height for `N = 2`); `None` where the
/// information matrix is singular or the shadowing is zero.
pub fn crlb<const N: usize>(layout: &Layout, position: &Point3<f64>) -> Option<SMatrix<f64, N, N>> {
    let mut f = SMatrix::<f64, N, N>::zeros();
    for r in layout.readers() {
        let m = r.model;
        if m.sigma() <= 0.0 {
            return None;
        }
        let d = position - r.position;
        let d2 = d.norm_squared().max(m.min_distance().powi(2));
        let g = SVector::<f64, N>::from_fn(|k, _| 10.0 * m.exponent() / std::f64::consts::LN_10 * d[k] / d2);
        f += g * g.transpose() / (m.sigma() * m.sigma());
    }
    f.try_inverse().filter(|c| c.iter().all(|v| v.is_finite()))
}

/// `$\sqrt{\operatorname{tr} \mathrm{CRLB}}$`: the smallest root-mean-square position error an
/// unbiased estimator can reach at `position`.
pub fn crlb_rmse<const N: usize>(layout: &Layout, position: &Point3<f64>) -> Option<f64> {
    crlb::<N>(layout, position).map(|c| c.trace().max(0.0).sqrt())
}
