//! Model selection inside the training data: the number of hidden units (zero: the linear
//! model) and, with a fixed decay, the decay, chosen by the evidence of Bayesian
//! regularisation ([`Criterion::Evidence`], MacKay 1992) or by an inner grouped
//! cross-validation ([`Criterion::GroupedCv`]); never by the data a caller tests on. With too
//! little signal in the data the chosen model is the linear one, and [`Selection::linear`]
//! says so.

use imss_core::nalgebra::{DMatrix, DVector};
use imss_core::{Validate, check};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::cv::group_kfold;
use crate::error::{Error, Result};
use crate::stats::rmse;
use crate::train::{Method, Regularisation, TrainingParams, check_set};

/// How candidates are ranked.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Criterion {
    /// The log evidence of each candidate trained by Levenberg–Marquardt with Bayesian
    /// regularisation on all the training data, the best of `restarts` initialisations
    /// (the evidence of a network is that of its local minimum).
    Evidence {
        /// Initialisations per candidate, at least 1.
        restarts: usize,
    },
    /// The RMSE of an inner grouped `folds`-fold cross-validation of the training data.
    GroupedCv {
        /// Inner folds, at least 2.
        folds: usize,
    },
}

/// The candidates and how to rank them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelSearch {
    /// Hidden layer sizes to try; `[]` is the linear model.
    pub hidden: Vec<Vec<usize>>,
    /// Fixed decays to try with [`Criterion::GroupedCv`] (empty: the base's regularisation
    /// only; ignored by [`Criterion::Evidence`], which sets its own).
    pub weight_decays: Vec<f64>,
    /// The ranking.
    pub criterion: Criterion,
}

impl Default for ModelSearch {
    /// The linear model and one hidden layer of 2, 4 or 8 units, ranked by the evidence
    /// (three initialisations each).
    fn default() -> Self {
        Self {
            hidden: vec![vec![], vec![2], vec![4], vec![8]],
            weight_decays: Vec::new(),
            criterion: Criterion::Evidence { restarts: 3 },
        }
    }
}

/// One candidate's result.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Candidate {
    /// Its hidden layers.
    pub hidden: Vec<usize>,
    /// How it was regularised.
    pub regularisation: Regularisation,
    /// Its score, higher is better: the log evidence, or minus the inner RMSE.
    pub score: f64,
}

/// The chosen training and every candidate's score.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Selection {
    /// The training parameters of the best candidate.
    pub chosen: TrainingParams,
    /// The candidates in the order tried.
    pub candidates: Vec<Candidate>,
}

impl Selection {
    /// Whether the chosen model is the linear one (no hidden layer).
    pub fn linear(&self) -> bool {
        self.chosen.hidden.is_empty()
    }
}

impl Validate for ModelSearch {
    type Error = Error;
    fn validate(&self) -> Result<()> {
        if self.hidden.is_empty() {
            return Err(imss_core::Error::Empty { field: "model search: hidden" }.into());
        }
        for &d in &self.weight_decays {
            check::non_negative("model search: weight_decays", d)?;
        }
        match self.criterion {
            Criterion::Evidence { restarts } => {
                check::positive("model search: restarts", restarts as f64)?;
            }
            Criterion::GroupedCv { folds } if folds < 2 => {
                return Err(Error::Undefined {
                    quantity: "model search",
                    reason: format!("{folds} inner folds: at least two are needed"),
                });
            }
            Criterion::GroupedCv { .. } => {}
        }
        Ok(())
    }
}

impl ModelSearch {
    /// The candidates' training parameters, from `base`.
    fn candidates(&self, base: &TrainingParams) -> Vec<TrainingParams> {
        let regs: Vec<Regularisation> = match self.criterion {
            Criterion::Evidence { .. } => vec![Regularisation::Evidence],
            Criterion::GroupedCv { .. } if self.weight_decays.is_empty() => vec![base.regularisation],
            Criterion::GroupedCv { .. } => {
                self.weight_decays.iter().map(|&weight_decay| Regularisation::Fixed { weight_decay }).collect()
            }
        };
        let method = match (self.criterion, base.method) {
            (Criterion::Evidence { .. }, m @ Method::LevenbergMarquardt { .. }) => m,
            (Criterion::Evidence { .. }, Method::Adam { .. }) => Method::LevenbergMarquardt { max_iterations: 200 },
            (_, m) => m,
        };
        let early_stopping =
            if matches!(self.criterion, Criterion::Evidence { .. }) { None } else { base.early_stopping };
        self.hidden
            .iter()
            .flat_map(|h| {
                regs.iter().map(move |&regularisation| TrainingParams {
                    hidden: h.clone(),
                    regularisation,
                    method,
                    early_stopping,
                    ..base.clone()
                })
            })
            .collect()
    }

    /// Ranks the candidates on `(x, y)` with `groups` (e.g. the source image of each item; for
    /// the inner folds) and returns the best. The evidence ranks with Levenberg–Marquardt
    /// whatever `base`'s method (an Adam base is replaced by 200 steps of it).
    ///
    /// # Errors
    /// An invalid search or base; what training rejects; fewer groups than inner folds.
    pub fn select(
        &self,
        base: &TrainingParams,
        x: &DMatrix<f64>,
        y: &DVector<f64>,
        groups: &[usize],
    ) -> Result<Selection> {
        self.validate()?;
        check_set(x, y)?;
        if groups.len() != y.len() {
            return Err(Error::Shape { field: "groups", expected: y.len(), found: groups.len() });
        }
        let tried = self.candidates(base);
        for t in &tried {
            t.validate()?;
        }
        // In parallel; each candidate's score depends only on its own seeds.
        let scores: Vec<f64> = tried
            .par_iter()
            .map(|t| -> Result<f64> {
                Ok(match self.criterion {
                    Criterion::Evidence { restarts } => {
                        let mut best = f64::NEG_INFINITY;
                        for r in 0..restarts as u64 {
                            let net =
                                TrainingParams { seed: t.seed.wrapping_add(r * 7_919), ..t.clone() }.train(x, y)?;
                            best = best.max(net.evidence.map_or(f64::NEG_INFINITY, |e| e.log_evidence));
                        }
                        best
                    }
                    Criterion::GroupedCv { folds } => {
                        let folds = group_kfold(groups, folds, t.seed)?;
                        let n = y.len();
                        let mut pred = vec![0.0; n];
                        for test in &folds {
                            let train: Vec<usize> = (0..n).filter(|i| test.binary_search(i).is_err()).collect();
                            let yt = DVector::from_iterator(train.len(), train.iter().map(|&i| y[i]));
                            let net = t.train(&x.select_rows(&train), &yt)?;
                            let p = net.predict(&x.select_rows(test))?;
                            test.iter().zip(p.iter()).for_each(|(&i, &v)| pred[i] = v);
                        }
                        -rmse(&pred, y.as_slice())?
                    }
                })
            })
            .collect::<Result<_>>()?;
        let candidates: Vec<Candidate> = tried
            .iter()
            .zip(scores)
            .map(|(t, score)| Candidate { hidden: t.hidden.clone(), regularisation: t.regularisation, score })
            .collect();
        let best = (0..tried.len())
            .max_by(|&a, &b| candidates[a].score.total_cmp(&candidates[b].score).then(b.cmp(&a)))
            .ok_or(imss_core::Error::Empty { field: "model search: hidden" })?;
        Ok(Selection { chosen: tried[best].clone(), candidates })
    }
}
