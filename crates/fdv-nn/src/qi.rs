//! The quality index with its uncertainty: a bootstrap ensemble of networks. Each member trains
//! on a bootstrap resample (seed `seed + m`); the prediction is the members' mean and its
//! standard uncertainty combines the ensemble spread `$s(x)$` with the out-of-bag error `$r$`
//! of the training samples, each predicted by the members that never saw it:
//! ```math
//! u(x)^2 = \max\!\big(r^2 - \overline{s^2},\, 0\big) + s(x)^2 ,
//! ```
//! so that `$u^2$` averages to the out-of-bag mean squared error and grows where the members
//! disagree. With [`Ensemble::fit_grouped`] the resampling draws whole groups (all items of one
//! source image), so the out-of-bag error is that of unseen images, as in grouped
//! cross-validation.
//!
//! The errors of a quality index are rarely Gaussian (a set mixes distortions the model fits
//! well and badly), so `$\pm u$` need not cover 68.3 %. The interval of 68.3 % coverage is
//! `$\pm k u$`, the coverage factor `$k$` (GUM's, for that probability) the 68.3 % quantile of
//! the out-of-bag normalised errors `$|e_i| / u_i$` (a jackknife+-after-bootstrap
//! calibration, Kim, Xu & Barber 2020): [`Prediction::interval`].
//!
//! Which factors matter: the permutation importance, the rise in RMSE when one input column is
//! shuffled (Breiman 2001).

use imss_core::nalgebra::{DMatrix, DVector};
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha12Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::select::{ModelSearch, Selection};
use crate::stats::rmse;
use crate::train::{Network, TrainingParams, check_set};
use imss_core::Validate;

/// A bootstrap ensemble of networks.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Ensemble {
    /// How each member trains (member `m` uses seed `training.seed + m`); with a `search`,
    /// the base the search varies.
    pub training: TrainingParams,
    /// Number of members, at least 2.
    pub members: usize,
    /// A model search run on the training data before the members train (see
    /// [`ModelSearch::select`]); `None`: `training` as given.
    #[serde(default)]
    pub search: Option<ModelSearch>,
}

/// A fitted quality-index model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct QualityModel {
    /// The members.
    pub networks: Vec<Network>,
    /// The out-of-bag RMS error `$r$`.
    pub residual: f64,
    /// The mean squared out-of-bag spread `$\overline{s^2}$`.
    pub mean_spread2: f64,
    /// The coverage factor `$k$` of the 68.3 % interval (see [`Prediction::interval`]).
    #[serde(default = "unit")]
    pub coverage_factor: f64,
    /// The model search's result, when the ensemble ran one.
    #[serde(default)]
    pub selection: Option<Selection>,
}

/// A predicted quality index.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Prediction {
    /// The QI.
    pub value: f64,
    /// Its standard uncertainty `$u$`.
    pub uncertainty: f64,
    /// The members' spread `$s$`.
    pub spread: f64,
    /// The half-width `$k u$` of the interval that holds the panel's score with a probability
    /// of 68.3 %: the errors of a quality index are rarely Gaussian, so `$\pm u$` need not
    /// cover 68.3 %; the coverage factor `$k$` is the 68.3 % quantile of the ensemble's
    /// out-of-bag normalised errors `$|e_i|/u_i$` (a jackknife+-after-bootstrap calibration,
    /// Kim, Xu & Barber 2020), scaled by `$\sqrt{1 - \sum_i s_i^2 (1/m_i - 1/M) / \sum_i e_i^2}$`
    /// for the extra variance of an out-of-bag mean over `$m_i$` of the `$M$` members.
    pub interval: f64,
}

fn unit() -> f64 {
    1.0
}

/// The share of the out-of-bag errors the interval `$\pm k u$` is to cover.
const COVERAGE: f64 = 0.683;

fn mean_std(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    (m, (v.iter().map(|a| (a - m) * (a - m)).sum::<f64>() / (n - 1.0).max(1.0)).sqrt())
}

impl Ensemble {
    /// Trains the members (in parallel; the result does not depend on the thread count).
    ///
    /// # Errors
    /// Fewer than two members; what [`TrainingParams::fit`] rejects; no sample out of bag.
    pub fn fit(&self, x: &DMatrix<f64>, y: &DVector<f64>) -> Result<QualityModel> {
        let own: Vec<usize> = (0..y.len()).collect();
        self.fit_grouped(x, y, &own)
    }

    /// Trains the members on bootstrap resamples of whole groups (e.g. all items of one source
    /// image), so that the out-of-bag error measures prediction for unseen groups, as grouped
    /// cross-validation does.
    ///
    /// # Errors
    /// As [`Ensemble::fit`]; a group list of the wrong length; what [`ModelSearch::select`]
    /// rejects.
    pub fn fit_grouped(&self, x: &DMatrix<f64>, y: &DVector<f64>, groups: &[usize]) -> Result<QualityModel> {
        if groups.len() != y.len() {
            return Err(Error::Shape { field: "groups", expected: y.len(), found: groups.len() });
        }
        if self.members < 2 {
            return Err(Error::Undefined { quantity: "ensemble", reason: "it needs at least two members".into() });
        }
        check_set(x, y)?;
        self.training.validate()?;
        let selection = self.search.as_ref().map(|s| s.select(&self.training, x, y, groups)).transpose()?;
        let training = selection.as_ref().map_or(&self.training, |s| &s.chosen);
        let n = y.len();
        let mut ids: Vec<usize> = groups.to_vec();
        ids.sort_unstable();
        ids.dedup();
        let members: Vec<Vec<usize>> = ids.iter().map(|g| (0..n).filter(|&i| groups[i] == *g).collect()).collect();
        let fitted: Vec<(Network, Vec<bool>)> = (0..self.members)
            .into_par_iter()
            .map(|m| {
                let seed = training.seed.wrapping_add(m as u64);
                let mut rng = ChaCha12Rng::seed_from_u64(seed ^ 0x5eed_b007);
                let idx: Vec<usize> =
                    (0..ids.len()).flat_map(|_| members[rng.random_range(0..ids.len())].iter().copied()).collect();
                let mut in_bag = vec![false; n];
                idx.iter().for_each(|&i| in_bag[i] = true);
                let yb = DVector::from_iterator(idx.len(), idx.iter().map(|&i| y[i]));
                // Checked once above; members differ only by the seed.
                let net = TrainingParams { seed, ..training.clone() }.train(&x.select_rows(&idx), &yb)?;
                Ok((net, in_bag))
            })
            .collect::<Result<_>>()?;
        let preds: Vec<DVector<f64>> = fitted.iter().map(|(net, _)| net.predict(x)).collect::<Result<_>>()?;
        let (mut errors, mut spreads, mut s2, mut thin) = (Vec::new(), Vec::new(), 0.0, 0.0);
        for i in 0..n {
            let oob: Vec<f64> = fitted.iter().zip(&preds).filter(|((_, bag), _)| !bag[i]).map(|(_, p)| p[i]).collect();
            if oob.len() >= 2 {
                let (m, s) = mean_std(&oob);
                errors.push((m - y[i]).abs());
                spreads.push(s);
                s2 += s * s;
                // The out-of-bag mean averages fewer members than a prediction does.
                thin += s * s * (1.0 / oob.len() as f64 - 1.0 / self.members as f64);
            }
        }
        if errors.is_empty() {
            return Err(Error::Undefined {
                quantity: "out-of-bag spread",
                reason: "no sample is out of bag for two members: add members".into(),
            });
        }
        let count = errors.len() as f64;
        let residual = (errors.iter().map(|e| e * e).sum::<f64>() / count).sqrt();
        let base = (residual * residual - s2 / count).max(0.0);
        let mut normalised: Vec<f64> = errors
            .iter()
            .zip(&spreads)
            .map(|(e, s)| {
                let u = (base + s * s).sqrt();
                if u > 0.0 { e / u } else { 0.0 }
            })
            .collect();
        normalised.sort_by(f64::total_cmp);
        // The conformal quantile: the ⌈(n + 1) p⌉-th smallest of n.
        let rank = ((normalised.len() as f64 + 1.0) * COVERAGE).ceil() as usize;
        // Scaled to the error of the whole ensemble's mean: the out-of-bag errors carry the
        // extra variance of averaging m_i < M members, s_i² (1/m_i − 1/M).
        let thinner = (1.0 - thin / (residual * residual * count)).clamp(0.0, 1.0).sqrt();
        let coverage_factor = normalised[rank.clamp(1, normalised.len()) - 1] * thinner;
        Ok(QualityModel {
            networks: fitted.into_iter().map(|(n, _)| n).collect(),
            residual,
            mean_spread2: s2 / count,
            coverage_factor: if coverage_factor > 0.0 { coverage_factor } else { 1.0 },
            selection,
        })
    }
}

/// The held-out quality indices of a cross-validation ([`Ensemble::cross_validate`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HeldOut {
    /// Each item's prediction by the ensemble trained without its fold.
    pub predictions: Vec<Prediction>,
    /// Each item's fold (its index in the folds given).
    pub fold: Vec<usize>,
    /// Per fold, the model search's result on its training items (`None` without a search).
    pub selections: Vec<Option<Selection>>,
}

impl HeldOut {
    /// The predicted values, item by item.
    #[must_use]
    pub fn values(&self) -> Vec<f64> {
        self.predictions.iter().map(|p| p.value).collect()
    }
}

impl Ensemble {
    /// Grouped cross-validation of the whole procedure: for each fold, the model search (if
    /// any) and the members train on the other folds' items only (resampled by `groups`), and
    /// predict the fold's items. The folds must cover every item exactly once; keep each group
    /// inside one fold (as [`crate::group_kfold`] does), or the held-out error is that of seen
    /// groups.
    ///
    /// # Errors
    /// Shapes that disagree; folds that name a missing item, repeat one or leave one out; what
    /// [`Ensemble::fit_grouped`] rejects on a fold's training items.
    pub fn cross_validate(
        &self,
        x: &DMatrix<f64>,
        y: &DVector<f64>,
        groups: &[usize],
        folds: &[Vec<usize>],
    ) -> Result<HeldOut> {
        let n = y.len();
        if x.nrows() != n {
            return Err(Error::Shape { field: "targets", expected: x.nrows(), found: n });
        }
        if groups.len() != n {
            return Err(Error::Shape { field: "groups", expected: n, found: groups.len() });
        }
        let mut fold = vec![usize::MAX; n];
        for (k, test) in folds.iter().enumerate() {
            for &i in test {
                match fold.get_mut(i) {
                    None => return Err(Error::BadFolds { reason: "a fold names a sample that does not exist" }),
                    Some(f) if *f != usize::MAX => {
                        return Err(Error::BadFolds { reason: "a sample is in more than one fold" });
                    }
                    Some(f) => *f = k,
                }
            }
        }
        if fold.contains(&usize::MAX) {
            return Err(Error::BadFolds { reason: "the folds leave some samples unpredicted" });
        }
        let mut predictions = vec![None; n];
        let mut selections = Vec::with_capacity(folds.len());
        for (k, test) in folds.iter().enumerate() {
            let train: Vec<usize> = (0..n).filter(|&i| fold[i] != k).collect();
            let yt = DVector::from_iterator(train.len(), train.iter().map(|&i| y[i]));
            let gt: Vec<usize> = train.iter().map(|&i| groups[i]).collect();
            let model = self.fit_grouped(&x.select_rows(&train), &yt, &gt)?;
            for (p, &i) in model.predict(&x.select_rows(test))?.into_iter().zip(test) {
                predictions[i] = Some(p);
            }
            selections.push(model.selection);
        }
        // Every item is in exactly one fold (checked above), so each has its prediction.
        let predictions = predictions.into_iter().flatten().collect();
        Ok(HeldOut { predictions, fold, selections })
    }
}

impl QualityModel {
    /// The QI of each row of `x`, with its uncertainty.
    ///
    /// # Errors
    /// As [`Network::predict`].
    pub fn predict(&self, x: &DMatrix<f64>) -> Result<Vec<Prediction>> {
        let preds: Vec<DVector<f64>> = self.networks.iter().map(|n| n.predict(x)).collect::<Result<_>>()?;
        let base = (self.residual * self.residual - self.mean_spread2).max(0.0);
        Ok((0..x.nrows())
            .map(|i| {
                let v: Vec<f64> = preds.iter().map(|p| p[i]).collect();
                let (value, spread) = mean_std(&v);
                let uncertainty = (base + spread * spread).sqrt();
                Prediction { value, uncertainty, spread, interval: self.coverage_factor * uncertainty }
            })
            .collect())
    }

    /// The predicted values only.
    ///
    /// # Errors
    /// As [`Network::predict`].
    pub fn predict_values(&self, x: &DMatrix<f64>) -> Result<DVector<f64>> {
        let p = self.predict(x)?;
        Ok(DVector::from_iterator(p.len(), p.iter().map(|q| q.value)))
    }
}

/// The rise in RMSE of `predict` on `(x, y)` when each column in turn is shuffled, averaged
/// over `repeats` shuffles seeded by `seed`.
///
/// # Errors
/// Shapes that disagree; zero repeats; what `predict` returns.
pub fn permutation_importance<F>(
    predict: F,
    x: &DMatrix<f64>,
    y: &DVector<f64>,
    repeats: usize,
    seed: u64,
) -> Result<Vec<f64>>
where
    F: Fn(&DMatrix<f64>) -> Result<DVector<f64>>,
{
    check_set(x, y)?;
    imss_core::check::positive("repeats", repeats as f64)?;
    let base = rmse(predict(x)?.as_slice(), y.as_slice())?;
    let mut rng = ChaCha12Rng::seed_from_u64(seed);
    let mut out = Vec::with_capacity(x.ncols());
    for j in 0..x.ncols() {
        let mut rise = 0.0;
        for _ in 0..repeats {
            let mut col: Vec<f64> = x.column(j).iter().copied().collect();
            col.shuffle(&mut rng);
            let mut xp = x.clone();
            xp.set_column(j, &DVector::from_vec(col));
            rise += rmse(predict(&xp)?.as_slice(), y.as_slice())? - base;
        }
        out.push(rise / repeats as f64);
    }
    Ok(out)
}
