//! Cross-validation: k-fold and grouped k-fold splits (no group, e.g. no source image, in both
//! train and test), and out-of-fold predictions scored by RMSE, Pearson and Spearman.

use imss_core::nalgebra::{DMatrix, DVector};
use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha12Rng;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::stats::{pearson, rmse, spearman};

/// Test indices of each fold for `n` samples in `k` folds, shuffled by `seed`.
///
/// # Errors
/// `k < 2`; fewer samples than folds ([`Error::TooFewSamples`]).
pub fn kfold(n: usize, k: usize, seed: u64) -> Result<Vec<Vec<usize>>> {
    if k < 2 {
        return Err(Error::Undefined {
            quantity: "cross-validation",
            reason: format!("{k} folds: at least two are needed"),
        });
    }
    if n < k {
        return Err(Error::TooFewSamples { samples: n, folds: k });
    }
    let mut order: Vec<usize> = (0..n).collect();
    order.shuffle(&mut ChaCha12Rng::seed_from_u64(seed));
    let mut folds = vec![Vec::new(); k];
    for (i, s) in order.into_iter().enumerate() {
        folds[i % k].push(s);
    }
    folds.iter_mut().for_each(|f| f.sort_unstable());
    Ok(folds)
}

/// Test indices of each fold with whole groups kept together: groups are shuffled by `seed` and
/// each goes to the fold with the fewest samples so far.
///
/// # Errors
/// `k < 2`; fewer distinct groups than folds.
pub fn group_kfold(groups: &[usize], k: usize, seed: u64) -> Result<Vec<Vec<usize>>> {
    if k < 2 {
        return Err(Error::Undefined {
            quantity: "cross-validation",
            reason: format!("{k} folds: at least two are needed"),
        });
    }
    let mut ids: Vec<usize> = groups.to_vec();
    ids.sort_unstable();
    ids.dedup();
    if ids.len() < k {
        return Err(Error::TooFewSamples { samples: ids.len(), folds: k });
    }
    ids.shuffle(&mut ChaCha12Rng::seed_from_u64(seed));
    let mut folds: Vec<Vec<usize>> = vec![Vec::new(); k];
    for g in ids {
        let members = (0..groups.len()).filter(|&i| groups[i] == g);
        let f = (0..k).min_by_key(|&f| (folds[f].len(), f)).unwrap_or(0);
        folds[f].extend(members);
    }
    folds.iter_mut().for_each(|f| f.sort_unstable());
    Ok(folds)
}

/// Out-of-fold predictions and their agreement with the targets.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CvScores {
    /// Each sample's prediction by the model trained without its fold.
    pub predictions: Vec<f64>,
    /// RMSE against the targets.
    pub rmse: f64,
    /// Pearson's correlation.
    pub pearson: f64,
    /// Spearman's rank correlation.
    pub spearman: f64,
}

/// Out-of-fold predictions of `fit_predict(train_x, train_y, test_x)` over `folds`.
///
/// # Errors
/// Shapes that disagree; folds naming missing samples or leaving a sample unpredicted; what
/// `fit_predict` returns; constant predictions (correlation undefined).
pub fn cross_validate<F>(
    x: &DMatrix<f64>,
    y: &DVector<f64>,
    folds: &[Vec<usize>],
    mut fit_predict: F,
) -> Result<CvScores>
where
    F: FnMut(&DMatrix<f64>, &DVector<f64>, &DMatrix<f64>) -> Result<DVector<f64>>,
{
    if x.nrows() != y.len() {
        return Err(Error::Shape { field: "targets", expected: x.nrows(), found: y.len() });
    }
    let n = y.len();
    let mut pred = vec![f64::NAN; n];
    for test in folds {
        if test.iter().any(|&i| i >= n) {
            return Err(Error::BadFolds { reason: "a fold names a sample that does not exist" });
        }
        let train: Vec<usize> = (0..n).filter(|i| !test.contains(i)).collect();
        let yt = DVector::from_iterator(train.len(), train.iter().map(|&i| y[i]));
        let p = fit_predict(&x.select_rows(&train), &yt, &x.select_rows(test))?;
        for (k, &i) in test.iter().enumerate() {
            pred[i] = p[k];
        }
    }
    if pred.iter().any(|p| p.is_nan()) {
        return Err(Error::BadFolds { reason: "the folds leave some samples unpredicted" });
    }
    let t = y.as_slice();
    Ok(CvScores {
        rmse: rmse(&pred, t)?,
        pearson: pearson(&pred, t)?,
        spearman: spearman(&pred, t)?,
        predictions: pred,
    })
}
