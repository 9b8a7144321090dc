//! Agreement between predictions and panel scores: RMSE, Pearson's linear and Spearman's rank
//! correlation (average ranks for ties).

use crate::error::{Error, Result};

fn paired(a: &[f64], b: &[f64]) -> Result<()> {
    if a.len() != b.len() {
        return Err(Error::Shape { field: "b", expected: a.len(), found: b.len() });
    }
    imss_core::check::non_empty("values", a)?;
    imss_core::check::all_finite("values", a.iter().chain(b))?;
    Ok(())
}

/// Root-mean-square difference.
///
/// # Errors
/// Empty or unequal lengths; non-finite values.
pub fn rmse(a: &[f64], b: &[f64]) -> Result<f64> {
    paired(a, b)?;
    Ok((a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f64>() / a.len() as f64).sqrt())
}

/// Pearson's correlation coefficient.
///
/// # Errors
/// As [`rmse`]; [`Error::Undefined`] when either sequence is constant.
pub fn pearson(a: &[f64], b: &[f64]) -> Result<f64> {
    paired(a, b)?;
    let n = a.len() as f64;
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        sab += (x - ma) * (y - mb);
        saa += (x - ma) * (x - ma);
        sbb += (y - mb) * (y - mb);
    }
    if saa == 0.0 || sbb == 0.0 {
        return Err(Error::Undefined { quantity: "correlation", reason: "a sequence is constant".into() });
    }
    Ok(sab / (saa * sbb).sqrt())
}

/// Ranks from 1, ties sharing their average rank.
pub fn ranks(v: &[f64]) -> Vec<f64> {
    let mut order: Vec<usize> = (0..v.len()).collect();
    order.sort_by(|&i, &j| v[i].total_cmp(&v[j]));
    let mut r = vec![0.0; v.len()];
    let mut i = 0;
    while i < order.len() {
        let mut j = i;
        while j + 1 < order.len() && v[order[j + 1]] == v[order[i]] {
            j += 1;
        }
        let avg = (i + j) as f64 / 2.0 + 1.0;
        for &k in &order[i..=j] {
            r[k] = avg;
        }
        i = j + 1;
    }
    r
}

/// Spearman's rank correlation: Pearson's on the ranks.
///
/// # Errors
/// As [`pearson`].
pub fn spearman(a: &[f64], b: &[f64]) -> Result<f64> {
    paired(a, b)?;
    pearson(&ranks(a), &ranks(b))
}
