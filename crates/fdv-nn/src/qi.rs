//! The quality index with its uncertainty, from two ensembles of networks. The value is the
//! mean of `members` networks trained on all the training data from as many initialisations
//! (seed `seed + m`; an ensemble over initialisations, Lakshminarayanan et al. 2017; the
//! linear model has one optimum, so one fit). The uncertainty comes from a bootstrap ensemble:
//! each of its members trains on a bootstrap resample (seed `seed + m`), and the standard
//! uncertainty combines their spread `$s(x)$` with the out-of-bag error `$r$` of the training
//! samples, each predicted by the members that never saw it:
//! ```math
//! u(x)^2 = \max\!\big(r^2 - \overline{s^2},\, 0\big) + s(x)^2 ,
//! ```
//! so that `$u^2$` averages to the out-of-bag mean squared error and grows where the members
//! disagree. With [`Ensemble::fit_grouped`] the resampling draws whole groups (all items of one
//! source image), so the out-of-bag error is that of unseen images, as in grouped
//! cross-validation. The members see about 63.2 % of the groups, so `$r$` overstates the
//! error of the value's networks, which see them all: in the value's `$u$`, `$r$` is replaced
//! by the .632+ bootstrap estimate `$\hat r$` (Efron & Tibshirani 1997) from the value's
//! training error and `$r$` ([`QualityModel::value_residual`]). Under Bayesian
//! regularisation the value's networks are the `members` of highest evidence among twice as
//! many initialisations (MacKay's committee: a network in a poor minimum has a low evidence).
//!
//! The errors of a quality index are rarely Gaussian (a set mixes distortions the model fits
//! well and badly), so `$\pm u$` need not cover 68.3 %. The interval of 68.3 % coverage is
//! `$\pm k u$`, the coverage factor `$k$` (GUM's, for that probability) the 68.3 % quantile of
//! the out-of-bag normalised errors `$|e_i| / u_i$` (a jackknife+-after-bootstrap
//! calibration, Kim, Xu & Barber 2020): [`Prediction::interval`].
//!
//! # Where we depart from bagging
//! The bootstrap members' mean (bagging, Breiman 1996) is not the value: bagging helps an
//! unstable model and slightly degrades a stable one, and the members each see about 63 % of
//! the sources. Measured on the committed panels (`xtask/peers/data`, grouped 5-fold CV, 10
//! members, the model chosen by the evidence): on the four small noisy panels, where the linear
//! model is chosen in every fold, the members' mean has an RMSE of 1.106 and the full fit 1.099
//! (scikit-learn's tuned `MLPRegressor` 1.101); on the large clean panel, with 8 hidden units,
//! 0.399 against 0.391 for the mean over initialisations (scikit-learn 0.413). The claims
//! `fdv.nn.sklearn_small` and `fdv.nn.sklearn_large` judge the comparison; `fdv.qi.calibration_*`
//! that the interval still covers 68.3 %.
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
use crate::train::{Network, Regularisation, TrainingParams, check_set};
use imss_core::Validate;

/// The quality index's two ensembles of networks: `members` trained on all the training data
/// for the value (from as many initialisations; under Bayesian regularisation the best by
/// evidence of twice as many; one for the linear model) and `members` on bootstrap resamples
/// of the groups for its uncertainty.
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
    /// The bootstrap members (the uncertainty).
    pub networks: Vec<Network>,
    /// The networks trained on all the training data, whose mean is the value (empty in a
    /// model saved before they existed: the members' mean is the value then).
    #[serde(default)]
    pub value_networks: Vec<Network>,
    /// The out-of-bag RMS error `$r$`.
    pub residual: f64,
    /// The value's RMS error `$\hat r$` by the .632+ bootstrap, which takes the place of `$r$`
    /// in `$u$` (equal to `$r$` in a model saved before the value networks existed).
    #[serde(default)]
    pub value_residual: Option<f64>,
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

/// Under Bayesian regularisation the value's networks are the `members` of highest evidence
/// among this many times as many initialisations. Measured on the committed large panel (6
/// members, three training seeds): an RMSE of 0.386–0.407 from `members` initialisations,
/// 0.390–0.396 from the best of twice as many.
const COMMITTEE_POOL: usize = 2;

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
        // The value's networks: all the training data, one per initialisation (one for the
        // linear model, whose optimum does not depend on where training starts); under
        // Bayesian regularisation the `members` of highest evidence among twice as many
        // (MacKay's committee: a network stuck in a poor minimum has a low evidence).
        let bayesian = training.regularisation == Regularisation::Evidence;
        let starts = match (training.hidden.is_empty(), bayesian) {
            (true, _) => 1,
            (false, true) => COMMITTEE_POOL * self.members,
            (false, false) => self.members,
        };
        let mut value_networks: Vec<Network> = (0..starts)
            .into_par_iter()
            .map(|m| TrainingParams { seed: training.seed.wrapping_add(m as u64), ..training.clone() }.train(x, y))
            .collect::<Result<_>>()?;
        let evidence = |n: &Network| n.evidence.map_or(f64::NEG_INFINITY, |e| e.log_evidence);
        // Stable: equal evidences keep the seeds' order.
        value_networks.sort_by(|a, b| evidence(b).total_cmp(&evidence(a)));
        value_networks.truncate(self.members);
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
        // The value's error, estimated by the .632+ bootstrap (Efron & Tibshirani 1997) from
        // its training error and the out-of-bag error: the members see about 63.2 % of the
        // sources, so the out-of-bag error overstates that of networks trained on them all.
        let value_residual = Some(point_632_plus(y, &mean_prediction(&value_networks, x)?, residual));
        Ok(QualityModel {
            networks: fitted.into_iter().map(|(n, _)| n).collect(),
            value_networks,
            value_residual,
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
        // A model saved before the value's networks has neither them nor their residual.
        let values = (!self.value_networks.is_empty()).then(|| mean_prediction(&self.value_networks, x)).transpose()?;
        let r = self.value_residual.unwrap_or(self.residual);
        let base = (r * r - self.mean_spread2).max(0.0);
        Ok((0..x.nrows())
            .map(|i| {
                let v: Vec<f64> = preds.iter().map(|p| p[i]).collect();
                let (mean, spread) = mean_std(&v);
                let value = values.as_ref().map_or(mean, |m| m[i]);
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

/// The mean of `networks`' predictions for the rows of `x` (`networks` not empty).
fn mean_prediction(networks: &[Network], x: &DMatrix<f64>) -> Result<DVector<f64>> {
    let mut sum = DVector::zeros(x.nrows());
    for net in networks {
        sum += net.predict(x)?;
    }
    Ok(sum / networks.len() as f64)
}

/// The .632+ bootstrap estimate (Efron & Tibshirani 1997) of the RMS error of a model fitted to
/// all of `y` (its fitted values `fitted`), from that training error and the out-of-bag RMS
/// error `oob`: `$\hat{e} = (1 - w)\, \overline{e}_{\text{train}} + w\, e'_{\text{oob}}$`,
/// `$w = 0.632 / (1 - 0.368 R)$`, `$R$` the relative overfitting rate against the
/// no-information error `$\gamma$` (every target against every fitted value), `$e'_{\text{oob}}
/// = \min(e_{\text{oob}}, \gamma)$`, in mean squares.
fn point_632_plus(y: &DVector<f64>, fitted: &DVector<f64>, oob: f64) -> f64 {
    let n = y.len().max(1) as f64;
    let train = (y - fitted).norm_squared() / n;
    let (my, mf) = (y.sum() / n, fitted.sum() / n);
    let gamma = y.norm_squared() / n - 2.0 * my * mf + fitted.norm_squared() / n;
    let oob = (oob * oob).min(gamma.max(train));
    let rate = if oob > train && gamma > train { ((oob - train) / (gamma - train)).clamp(0.0, 1.0) } else { 0.0 };
    let w = 0.632 / (1.0 - 0.368 * rate);
    ((1.0 - w) * train + w * oob).max(0.0).sqrt()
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
