//! OSPA (Schuhmacher, Vo & Vo 2008) and GOSPA (Rahmathullah, García-Fernández & Svensson 2017).

use imss_core::nalgebra::SVector;
use serde::{Deserialize, Serialize};

use super::assignment::assign;
use crate::error::Result;

/// OSPA with its split into localisation and cardinality parts.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Ospa {
    /// `$\bar d_p^{(c)}(X, Y)$`.
    pub total: f64,
    /// `$\big(\tfrac1n \min_\pi \sum_i d^{(c)}(x_i, y_{\pi(i)})^p\big)^{1/p}$`.
    pub localisation: f64,
    /// `$\big(\tfrac1n c^p (n - m)\big)^{1/p}$`.
    pub cardinality: f64,
}

/// GOSPA (`α = 2`) with its split into localisation, missed and false parts (each the `p`-th
/// power share, so `total^p = localisation + missed + false`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Gospa {
    /// `$d_p^{(c,2)}(X, Y)$`.
    pub total: f64,
    /// Sum of `$d(x, y)^p$` over assigned pairs closer than `c`.
    pub localisation: f64,
    /// `$\tfrac{c^p}{2}$` times the number of missed targets.
    pub missed: f64,
    /// `$\tfrac{c^p}{2}$` times the number of false estimates.
    pub false_: f64,
    /// Number of missed targets.
    pub n_missed: usize,
    /// Number of false estimates.
    pub n_false: usize,
}

/// The largest `$c^p$` the metrics accept: `f64::MAX / 10^{12}`, room to sum `$10^{12}$`
/// terms of `$c^p$` without overflow (an overflowed cost would stall the assignment).
pub const MAX_CUTOFF_POWER: f64 = f64::MAX / 1e12;

/// `c > 0`, `p ≥ 1`, and `$c^p$` neither above [`MAX_CUTOFF_POWER`] nor below
/// `$10^{12}$` times the smallest normal number.
pub(crate) fn check_params(c: f64, p: f64) -> imss_core::Result<()> {
    imss_core::check::positive("c", c)?;
    imss_core::check::in_range("c", c, 0.0, MAX_CUTOFF_POWER)?;
    // The largest order whose c^p neither overflows nor underflows.
    let floor = f64::MIN_POSITIVE * 1e12;
    let p_max = if c > 1.0 {
        MAX_CUTOFF_POWER.ln() / c.ln()
    } else if c < 1.0 {
        floor.ln() / c.ln()
    } else {
        f64::MAX
    };
    imss_core::check::in_range("p", p, 1.0, p_max.max(1.0))?;
    Ok(())
}

/// The optimal assignment between `x` (the smaller set after swapping) and `y` under
/// `$\min(c, \lVert x - y \rVert)^p$`: the cost matrix (row-major, the smaller set as rows) and
/// the column of each row.
fn assignment<const D: usize>(x: &[SVector<f64, D>], y: &[SVector<f64, D>], c: f64, p: f64) -> (Vec<f64>, Vec<usize>) {
    let (a, b) = if x.len() <= y.len() { (x, y) } else { (y, x) };
    let m = b.len();
    let mut cost = Vec::with_capacity(a.len() * m);
    for xa in a {
        for yb in b {
            cost.push((xa - yb).norm().min(c).powf(p));
        }
    }
    let rows = assign(&cost, a.len(), m);
    (cost, rows)
}

/// OSPA distance of order `p` and cut-off `c` between finite sets (0 if both are empty, `c`
/// if exactly one is).
///
/// ```math
/// \bar d_p^{(c)}(X, Y) = \Big(\frac1n \Big[\min_{\pi} \sum_{i=1}^m d^{(c)}(x_i, y_{\pi(i)})^p + c^p (n - m)\Big]\Big)^{1/p},\quad m \le n.
/// ```
///
/// # Errors
/// `c ≤ 0` or `p < 1`, or `$c^p$` out of range (see [`MAX_CUTOFF_POWER`]).
pub fn ospa<const D: usize>(x: &[SVector<f64, D>], y: &[SVector<f64, D>], c: f64, p: f64) -> Result<Ospa> {
    check_params(c, p)?;
    let (m, n) = (x.len().min(y.len()), x.len().max(y.len()));
    if n == 0 {
        return Ok(Ospa { total: 0.0, localisation: 0.0, cardinality: 0.0 });
    }
    let (cost, rows) = assignment(x, y, c, p);
    let width = n;
    let loc: f64 = rows.iter().enumerate().map(|(i, &j)| cost[i * width + j]).sum();
    let card = c.powf(p) * (n - m) as f64;
    let nf = n as f64;
    Ok(Ospa {
        total: ((loc + card) / nf).powf(1.0 / p),
        localisation: (loc / nf).powf(1.0 / p),
        cardinality: (card / nf).powf(1.0 / p),
    })
}

/// GOSPA with `α = 2`: `$\big(\min_\gamma \sum_{(i,j)\in\gamma} d(x_i, y_j)^p + \tfrac{c^p}{2}(|X| + |Y| - 2|\gamma|)\big)^{1/p}$`,
/// where `γ` pairs targets and estimates closer than `c`.
///
/// # Errors
/// `c ≤ 0` or `p < 1`, or `$c^p$` out of range (see [`MAX_CUTOFF_POWER`]).
pub fn gospa<const D: usize>(truth: &[SVector<f64, D>], est: &[SVector<f64, D>], c: f64, p: f64) -> Result<Gospa> {
    check_params(c, p)?;
    let cp = c.powf(p);
    let (cost, rows) = assignment(truth, est, c, p);
    let width = truth.len().max(est.len());
    let (mut loc, mut pairs) = (0.0, 0usize);
    for (i, &j) in rows.iter().enumerate() {
        let d = cost[i * width + j];
        if d < cp {
            loc += d;
            pairs += 1;
        }
    }
    let (n_missed, n_false) = (truth.len() - pairs, est.len() - pairs);
    let (missed, false_) = (cp / 2.0 * n_missed as f64, cp / 2.0 * n_false as f64);
    Ok(Gospa { total: (loc + missed + false_).powf(1.0 / p), localisation: loc, missed, false_, n_missed, n_false })
}
