//! Summaries of a sample: its mean, root mean square and quantiles, written once for every
//! crate (latencies, errors over frames, OSPA over runs).
//!
//! Quantiles interpolate linearly between order statistics (Hyndman and Fan's definition 7,
//! the default of NumPy's `quantile` and R's `quantile`): for a sorted sample
//! `$x_{(1)} \le \dots \le x_{(n)}$`, the `$q$`-quantile is
//! `$x_{(\lfloor h \rfloor)} + (h - \lfloor h \rfloor)(x_{(\lfloor h \rfloor + 1)} - x_{(\lfloor h \rfloor)})$`
//! with `$h = 1 + (n - 1) q$`.
//!
//! ```
//! use imss_core::stats::{mean, quantile, rms};
//! let v = [1.0, 2.0, 3.0, 4.0];
//! assert_eq!(mean(&v)?, 2.5);
//! assert_eq!(quantile(&v, 0.5)?, 2.5);
//! assert_eq!(quantile(&v, 1.0)?, 4.0);
//! assert!((rms(&v)? - 7.5f64.sqrt()).abs() < 1e-12);
//! assert!(quantile(&[], 0.5).is_err());
//! # Ok::<(), imss_core::Error>(())
//! ```
//!
//! # References
//! R. J. Hyndman and Y. Fan, "Sample quantiles in statistical packages", *The American
//! Statistician* 50(4), 361–365, 1996.

use crate::error::{Result, check};

/// The values of `v` if there is at least one and every one is finite.
fn sample<'a>(field: &'static str, v: &'a [f64]) -> Result<&'a [f64]> {
    check::all_finite(field, v)?;
    check::non_empty(field, v)
}

/// The arithmetic mean `$\frac{1}{n} \sum_i x_i$`.
///
/// # Errors
/// An empty sample, or a value that is NaN or infinite.
pub fn mean(v: &[f64]) -> Result<f64> {
    let v = sample("sample", v)?;
    Ok(v.iter().sum::<f64>() / v.len() as f64)
}

/// The root mean square `$\sqrt{\frac{1}{n} \sum_i x_i^2}$`.
///
/// # Errors
/// An empty sample, or a value that is NaN or infinite.
pub fn rms(v: &[f64]) -> Result<f64> {
    let v = sample("sample", v)?;
    Ok((v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt())
}

/// The `q`-quantile of `v`, interpolated linearly between order statistics (see the module
/// docs): `q = 0` is the minimum, `q = 1` the maximum, `q = 0.5` the median.
///
/// # Errors
/// An empty sample, a value that is NaN or infinite, or `q` outside `[0, 1]`.
pub fn quantile(v: &[f64], q: f64) -> Result<f64> {
    let q = check::in_range("q", q, 0.0, 1.0)?;
    let mut s = sample("sample", v)?.to_vec();
    s.sort_by(f64::total_cmp);
    let h = (s.len() - 1) as f64 * q;
    let (lo, t) = (h.floor() as usize, h - h.floor());
    let hi = (lo + 1).min(s.len() - 1);
    Ok(s[lo] + t * (s[hi] - s[lo]))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Error;

    #[test]
    fn quantiles_match_numpy() {
        // numpy.quantile([3, 1, 4, 1, 5, 9, 2, 6], [0.1, 0.25, 0.95]) = [1.0, 1.75, 7.95]
        let v = [3.0, 1.0, 4.0, 1.0, 5.0, 9.0, 2.0, 6.0];
        for (q, want) in [(0.1, 1.0), (0.25, 1.75), (0.95, 7.95), (0.0, 1.0), (1.0, 9.0)] {
            assert!((quantile(&v, q).expect("a sample") - want).abs() < 1e-12, "q = {q}");
        }
        assert_eq!(quantile(&[7.0], 0.99).expect("one value"), 7.0);
    }

    #[test]
    fn bad_samples_are_refused() {
        assert!(matches!(mean(&[]), Err(Error::Empty { .. })));
        assert!(matches!(rms(&[1.0, f64::NAN]), Err(Error::NonFinite { .. })));
        assert!(matches!(quantile(&[1.0], 1.5), Err(Error::OutOfRange { field: "q", .. })));
        assert!(matches!(quantile(&[1.0], f64::NAN), Err(Error::NonFinite { field: "q", .. })));
        assert!(matches!(quantile(&[f64::INFINITY], 0.5), Err(Error::NonFinite { .. })));
    }
}
